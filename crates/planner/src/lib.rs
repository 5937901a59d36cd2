//! The classical planner of cocotamp: grounding by relaxed reachability, heuristic
//! search with action costs, derived predicates, negative preconditions, conditional
//! effects and quantifiers, and an independent plan validator.
//!
//! The pipeline is `normalize` (lifted task in normal form) → `ground` (reachable
//! operators and axioms over fact ids) → a search engine from a [`SearchConfig`] driven
//! by [`search::run`] under a [`Budget`].
//!
//! ```
//! use planner::{solve, Budget, SearchConfig, Outcome};
//! let domain = pddl::parse_domain(&pddl::Source::new("d", "(define (domain d)
//!   (:predicates (at ?x) (link ?x ?y))
//!   (:action go :parameters (?a ?b) :precondition (and (at ?a) (link ?a ?b))
//!      :effect (and (at ?b) (not (at ?a)))))")).unwrap();
//! let problem = pddl::parse_problem(&pddl::Source::new("p", "(define (problem p) (:domain d)
//!   (:objects a b c) (:init (at a) (link a b) (link b c)) (:goal (at c)))"), &domain).unwrap();
//! let result = solve(&domain, &problem, &SearchConfig::preset("default").unwrap(), &Budget::default()).unwrap();
//! let Outcome::Solved { plan, cost } = &result.outcome else { panic!() };
//! assert_eq!(plan.iter().map(|s| s.to_string()).collect::<Vec<_>>(), ["(go a b)", "(go b c)"]);
//! assert_eq!(*cost, 2.0);
//! ```

pub mod anytime;
pub mod axioms;
pub mod config;
mod deadline;
mod dominance;
pub mod elimination;
pub mod engines;
pub mod error;
pub mod ground;
pub mod heuristic;
pub mod heuristics;
pub mod hierarchy;
pub mod mutex;
pub mod normalize;
pub mod relaxation;
mod relevance;
pub mod search;
pub mod state;
pub mod successor;
pub mod task;
#[cfg(test)]
mod testing;
pub mod validate;

pub use anytime::{solve_anytime, AnytimePlan};
pub use config::{HeuristicKind, SearchConfig, SearchConfigError, PRESETS};
pub use error::PlanError;
pub use hierarchy::Layer;
pub use search::{Budget, Exhausted, Seen, Stats, Status, Watch};
pub use task::Task;
pub use validate::{parse_plan, validate, validate_steps, PlanStep, ValidationError};

use std::sync::Arc;
use std::time::{Duration, Instant};

/// How a planning run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A plan, with its total cost in the task's units.
    Solved {
        /// The steps.
        plan: Vec<PlanStep>,
        /// Sum of the operator costs.
        cost: f64,
    },
    /// Proven to have no plan.
    Unsolvable,
    /// A budget ran out.
    BudgetExhausted(Exhausted),
}

/// Everything a run reports.
#[derive(Clone, Debug)]
pub struct PlanResult {
    /// The outcome.
    pub outcome: Outcome,
    /// Search counters.
    pub stats: Stats,
    /// Time normalising and grounding.
    pub ground_time: Duration,
    /// Time searching.
    pub search_time: Duration,
    /// Size of the grounded task: facts, operators, axioms (zeros where grounding
    /// did not finish).
    pub task_size: (usize, usize, usize),
    /// Whether grounding finished (not when the time limit ran out during it).
    pub grounded: bool,
    /// Per-step costs of the plan (task units).
    pub step_costs: Vec<f64>,
    /// Goal literals proven unreachable by relaxed reachability (empty unless the
    /// outcome is unsolvable for that reason).
    pub unreachable_goals: Vec<String>,
}

/// Grounds a parsed domain and problem.
pub fn ground_task(domain: &pddl::Domain, problem: &pddl::Problem) -> Result<Task, PlanError> {
    ground_task_until(domain, problem, None)
}

/// [`ground_task`] that gives up at `deadline` with [`PlanError::OutOfTime`].
pub fn ground_task_until(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    deadline: Option<Instant>,
) -> Result<Task, PlanError> {
    if deadline.is_some_and(|d| Instant::now() >= d) {
        return Err(PlanError::OutOfTime);
    }
    let norm = normalize::normalize(domain, problem)?;
    ground::ground_until(&norm, &|_, _| None, deadline)
}

/// Grounds for a run begun at `t0` under `budget`: the task, or the result of a run
/// whose time ran out while grounding.
pub(crate) fn ground_for(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    budget: &Budget,
    t0: Instant,
) -> Result<Result<Task, PlanResult>, PlanError> {
    within_time(ground_task_until(domain, problem, deadline(budget, t0)), t0)
}

