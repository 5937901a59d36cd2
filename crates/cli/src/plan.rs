//! `cocotamp plan` and `cocotamp validate`.

use crate::exit;
use anyhow::{bail, Context, Result};
use clap::Args;
use planner::{Budget, Outcome, SearchConfig};
use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

/// Arguments of `cocotamp plan`.
#[derive(Args)]
pub struct PlanArgs {
    /// Domain file.
    domain: PathBuf,
    /// Problem file.
    problem: PathBuf,
    /// Write the plan here instead of standard output (written whole, then renamed).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// A preset name (see `cocotamp presets`) or a JSON search configuration.
    #[arg(long, default_value = "default")]
    search: String,
    /// Wall-clock limit in seconds (parse, grounding and search together).
    #[arg(long, value_parser = crate::seconds)]
    time_limit: Option<f64>,
    /// Limit on expanded states.
    #[arg(long)]
    max_expansions: Option<u64>,
    /// Limit on the search's memory in MiB.
    #[arg(long)]
    memory_limit: Option<usize>,
    /// Validate the plan with the independent validator before reporting it.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    validate: bool,
    /// Print statistics as one JSON object on standard error.
    #[arg(long)]
    json_stats: bool,
    /// Keep searching after the first plan, as Fast Downward's `--alias lama`:
    /// weighted A* (costs plus one) with weights 5, 3, 2, 1, each bounded by the best
    /// plan so far (a weight before 1 that finds none within ten times the expansions
    /// so far, at least 100 000, gives way to the next), until no cheaper plan exists
    /// or --time-limit ends (needs one).
    /// Each cheaper plan is reported on standard error, and written to -o at once
    /// (whole, then renamed); the last one is the answer. --search is not used.
    #[arg(long, requires = "time_limit")]
    anytime: bool,
}

/// Arguments of `cocotamp validate`.
#[derive(Args)]
pub struct ValidateArgs {
    /// Domain file.
    domain: PathBuf,
    /// Problem file.
    problem: PathBuf,
    /// Plan file in IPC format.
    plan: PathBuf,
}

/// Says what the planner is doing while it works, so that a long run is never
/// silent: on a terminal a line redrawn every second, in a log a line every
/// [`LOG_EVERY`] (none with -q).
struct Ticker {
    stop: Option<(mpsc::Sender<()>, std::thread::JoinHandle<()>)>,
}

/// How often a log hears from a running `plan`.
const LOG_EVERY: Duration = Duration::from_secs(10);

