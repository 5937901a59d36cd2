//! Anytime planning, as Fast Downward's `--alias lama`: a first plan by LAMA's first
//! iteration (lazy greedy search, unit costs), then lazy weighted A* with costs plus
//! one (Fast Downward's `adapt_costs(plusone)`) and weights 5, 3, 2 and 1, each
//! bounded by the best plan so far (paths that cost as much are pruned), the last
//! weight repeated until no cheaper plan exists or the budget ends. Each cheaper plan
//! is reported as it is found.
//!
//! A weight other than the last that finds no plan within [`STALL_FACTOR`] times the
//! expansions of all searches before it (at least [`MIN_STALL`]) gives way to the next
//! weight, where Fast Downward's would go on until the time ends: bounded by a first
//! plan that action elimination or a lucky greedy search made cheap, weight 5 can
//! search for the whole limit (rovers p20: 1.3 M expansions in 30 s below 92), where
//! weight 3 finds a cheaper plan at once. The budget is counted in expansions, so a
//! run is the same on any machine.
//!
//! Every plan a search finds is shortened by action elimination before it is
//! reported, but the next search is bounded by what the search itself found, as
//! Fast Downward's would be: bounded by the shortened cost, a weight can be left
//! with no plan it finds in time (blocks 12-0: the first plan's 102 steps shortened
//! to 50, then weight 5 found none below 50 in 30 s, where the searches' own costs
//! lead down to 34).

use crate::config::{HeuristicKind, SearchConfig};
use crate::heuristic::CostType;
use crate::search::{self, Budget, Exhausted, Stats, Status};
use crate::task::Cost;
use crate::{PlanError, PlanResult, PlanStep};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A plan found by [`solve_anytime`].
#[derive(Clone, Debug)]
pub struct AnytimePlan {
    /// Its steps.
    pub plan: Vec<PlanStep>,
    /// Its cost (task units).
    pub cost: f64,
    /// Which iteration found it (0: the first plan; then the weights 5, 3, 2, 1, 1, …).
    pub iteration: usize,
    /// Time since solving began.
    pub at: Duration,
}

/// The weights after the first iteration (the last one repeats).
pub const WEIGHTS: [i64; 4] = [5, 3, 2, 1];

/// A weight before the last gets this many times the expansions of all searches
/// before it to find a plan.
pub const STALL_FACTOR: u64 = 10;

/// The least number of expansions a weight before the last gets.
pub const MIN_STALL: u64 = 100_000;

/// The configuration of iteration `i`.
fn iteration(i: usize) -> SearchConfig {
    let heuristics = vec![HeuristicKind::Ff, HeuristicKind::Lmcount];
    match i {
        0 => SearchConfig::Lazy {
            heuristics,
            preferred: true,
            weight: None,
            cost_type: CostType::One,
        },
        i => SearchConfig::Lazy {
            heuristics,
            preferred: true,
            weight: Some(WEIGHTS[(i - 1).min(WEIGHTS.len() - 1)]),
            cost_type: CostType::PlusOne,
        },
    }
}

/// Grounds and solves a problem anytime; `on_plan` is told each cheaper plan. The
/// result's outcome is the cheapest plan found (its search counters summed over the
/// iterations), or why there is none.
pub fn solve_anytime(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    budget: &Budget,
    on_plan: &mut dyn FnMut(&AnytimePlan),
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    let task = match crate::ground_for(domain, problem, budget, t0)? {
        Ok(task) => Arc::new(task),
        Err(out_of_time) => return Ok(out_of_time),
    };
    let ground_time = t0.elapsed();
    if let Some(w) = &budget.watch {
        w.set_grounded(&task);
    }
    let t1 = Instant::now();
    let mut stats = Stats::default();
    let mut best: Option<(Vec<u32>, Cost)> = None;
    let mut bound: Option<Cost> = None;
    let mut end = if task.goal_reachable {
        None
    } else {
        Some(Status::Unsolvable)
    };
    let mut i = 0;
    while end.is_none() {
        let until = crate::deadline(budget, t0);
        let Some(mut engine) = iteration(i).build_until(task.clone(), bound, until) else {
            end = Some(Status::BudgetExhausted(Exhausted::Time));
            break;
        };
        // The set-up's time counts: the search gets what is left after it.
        let mut left = crate::remaining(budget, t0);
        let stall = (i >= 1 && i < WEIGHTS.len())
            .then(|| MIN_STALL.max(STALL_FACTOR * stats.expanded))
            .filter(|&cap| budget.expansions.is_none_or(|e| cap < e));
        if let Some(cap) = stall {
            left.expansions = Some(cap);
        }
        let status = search::run(engine.as_mut(), &left);
        stats.add(engine.stats());
        // A stalled weight: on to the next one.
        let status = match status {
            Status::BudgetExhausted(Exhausted::Expansions) if stall.is_some() => Status::Unsolvable,
            status => status,
        };
        let cost_of =
            |ops: &[u32]| -> Cost { ops.iter().map(|&o| task.operators[o as usize].cost).sum() };
        if let Status::Solved(ops) = &status {
            bound = Some(cost_of(ops));
        }
        match crate::shortened(&task, status, until) {
            Status::Solved(ops) => {
                let cost = cost_of(&ops);
                if best.as_ref().is_none_or(|(_, b)| cost < *b) {
                    on_plan(&AnytimePlan {
                        plan: crate::plan_steps(&task, &ops),
                        cost: task.unscale(cost),
                        iteration: i,
                        at: t0.elapsed(),
                    });
                    best = Some((ops, cost));
                }
            }
            // No (cheaper) plan at this weight: the next weight, or done after weight 1
            // (as Fast Downward's lama, which moves on to the next weight).
            status @ Status::Unsolvable if best.is_none() || i >= WEIGHTS.len() => {
                end = Some(status)
            }
            Status::Unsolvable => {}
            exhausted => end = Some(exhausted),
        }
        i += 1;
    }
    let status = match (best, end.expect("the loop ends with a status")) {
        (Some((ops, _)), _) => Status::Solved(ops),
        (None, end) => end,
    };
    Ok(crate::result_of(
        &task,
        status,
        stats,
        ground_time,
        t1.elapsed(),
    ))
}