/// A grounding's task, or, where its time ran out, the result of a run begun at `t0`
/// that ended so.
fn within_time(
    grounded: Result<Task, PlanError>,
    t0: Instant,
) -> Result<Result<Task, PlanResult>, PlanError> {
    match grounded {
        Err(PlanError::OutOfTime) => Ok(Err(out_of_time(t0))),
        Err(e) => Err(e),
        Ok(task) => Ok(Ok(task)),
    }
}

/// When a run that began at `t0` must end.
pub(crate) fn deadline(budget: &Budget, t0: Instant) -> Option<Instant> {
    budget.time.and_then(|t| t0.checked_add(t))
}

/// The result of a run (begun at `t0`) whose time ran out while grounding.
fn out_of_time(t0: Instant) -> PlanResult {
    PlanResult {
        outcome: Outcome::BudgetExhausted(Exhausted::Time),
        stats: Stats::default(),
        ground_time: t0.elapsed(),
        search_time: Duration::ZERO,
        task_size: (0, 0, 0),
        grounded: false,
        step_costs: Vec::new(),
        unreachable_goals: Vec::new(),
    }
}

/// Grounds and solves a problem.
pub fn solve(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    config: &SearchConfig,
    budget: &Budget,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    match ground_for(domain, problem, budget, t0)? {
        Ok(task) => solve_task(task, t0, config, budget, &[]),
        Err(out_of_time) => Ok(out_of_time),
    }
}

/// [`solve`] for a problem given as interned [`normalize::Facts`] and a goal.
pub fn solve_facts(
    domain: &pddl::Domain,
    facts: &normalize::Facts,
    goal: &pddl::ast::Formula,
    config: &SearchConfig,
    budget: &Budget,
) -> Result<PlanResult, PlanError> {
    solve_facts_layered(domain, facts, goal, config, budget, &[])
}

/// [`solve_facts`] by abstraction levels ([`hierarchy`]; no layers: one level).
pub fn solve_facts_layered(
    domain: &pddl::Domain,
    facts: &normalize::Facts,
    goal: &pddl::ast::Formula,
    config: &SearchConfig,
    budget: &Budget,
    layers: &[Layer],
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    let (norm, ids) = normalize::normalize_facts_indexed(domain, facts, goal)?;
    let until = deadline(budget, t0);
    let task = match facts.lookup {
        None => ground::ground_until(&norm, &|_, _| None, until),
        Some(lookup) => {
            // Object id → index into the facts' objects, to ask the caller.
            let mut index = vec![u32::MAX; norm.objects.len()];
            for (k, &id) in ids.iter().enumerate() {
                index[id as usize] = k as u32;
            }
            let more = |f: u32, args: &[normalize::ObjId]| {
                let args: Vec<u32> = args
                    .iter()
                    .map(|&o| Some(index[o as usize]).filter(|&k| k != u32::MAX))
                    .collect::<Option<_>>()?;
                (lookup.0)(&norm.functions[f as usize], &args)
            };
            ground::ground_until(&norm, &more, until)
        }
    };
    match within_time(task, t0)? {
        Ok(task) => solve_task(task, t0, config, budget, layers),
        Err(out_of_time) => Ok(out_of_time),
    }
}

/// Searches a grounded task (grounding began at `t0`) by the levels of `layers`.
fn solve_task(
    task: Task,
    t0: Instant,
    config: &SearchConfig,
    budget: &Budget,
    layers: &[Layer],
) -> Result<PlanResult, PlanError> {
    let task = Arc::new(task);
    let ground_time = t0.elapsed();
    if let Some(w) = &budget.watch {
        w.set_grounded(&task);
    }
    tracing::debug!(
        facts = task.num_facts(),
        operators = task.operators.len(),
        axioms = task.axioms.len(),
        levels = layers.len() + 1,
        seconds = ground_time.as_secs_f64(),
        "grounded"
    );
    let t1 = Instant::now();
    let (status, stats) = search_levels(&task, config, budget, t0, layers);
    let status = shortened(&task, status, deadline(budget, t0));
    tracing::debug!(
        status = ?status_name(&status),
        expanded = stats.expanded,
        evaluated = stats.evaluated,
        seconds = t1.elapsed().as_secs_f64(),
        "searched"
    );
    Ok(result_of(&task, status, stats, ground_time, t1.elapsed()))
}

