//! The incremental algorithm: call every stream instance up to a complexity level,
//! plan on the certified facts, raise the level when no plan exists.

use crate::bindings::StreamMap;
use crate::problem::StreamProblem;
use crate::report::{Outcome, Report};
use crate::session::Session;
use crate::SolveError;
use planner::SearchConfig;
use std::time::{Duration, Instant};

/// Options of the stream algorithms.
#[derive(Clone, Debug)]
pub struct Options {
    /// The classical planner's configuration (default: A* with h_FF, cost-sensitive,
    /// as PDDLStream's `ff-astar`).
    pub search: SearchConfig,
    /// Wall-clock limit for the whole solve.
    pub time_limit: Duration,
    /// The complexity level the search starts at (PDDLStream's
    /// `initial_complexity`): a problem whose plans need streams chained k deep
    /// solves faster from level k, skipping the searches of the levels below.
    pub initial_level: u32,
    /// Highest complexity level tried.
    pub max_level: u32,
    /// The adaptive algorithm's binding steps between searches, per entry of the
    /// stream plan a search found; when a search finds nothing, this many steps per
    /// queued binding before the level rises (PDDLStream's `search_sample_ratio`,
    /// counted in work instead of seconds so that solves are deterministic; default
    /// 2, the best of 0.5–8 on the examples' benchmark).
    pub search_sample_ratio: f64,
    /// The adaptive algorithm returns the first plan it binds that costs less than
    /// this (PDDLStream's `success_cost`; default: any plan). Below that, it keeps
    /// the cheapest plan found and returns it when an optimistic plan is no cheaper or
    /// the search at the current level finds none (or at once, a plan that costs no
    /// more than its optimistic bound). Not a proof of optimality: a higher level
    /// could still hold a cheaper plan.
    pub success_cost: f64,
    /// Abstraction levels of each classical search (PDDLStream's `hierarchy` of
    /// `ABSTRIPSLayer`s; see [`planner::hierarchy`]): empty, one level.
    pub hierarchy: Vec<planner::Layer>,
    /// Print the search / sampling interleaving on standard error.
    pub verbose: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            search: SearchConfig::preset("astar-ff").expect("preset"),
            time_limit: Duration::from_secs(60),
            initial_level: 0,
            max_level: 20,
            search_sample_ratio: 2.0,
            success_cost: f64::INFINITY,
            hierarchy: Vec::new(),
            verbose: false,
        }
    }
}

/// Solves a stream problem with the incremental algorithm.
pub fn solve_incremental(
    problem: &mut StreamProblem,
    map: &StreamMap,
    options: &Options,
) -> Result<Report, SolveError> {
    let start = Instant::now();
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
        if start.elapsed() >= options.time_limit {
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
