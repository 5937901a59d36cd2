//! The adaptive algorithm (PDDLStream's `adaptive`): the focused algorithm's optimistic
//! search, but an optimistic plan is not evaluated once and forgotten. Its stream plan
//! becomes a *skeleton* in a queue, and the solver alternates between searching for
//! new skeletons and sampling queued ones. PDDLStream splits wall-clock time between
//! the two; here the split counts work so that a seed gives the same plan on any
//! machine: each new skeleton buys `search_sample_ratio` binding steps per entry of
//! its stream plan (enough, at 1, to bind it once if its samplers succeed).
//!
//! Sampling a skeleton grows a tree of *bindings*: a binding has bound the skeleton's
//! first k stream instances to real outputs. Processing one takes the next result of
//! instance k+1 on the bound inputs that it has not branched on (calling the instance
//! when there is none) and gives it a child binding with as many attempts as its
//! own; the binding goes back into the queue with one more attempt unless the instance
//! is exhausted. Attempts count as complexity, as in PDDLStream: the queue is sampled
//! in order of (attempts, optimistic cost), only bindings with no more attempts than
//! the complexity level are processed, so a skeleton whose samplers succeed is bound
//! depth-first and one whose sampler keeps failing waits for a higher level. A complete
//! binding is the optimistic plan with real values, checked on the real facts; it is
//! the solution if it costs less than `success_cost` (any plan, by default, as in
//! PDDLStream) or no more than its optimistic cost; otherwise it is kept until an
//! optimistic plan is no cheaper or the search at the level finds none. When the
//! optimistic task has no plan, the queue is sampled, then the level rises and disabled
//! instances are enabled again.

use crate::bindings::StreamMap;
use crate::focused::{real_inputs, Achiever, Focused, Kind, OPT};
use crate::problem::StreamProblem;
use crate::report::{Outcome, Plan, Report};
use crate::session::{RawPlan, Session};
use crate::value::ObjectId;
use crate::Options;
use crate::SolveError;
use rustc_hash::FxHashMap;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::time::Instant;

/// Solves a stream problem with the adaptive algorithm.
pub fn solve_adaptive(
    problem: &mut StreamProblem,
    map: &StreamMap,
    options: &Options,
) -> Result<Report, SolveError> {
    let start = options.clock.now();
    let mut a = Adaptive {
        f: Focused::new(Session::new(problem, map, options)?),
        skeletons: Vec::new(),
        queue: BinaryHeap::new(),
        seq: 0,
        lean: true,
        best: None,
        budget: 0.0,
    };
    let mut level = options.initial_level;
    loop {
        if options.out_of_time(start) {
            return Ok(a.finish(Outcome::Timeout));
        }
        if let Some(plan) = a.sample_while(level, options, true) {
            return Ok(a.f.s.report(Outcome::Solved(plan)));
        }
        a.f.prepare(level);
        let o = a.f.explore(level);
        let extra = a.f.extra(&o);
        let raw = a.f.s.search_raw(start, Some(&extra))?;
        let stream_plan = raw.as_ref().map(|r| a.f.stream_plan(&o, r, a.lean));
        tracing::debug!(
            level,
            stream_calls = ?stream_plan.as_ref().map(Vec::len),
            queued = a.queue.len(),
            "adaptive: optimistic plan"
        );
        if options.verbose {
            a.trace(level, stream_plan.as_ref().map(Vec::len));
        }
        if let Some(raw) = &raw {
            if a.best.as_ref().is_some_and(|b| b.cost <= raw.cost + 1e-9) {
                // No optimistic plan is cheaper than the one in hand.
                return Ok(a.finish(Outcome::Infeasible));
            }
        }
        let found_nothing = match (raw, stream_plan) {
            (Some(raw), Some(plan)) if !plan.is_empty() => {
                a.budget += options.search_sample_ratio * plan.len() as f64;
                a.add_skeleton(plan, raw);
                false
            }
            (Some(raw), _) => {
                let checked = if a.lean {
                    a.f.s.checked_binding(&raw)
                } else {
                    a.f.s.checked_plan(&raw)
                };
                if let Some(plan) = checked {
                    return Ok(a.f.s.report(Outcome::Solved(plan)));
                }
                !std::mem::replace(&mut a.lean, false)
            }
            (None, _) => true,
        };
        if found_nothing {
            // Sample the queue (each binding about once) before the level rises.
            a.budget = options.search_sample_ratio * a.queue.len() as f64;
            if let Some(plan) = a.sample_while(level, options, true) {
                return Ok(a.f.s.report(Outcome::Solved(plan)));
            }
            if a.best.is_some() {
                return Ok(a.finish(Outcome::Infeasible));
            }
            if a.queue.is_empty() && a.f.disabled.is_empty() && !o.limited {
                return Ok(a.finish(Outcome::Infeasible));
            }
            if !a.f.raise(&mut level, options.max_level) {
                return Ok(a.finish(Outcome::LevelLimit));
            }
            a.lean = true;
        }
    }
}

