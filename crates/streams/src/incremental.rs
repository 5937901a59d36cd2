//! The incremental algorithm: call every stream instance up to a complexity level,
//! plan on the certified facts, raise the level when no plan exists.

use crate::bindings::StreamMap;
use crate::problem::StreamProblem;
use crate::report::{Outcome, Report};
use crate::session::Session;
use crate::{Options, SolveError};

/// Solves a stream problem with the incremental algorithm.
pub fn solve_incremental(
    problem: &mut StreamProblem,
    map: &StreamMap,
    options: &Options,
) -> Result<Report, SolveError> {
    let start = options.clock.now();
    if let Some(s) = problem
        .streams
        .streams
        .iter()
        .find(|s| !s.fluents.is_empty())
    {
        return Err(SolveError::FluentsUnsupported(s.name.clone()));
    }
    let mut run = Session::new(problem, map, options)?;
    for level in options.initial_level..=options.max_level {
        run.stats.levels = level + 1;
        let called = run.sample_level(level, start);
        run.apply_rules();
        run.evaluate_functions_and_predicates();
        if options.out_of_time(start) {
            return Ok(run.report(Outcome::Timeout));
        }
        if let Some(plan) = run.search(start)? {
            return Ok(run.report(Outcome::Solved(plan)));
        }
        let pending = run.instances.iter().any(|i| !i.exhausted);
        tracing::debug!(
            level,
            facts = run.facts.len(),
            calls = called,
            pending,
            "incremental: no plan"
        );
        if options.verbose {
            eprintln!(
                "level {level}: {} facts, {called} calls, no plan{}",
                run.facts.len(),
                if pending {
                    ""
                } else {
                    ", nothing left to sample"
                }
            );
        }
        if called == 0 && !pending {
            return Ok(run.report(Outcome::Infeasible));
        }
    }
    Ok(run.report(Outcome::LevelLimit))
}
