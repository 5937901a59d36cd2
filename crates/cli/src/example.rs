//! `cocotamp example`: the stream planner's example problems.

use crate::exit;
use anyhow::Result;
use clap::Args;
use std::time::{Duration, Instant};
use streams::{Algorithm, Options, Outcome};

/// Arguments of `cocotamp example`.
#[derive(Args)]
pub struct ExampleArgs {
    /// Example name, or `list`.
    name: String,
    /// Seed of the example's samplers.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    planner: PlannerFlags,
}

/// The stream planner's flags, shared by `example` and `solve`.
#[derive(Args)]
pub struct PlannerFlags {
    /// Stream algorithm.
    #[arg(long, default_value_t = Algorithm::Adaptive, value_parser = parse_algorithm)]
    pub algorithm: Algorithm,
    /// Time limit in seconds.
    #[arg(long, default_value_t = 60.0, value_parser = crate::seconds)]
    time_limit: f64,
    /// Adaptive: return the first plan cheaper than this; below it, keep the
    /// cheapest and return it once the optimistic search at the current level finds
    /// nothing cheaper (default: the first).
    #[arg(long)]
    success_cost: Option<f64>,
    /// Plan by abstraction levels (PDDLStream's ABSTRIPS layers): one layer per
    /// flag, naming the predicates whose preconditions it and the levels above
    /// ignore, comma-separated, e.g. `--abstract at` plans `search`'s detect by its
    /// cost alone, then refines it with the moves.
    #[arg(long = "abstract", value_name = "PREDICATES")]
    layers: Vec<String>,
    /// Print the outcome as one JSON object on standard output (`status`, and for a
    /// plan its steps with each argument's name and value, and its cost); the
    /// statistics stay on standard error.
    #[arg(long)]
    pub json: bool,
}

impl PlannerFlags {
    /// The algorithm's options these flags (and `-v`) give.
    pub fn options(&self) -> Options {
        Options {
            time_limit: Duration::from_secs_f64(self.time_limit),
            verbose: crate::say::verbose(),
            success_cost: self.success_cost.unwrap_or(f64::INFINITY),
            hierarchy: layers(&self.layers),
            ..Options::default()
        }
    }
}

/// The layers of `--abstract`.
fn layers(args: &[String]) -> Vec<planner::Layer> {
    args.iter()
        .map(|a| {
            let names: Vec<&str> = a
                .split(',')
                .map(str::trim)
                .filter(|n| !n.is_empty())
                .collect();
            planner::Layer::positive(&names)
        })
        .collect()
}

/// Runs `cocotamp example`.
pub fn run(args: ExampleArgs) -> Result<u8> {
    if args.name == "list" {
        for e in stream_examples::EXAMPLES {
            println!("{:22} {}", e.name, e.about);
        }
        return Ok(exit::OK);
    }
    let Some(entry) = stream_examples::find(&args.name) else {
        let names: Vec<&str> = stream_examples::EXAMPLES.iter().map(|e| e.name).collect();
        eprintln!(
            "error: unknown example `{}`: {}expected one of {} (or `list`)",
            args.name,
            cocotamp::did_you_mean(&args.name, &names),
            names.join(", ")
        );
        return Ok(exit::INPUT);
    };
    let mut ex = (entry.build)(args.seed);
    let (flags, t) = (&args.planner, Instant::now());
    let report = flags
        .algorithm
        .solve(&mut ex.problem, &ex.map, &flags.options())?;
    Ok(print_outcome(&report, &ex.problem.objects, flags, t))
}

/// Prints a stream solve's statistics and outcome (the plan with its values, or
/// JSON) and returns the exit code.
pub fn print_outcome(
    report: &streams::Report,
    objects: &streams::ObjectTable,
    flags: &PlannerFlags,
    started: Instant,
) -> u8 {
    let (json, algorithm) = (flags.json, flags.algorithm);
    let elapsed = started.elapsed().as_secs_f64();
    crate::note_inline!("{}", report.stats);
    match &report.outcome {
        Outcome::Solved(plan) if json => {
            println!("{}", plan_json(plan, objects));
            exit::OK
        }
        Outcome::Solved(plan) => {
            print!("{}", plan.display(objects));
            print!("{}", plan.values(objects));
            crate::note!("solved in {elapsed:.4}s ({algorithm})");
            exit::OK
        }
        other if json => {
            let (status, code) = match other {
                Outcome::Infeasible => ("infeasible", exit::UNSOLVABLE),
                _ => ("budget", exit::BUDGET),
            };
            println!("{}", serde_json::json!({ "status": status }));
            code
        }
        Outcome::Infeasible => {
            eprintln!(
                "infeasible: every stream instance is exhausted and no plan exists ({elapsed:.3}s)"
            );
            exit::UNSOLVABLE
        }
        Outcome::LevelLimit | Outcome::Timeout => {
            eprintln!(
                "no plan within the limits ({:?}, {elapsed:.3}s)",
                report.outcome
            );
            exit::BUDGET
        }
    }
}

/// A plan as JSON: each step's action, cost and arguments (name and debug value).
fn plan_json(plan: &streams::Plan, objects: &streams::ObjectTable) -> serde_json::Value {
    let steps: Vec<serde_json::Value> = plan
        .steps
        .iter()
        .map(|st| {
            let args: Vec<serde_json::Value> = st
                .args
                .iter()
                .map(|&o| {
                    let obj = objects.get(o);
                    serde_json::json!({"name": obj.name, "value": format!("{:?}", obj.value)})
                })
                .collect();
            serde_json::json!({"action": st.action, "args": args, "cost": st.cost})
        })
        .collect();
    serde_json::json!({"status": "solved", "steps": steps, "cost": plan.cost})
}

/// An algorithm's name (`adaptive`, `focused`, `binding` or `incremental`).
fn parse_algorithm(s: &str) -> Result<Algorithm, String> {
    s.parse()
}