/// An optimistic plan and the stream instances it needs, in evaluation order.
struct Skeleton {
    raw: RawPlan,
    plan: Vec<Achiever>,
}

/// A partial binding of a skeleton: its first `index` instances have real outputs.
struct Binding {
    skeleton: usize,
    index: usize,
    bound: FxHashMap<ObjectId, ObjectId>,
    /// How many of instance `index`'s results this binding has branched on.
    tried: usize,
}

/// A queued binding, ordered by attempts, then optimistic cost, then age.
struct Queued {
    attempts: u32,
    cost: f64,
    seq: u64,
    binding: Binding,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.attempts
            .cmp(&other.attempts)
            .then(self.cost.total_cmp(&other.cost))
            .then(self.seq.cmp(&other.seq))
    }
}

struct Adaptive<'p> {
    f: Focused<'p>,
    skeletons: Vec<Skeleton>,
    queue: BinaryHeap<Reverse<Queued>>,
    seq: u64,
    /// Whether stream plans take real facts as witnesses of quantified conditions.
    lean: bool,
    /// The cheapest checked plan whose real cost exceeded its optimistic cost: taken
    /// when no optimistic plan is cheaper.
    best: Option<Plan>,
    /// Binding steps left before the next search.
    budget: f64,
}

impl Adaptive<'_> {
    /// Whether the best queued binding is within the complexity level (its attempts
    /// count as complexity, as PDDLStream's).
    fn processable(&self, level: u32) -> bool {
        self.queue.peek().is_some_and(|q| q.0.attempts <= level)
    }

    /// The report when no optimistic plan can do better: the plan in hand, if any.
    fn finish(mut self, outcome: Outcome) -> Report {
        match self.best.take() {
            Some(plan) => self.f.s.report(Outcome::Solved(plan)),
            None => self.f.fail(outcome),
        }
    }

    fn trace(&self, level: u32, plan: Option<usize>) {
        let queued = self.queue.len();
        match plan {
            Some(n) => eprintln!(
                "level {level}: optimistic plan needs {n} stream evaluation(s); {queued} binding(s) queued"
            ),
            None => eprintln!(
                "level {level}: no optimistic plan; {queued} binding(s) queued, {} instance(s) disabled",
                self.f.disabled.len()
            ),
        }
    }

    fn push(&mut self, binding: Binding, attempts: u32) {
        let cost = self.skeletons[binding.skeleton].raw.cost;
        self.seq += 1;
        self.queue.push(Reverse(Queued {
            attempts,
            cost,
            seq: self.seq,
            binding,
        }));
    }

    /// Queues a new skeleton; the instances it calls first (on real inputs) are
    /// disabled in the optimistic search, so that the next search looks elsewhere.
    fn add_skeleton(&mut self, plan: Vec<Achiever>, raw: RawPlan) {
        for ach in plan
            .iter()
            .filter(|a| a.kind == Kind::Stream && a.inputs.iter().all(|&x| x < OPT))
        {
            let ri = self
                .f
                .s
                .instance(ach.stream, ach.inputs.clone(), ach.complexity);
            self.f.disabled.insert(ri);
        }
        self.skeletons.push(Skeleton { raw, plan });
        self.f.s.stats.skeletons += 1;
        let binding = Binding {
            skeleton: self.skeletons.len() - 1,
            index: 0,
            bound: FxHashMap::default(),
            tried: 0,
        };
        self.push(binding, 0);
    }

    /// Samples bindings within the level, while the budget lasts if `budgeted`; a
    /// plan when one completes and checks. Verbose runs print what the sampling did.
    fn sample_while(&mut self, level: u32, options: &Options, budgeted: bool) -> Option<Plan> {
        let calls = |a: &Self| a.f.s.stats.calls.values().map(|c| c.0).sum::<u32>();
        let (before, mut steps) = (calls(self), 0);
        let mut plan = None;
        while plan.is_none() && self.processable(level) && (!budgeted || self.budget >= 1.0) {
            self.budget -= f64::from(u8::from(budgeted));
            plan = self.sample();
            steps += 1;
        }
        if options.verbose && steps > 0 {
            eprintln!(
                "level {level}: sampled {steps} binding step(s), {} stream call(s); {} binding(s) queued{}",
                calls(self) - before,
                self.queue.len(),
                if plan.is_some() { ", a plan is bound" } else { "" }
            );
        }
        plan
    }

    /// Processes the best queued binding; a plan when it completes one that checks.
    fn sample(&mut self) -> Option<Plan> {
        let t = Instant::now();
        let plan = self.step();
        self.f.s.stats.sample_time += t.elapsed();
        plan
    }

    fn step(&mut self) -> Option<Plan> {
        let Reverse(q) = self.queue.pop()?;
        if self.best.as_ref().is_some_and(|b| b.cost <= q.cost + 1e-9) {
            return None;
        }
        let sk = &self.skeletons[q.binding.skeleton];
        let Some(ach) = sk.plan.get(q.binding.index).cloned() else {
            return self.complete(&q.binding);
        };
        let inputs = real_inputs(&ach.inputs, &q.binding.bound)?;
        if ach.kind == Kind::Check {
            if !self.f.s.predicate(ach.stream, &inputs) {
                let index = q.binding.index + 1;
                self.push(Binding { index, ..q.binding }, q.attempts);
            }
            return None;
        }
        self.extend(q, &ach, inputs);
        None
    }

    /// A complete binding: the plan if it checks and is good enough; otherwise it
    /// may become the plan in hand.
    fn complete(&mut self, b: &Binding) -> Option<Plan> {
        let sk = &self.skeletons[b.skeleton];
        let raw = self.f.bind(&sk.raw, &b.bound);
        let optimistic = sk.raw.cost;
        let Some(plan) = self.f.s.checked_binding(&raw) else {
            // The lean stream plan missed a fact the plan needs.
            self.lean = false;
            return None;
        };
        if plan.cost < self.f.s.options.success_cost || plan.cost <= optimistic + 1e-9 {
            return Some(plan);
        }
        if self.best.as_ref().is_none_or(|b| plan.cost < b.cost) {
            self.best = Some(plan);
        }
        None
    }

    /// Binds entry `ach` of `q`'s binding to the next result of its instance that
    /// the binding has not branched on (calling the instance if there is none): a
    /// child binding, and the binding back in the queue with one more attempt while
    /// more results may come.
    fn extend(&mut self, q: Queued, ach: &Achiever, inputs: Vec<ObjectId>) {
        let b = q.binding;
        let Some(ri) = self.f.plan_instance(ach, inputs, &b.bound) else {
            return;
        };
        let inst = &self.f.s.instances[ri];
        if b.tried >= inst.results.len() && !inst.exhausted {
            self.f.s.call(ri);
        }
        let inst = &self.f.s.instances[ri];
        let Some(out) = inst.results.get(b.tried).cloned() else {
            let exhausted = inst.exhausted;
            self.f.note_blocked(q.cost, ri);
            if !exhausted {
                self.push(b, q.attempts + 1);
            }
            return;
        };
        let more = !inst.exhausted || b.tried + 1 < inst.results.len();
        let mut bound = b.bound.clone();
        bound.extend(ach.outputs.iter().copied().zip(out));
        let child = Binding {
            skeleton: b.skeleton,
            index: b.index + 1,
            bound,
            tried: 0,
        };
        self.push(child, q.attempts);
        if more {
            let tried = b.tried + 1;
            self.push(Binding { tried, ..b }, q.attempts + 1);
        }
    }
}