impl Ticker {
    fn start(watch: Arc<planner::Watch>, t0: Instant) -> Ticker {
        use std::io::IsTerminal;
        if crate::say::quiet() {
            return Ticker { stop: None };
        }
        let terminal = std::io::stderr().is_terminal();
        let every = if terminal {
            Duration::from_secs(1)
        } else {
            LOG_EVERY
        };
        let (stop, stopped) = mpsc::channel::<()>();
        let thread = std::thread::spawn(move || {
            while let Err(mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(every) {
                let line = ticker_line(&watch.seen(), t0.elapsed());
                match terminal {
                    true => eprint!("\r{line}   "),
                    false => eprintln!("{line}"),
                }
            }
            if terminal {
                eprint!("\r\x1b[2K");
            }
        });
        Ticker {
            stop: Some((stop, thread)),
        }
    }
}

impl Drop for Ticker {
    /// Stops the line (a terminal's is cleared), also on the error path, so that it
    /// never runs into what the run reports.
    fn drop(&mut self) {
        if let Some((stop, thread)) = self.stop.take() {
            let _ = stop.send(());
            let _ = thread.join();
        }
    }
}

/// The progress line: the phase, and the search's counters once it searches.
fn ticker_line(seen: &planner::Seen, elapsed: Duration) -> String {
    let secs = elapsed.as_secs();
    match seen.grounded {
        None => format!("planning: parsing and grounding, {secs} s"),
        Some((facts, ops, _)) => format!(
            "planning: searching {facts} facts and {ops} operators: {} expanded, {} evaluated, {secs} s",
            seen.expanded, seen.evaluated
        ),
    }
}

/// Notes how long parsing, grounding and the search took, and their sizes.
fn note_phases(r: &planner::PlanResult, parse_time: Duration) {
    let (facts, ops, axioms) = r.task_size;
    if !r.grounded {
        crate::note!(
            "parsed in {:.3}s; grounding stopped at the time limit after {:.3}s",
            parse_time.as_secs_f64(),
            r.ground_time.as_secs_f64()
        );
        return;
    }
    crate::note!(
        "parsed in {:.3}s; grounded {facts} facts, {ops} operators, {axioms} axioms in {:.3}s",
        parse_time.as_secs_f64(),
        r.ground_time.as_secs_f64()
    );
    crate::note!(
        "search: {} expanded, {} evaluated, {} generated, {} dead ends in {:.3}s",
        r.stats.expanded,
        r.stats.evaluated,
        r.stats.generated,
        r.stats.dead_ends,
        r.search_time.as_secs_f64()
    );
}

/// Runs `cocotamp plan`.
pub fn plan(args: PlanArgs) -> Result<u8> {
    let t0 = Instant::now();
    let cfg: SearchConfig = args.search.parse()?;
    crate::detail!(
        "search: {}",
        serde_json::to_string(&cfg).unwrap_or_else(|e| e.to_string())
    );
    crate::output::one_stdin(&[&args.domain, &args.problem])?;
    let domain = pddl::read_domain(&args.domain)?;
    let problem = pddl::read_problem(&args.problem, &domain)?;
    let parse_time = t0.elapsed();
    let watch = Arc::new(planner::Watch::default());
    let budget = Budget {
        time: args
            .time_limit
            .map(|s| Duration::from_secs_f64(s).saturating_sub(parse_time)),
        expansions: args.max_expansions,
        memory_bytes: args.memory_limit.map(|m| m << 20),
        watch: Some(Arc::clone(&watch)),
    };
    let ticker = Ticker::start(watch, t0);
    let r = if args.anytime {
        let mut on_plan = |a: &planner::AnytimePlan| {
            crate::note!(
                "plan {}: cost {} after {:.3}s ({} steps)",
                a.iteration,
                fmt_num(a.cost),
                a.at.as_secs_f64(),
                a.plan.len()
            );
            let text = plan_text(&domain, &a.plan, a.cost);
            if let Some(path) = &args.output {
                if let Err(e) = crate::output::write(path, text.as_bytes()) {
                    eprintln!("warning: {e:#}");
                }
            }
        };
        planner::solve_anytime(&domain, &problem, &budget, &mut on_plan)?
    } else {
        planner::solve(&domain, &problem, &cfg, &budget)?
    };
    drop(ticker);
    let (facts, ops, axioms) = r.task_size;
    note_phases(&r, parse_time);
    let code = match &r.outcome {
        Outcome::Solved { plan, cost } => {
            report_plan(&args, &domain, &problem, plan, *cost)?;
            exit::OK
        }
        Outcome::Unsolvable => {
            eprintln!("no plan: the task is proven unsolvable");
            if !r.unreachable_goals.is_empty() {
                eprintln!(
                    "relaxed-unreachable goals: {}",
                    r.unreachable_goals.join(" ")
                );
            }
            exit::UNSOLVABLE
        }
        Outcome::BudgetExhausted(e) if !r.grounded => {
            eprintln!("no plan: budget exhausted ({e:?}) before the search could check it (while grounding)");
            exit::BUDGET
        }
        Outcome::BudgetExhausted(e) => {
            eprintln!("no plan: budget exhausted ({e:?})");
            exit::BUDGET
        }
    };
    crate::note!("total time {:.3}s", t0.elapsed().as_secs_f64());
    if args.json_stats {
        let status = match &r.outcome {
            Outcome::Solved { .. } => "solved",
            Outcome::Unsolvable => "unsolvable",
            Outcome::BudgetExhausted(_) => "budget",
        };
        let v = serde_json::json!({
            "status": status, "parse_s": parse_time.as_secs_f64(), "ground_s": r.ground_time.as_secs_f64(),
            "search_s": r.search_time.as_secs_f64(), "total_s": t0.elapsed().as_secs_f64(),
            "facts": r.grounded.then_some(facts), "operators": r.grounded.then_some(ops),
            "axioms": r.grounded.then_some(axioms), "stats": r.stats,
            "cost": match &r.outcome { Outcome::Solved { cost, .. } => Some(*cost), _ => None },
        });
        eprintln!("{v}");
    }
    Ok(code)
}

/// A plan in IPC format, with its cost as a comment.
fn plan_text(domain: &pddl::Domain, plan: &[planner::PlanStep], cost: f64) -> String {
    let mut text: String = plan.iter().map(|step| format!("{step}\n")).collect();
    let kind = if domain.has_action_costs() {
        "general cost"
    } else {
        "unit cost"
    };
    text.push_str(&format!("; cost = {} ({kind})\n", fmt_num(cost)));
    text
}

/// Validates a plan found (unless asked not to), writes it in IPC format and says so.
fn report_plan(
    args: &PlanArgs,
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    plan: &[planner::PlanStep],
    cost: f64,
) -> Result<()> {
    if args.validate {
        let vcost = planner::validate(domain, problem, plan)
            .context("the planner produced an invalid plan")?;
        if (vcost - cost).abs() > 1e-6 * cost.abs().max(1.0) {
            bail!("validator cost {vcost} differs from planner cost {cost}");
        }
    }
    let text = plan_text(domain, plan, cost);
    match &args.output {
        Some(p) => crate::output::write(p, text.as_bytes())?,
        None => print!("{text}"),
    }
    crate::note!(
        "solution found: {} steps, cost {}{}",
        plan.len(),
        fmt_num(cost),
        if args.validate { ", validated" } else { "" }
    );
    Ok(())
}

fn fmt_num(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{}", x as i64)
    } else {
        format!("{x}")
    }
}

/// Runs `cocotamp validate`.
pub fn validate(args: ValidateArgs) -> Result<u8> {
    crate::output::one_stdin(&[&args.domain, &args.problem, &args.plan])?;
    let domain = pddl::read_domain(&args.domain)?;
    let problem = pddl::read_problem(&args.problem, &domain)?;
    let text = crate::output::read(&args.plan)?;
    let steps = match planner::parse_plan(&text) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}: {e}", args.plan.display());
            return Ok(exit::INPUT);
        }
    };
    match planner::validate(&domain, &problem, &steps) {
        Ok(cost) => {
            println!("plan valid: {} steps, cost {}", steps.len(), fmt_num(cost));
            Ok(exit::OK)
        }
        Err(e) => {
            println!("plan invalid: {e}");
            Ok(exit::INVALID_PLAN)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_line_names_the_phase_and_the_counters() {
        let mut seen = planner::Seen::default();
        let t = Duration::from_secs(12);
        assert_eq!(
            ticker_line(&seen, t),
            "planning: parsing and grounding, 12 s"
        );
        seen.grounded = Some((10, 4, 0));
        seen.expanded = 300;
        seen.evaluated = 310;
        let line = ticker_line(&seen, t);
        assert!(
            line.contains("10 facts and 4 operators") && line.contains("300 expanded"),
            "{line}"
        );
    }
}
