//! `cocotamp solve`: a stream problem from files, its streams answered by a program of
//! the user's (any language; `streams::External` has the protocol).

use crate::example::{print_outcome, PlannerFlags};
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use streams::{External, Outcome, StreamProblem};

/// Arguments of `cocotamp solve`.
#[derive(Args)]
pub struct SolveArgs {
    /// Domain file (PDDLStream's dialect).
    domain: PathBuf,
    /// Stream file.
    stream: PathBuf,
    /// Problem file: objects, initial facts and the goal.
    problem: PathBuf,
    /// The program that implements the streams, functions and predicates: one JSON
    /// request per line on its standard input, one JSON reply per line on its
    /// standard output (see the README). A `.py` file runs with `python3`.
    #[arg(long, value_name = "PROGRAM")]
    streams: PathBuf,
    /// Arguments passed to the stream program.
    #[arg(long = "streams-arg", value_name = "ARG", allow_hyphen_values = true)]
    streams_args: Vec<String>,
    /// Seconds the stream program may take to answer one call.
    #[arg(long, default_value_t = 60.0, value_parser = crate::seconds)]
    stream_timeout: f64,
    /// Also write the plan (object names, IPC format) to this file.
    #[arg(long, short = 'o', value_name = "FILE")]
    plan_file: Option<PathBuf>,
    #[command(flatten)]
    planner: PlannerFlags,
}

/// The command line that runs the stream program.
fn program(args: &SolveArgs) -> Vec<String> {
    let path = args.streams.display().to_string();
    let mut cmd = if args.streams.extension().is_some_and(|e| e == "py") {
        vec![
            std::env::var("PYTHON").unwrap_or_else(|_| "python3".into()),
            path,
        ]
    } else if args.streams.components().count() == 1 && !args.streams.starts_with(".") {
        vec![format!("./{path}")]
    } else {
        vec![path]
    };
    cmd.extend(args.streams_args.iter().cloned());
    cmd
}

/// The problem from the three files, in PDDLStream's dialect.
fn problem(args: &SolveArgs) -> Result<StreamProblem> {
    let (domain, file) = pddl::read_pddlstream(&args.domain, &args.stream)?;
    let problem = pddl::read_problem(&args.problem, &domain)?;
    Ok(StreamProblem::from_pddl(domain, file, &problem)?)
}

/// Runs `cocotamp solve`.
pub fn run(args: SolveArgs) -> Result<u8> {
    let mut p = problem(&args)?;
    let timeout = Duration::from_secs_f64(args.stream_timeout);
    let external = External::spawn(&program(&args), timeout)?;
    let map = external.map(&p.streams);
    let t = Instant::now();
    let report = args
        .planner
        .algorithm
        .solve(&mut p, &map, &args.planner.options())?;
    if let Some(why) = external.failure() {
        anyhow::bail!("the stream program stopped: {why}");
    }
    if let (Some(path), Outcome::Solved(plan)) = (&args.plan_file, &report.outcome) {
        let text = format!("{}; cost = {}\n", plan.display(&p.objects), plan.cost);
        crate::output::write(path, text.as_bytes())
            .with_context(|| format!("cannot write the plan to {}", path.display()))?;
    }
    Ok(print_outcome(&report, &p.objects, &args.planner, t))
}