/// `status` with a plan's redundant steps removed ([`elimination`]) as far as
/// `until` allows.
pub(crate) fn shortened(task: &Task, status: Status, until: Option<Instant>) -> Status {
    match status {
        Status::Solved(ops) => {
            let t0 = Instant::now();
            let kept = elimination::eliminate(task, &ops, until);
            tracing::debug!(
                steps = ops.len(),
                kept = kept.len(),
                seconds = t0.elapsed().as_secs_f64(),
                "action elimination"
            );
            Status::Solved(kept)
        }
        other => other,
    }
}

/// A short name of how a search ended, for logs.
fn status_name(status: &Status) -> &'static str {
    match status {
        Status::Solved(_) => "solved",
        Status::Unsolvable => "unsolvable",
        Status::BudgetExhausted(_) => "budget exhausted",
    }
}

/// The result of a search of `task` that ended with `status`.
pub(crate) fn result_of(
    task: &Task,
    status: Status,
    stats: Stats,
    ground_time: std::time::Duration,
    search_time: std::time::Duration,
) -> PlanResult {
    let mut step_costs = Vec::new();
    let outcome = match status {
        Status::Solved(ops) => {
            step_costs = ops
                .iter()
                .map(|&o| task.unscale(task.operators[o as usize].cost))
                .collect();
            Outcome::Solved {
                plan: plan_steps(task, &ops),
                cost: step_costs.iter().sum(),
            }
        }
        Status::Unsolvable => Outcome::Unsolvable,
        Status::BudgetExhausted(e) => Outcome::BudgetExhausted(e),
    };
    PlanResult {
        outcome,
        stats,
        ground_time,
        search_time,
        task_size: (task.num_facts(), task.operators.len(), task.axioms.len()),
        grounded: true,
        step_costs,
        unreachable_goals: task.unreachable_goals.clone(),
    }
}

/// The steps of a plan of `task`'s operators.
pub(crate) fn plan_steps(task: &Task, ops: &[u32]) -> Vec<PlanStep> {
    ops.iter()
        .map(|&o| to_step(&task.operators[o as usize].name))
        .collect()
}

/// `budget` less the time spent since `t0`.
pub(crate) fn remaining(budget: &Budget, t0: Instant) -> Budget {
    Budget {
        time: budget.time.map(|t| t.saturating_sub(t0.elapsed())),
        ..budget.clone()
    }
}

/// One search of `task`.
fn search_once(task: Task, config: &SearchConfig, budget: &Budget) -> (Status, Stats) {
    if !task.goal_reachable {
        return (Status::Unsolvable, Stats::default());
    }
    let t0 = Instant::now();
    let until = deadline(budget, t0);
    let Some(mut engine) = config.build_until(Arc::new(task), None, until) else {
        return (Status::BudgetExhausted(Exhausted::Time), Stats::default());
    };
    // The heuristics' set-up counts: the search gets what is left after it.
    let status = search::run(engine.as_mut(), &remaining(budget, t0));
    (status, engine.stats().clone())
}

/// Searches `task` level by level ([`hierarchy`]): each abstract plan becomes the
/// next level's subgoals; a failed refinement falls back to the full task alone.
fn search_levels(
    task: &Task,
    config: &SearchConfig,
    budget: &Budget,
    t0: Instant,
    layers: &[Layer],
) -> (Status, Stats) {
    let mut total = Stats::default();
    let mut subgoals: Vec<u32> = Vec::new();
    for level in 0..=layers.len() {
        let level_task = hierarchy::level_task(task, layers, level, &subgoals);
        let (status, stats) = search_once(level_task, config, &remaining(budget, t0));
        total.add(&stats);
        match status {
            Status::Solved(plan) => {
                subgoals = hierarchy::original_ops(task.operators.len(), &subgoals, &plan);
                if level == layers.len() {
                    return (Status::Solved(subgoals), total);
                }
            }
            // A relaxation of the task without subgoals has no plan: neither has it.
            Status::Unsolvable if subgoals.is_empty() => return (Status::Unsolvable, total),
            Status::Unsolvable => break,
            exhausted => return (exhausted, total),
        }
    }
    let (status, stats) = search_once(task.clone(), config, &remaining(budget, t0));
    total.add(&stats);
    (status, total)
}

fn to_step(name: &str) -> PlanStep {
    let mut words = name
        .trim_start_matches('(')
        .trim_end_matches(')')
        .split(' ')
        .map(str::to_string);
    PlanStep {
        action: words.next().unwrap_or_default(),
        args: words.collect(),
    }
}
