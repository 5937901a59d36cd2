//! Plan post-processing by action elimination (Fink and Yang, 1992; Nakhost and
//! Müller's "Action Elimination", 2010): a step is dropped, with every later step that
//! it alone made applicable, when the rest of the plan still reaches the goal.
//!
//! Greedy search often leaves detours in its first plan — a block put down and picked
//! up again, a package loaded and unloaded — that no search with a better heuristic
//! would need to avoid: the plan is valid with or without them. Each pass walks the
//! plan once and simulates the rest of it for each candidate step, so a pass costs
//! O(n²) operator applications for a plan of n steps; passes repeat until one removes
//! nothing. The result is a subsequence of the plan, valid whenever the plan is, and
//! never costs more. A deadline, or [`MAX_WORK`] in all, stops the work between
//! candidates, with what has been removed so far kept.

use crate::state::{words_for, Bits};
use crate::successor::{applicable, is_goal, SuccessorGenerator};
use crate::task::{OpId, Task};
use std::time::Instant;

/// The work one elimination may spend, in state words copied by operator
/// applications (2^33: under a second here; visitall problem50's 3,002 steps over
/// 79 words take two passes, 0.05 s, and a twelfth of it). The bound is on work, not
/// time, so a run without a time limit still gives the same plan.
pub const MAX_WORK: u64 = 1 << 33;

/// `plan` (a valid plan of `task`) without its redundant steps, as far as `deadline`
/// and [`MAX_WORK`] allow.
pub fn eliminate(task: &Task, plan: &[OpId], deadline: Option<Instant>) -> Vec<OpId> {
    eliminate_within(task, plan, deadline, MAX_WORK)
}

/// [`eliminate`] with at most `work` state words copied.
fn eliminate_within(task: &Task, plan: &[OpId], deadline: Option<Instant>, work: u64) -> Vec<OpId> {
    let succ = SuccessorGenerator::new(task);
    let mut plan = plan.to_vec();
    let mut init = vec![0u64; words_for(task.num_facts())];
    for &f in &task.init {
        init.set_bit(f);
    }
    let mut scratch = Vec::new();
    succ.complete(&mut init, &mut scratch);
    if !reaches_goal(task, &succ, &init, &plan) {
        return plan;
    }
    let mut left = work;
    while let Some(shorter) = one_pass(task, &succ, &init, &plan, deadline, &mut left) {
        plan = shorter;
    }
    plan
}

/// Whether `plan`, applied from `state`, is applicable throughout and reaches the goal.
fn reaches_goal(task: &Task, succ: &SuccessorGenerator, state: &[u64], plan: &[OpId]) -> bool {
    let (mut s, mut next, mut scratch) = (state.to_vec(), Vec::new(), Vec::new());
    for &o in plan {
        let op = &task.operators[o as usize];
        if !applicable(op, &s) {
            return false;
        }
        succ.apply(task, o, &s, &mut next, &mut scratch);
        std::mem::swap(&mut s, &mut next);
    }
    is_goal(task, &s)
}

/// One pass over `plan` from `init`: the plan with each removable step (and the steps
/// that needed it) removed in turn, or `None` where nothing could be removed or the
/// deadline passed first. Each candidate is charged its suffix's length times the
/// state's words to `left`; none is tried once that would exceed it.
fn one_pass(
    task: &Task,
    succ: &SuccessorGenerator,
    init: &[u64],
    plan: &[OpId],
    deadline: Option<Instant>,
    left: &mut u64,
) -> Option<Vec<OpId>> {
    let mut plan = plan.to_vec();
    let mut removed_any = false;
    let (mut state, mut next, mut scratch) = (init.to_vec(), Vec::new(), Vec::new());
    let mut i = 0;
    while i < plan.len() {
        let cost = ((plan.len() - i) * state.len()) as u64;
        if cost > *left || deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        *left -= cost;
        match without_step(task, succ, &state, &plan[i..]) {
            Some(rest) => {
                plan.truncate(i);
                plan.extend(rest);
                removed_any = true;
            }
            None => {
                succ.apply(task, plan[i], &state, &mut next, &mut scratch);
                std::mem::swap(&mut state, &mut next);
                i += 1;
            }
        }
    }
    removed_any.then_some(plan)
}

/// `suffix` without its first step and the later steps that become inapplicable, if
/// what is left, applied from `state`, still reaches the goal.
fn without_step(
    task: &Task,
    succ: &SuccessorGenerator,
    state: &[u64],
    suffix: &[OpId],
) -> Option<Vec<OpId>> {
    let (mut s, mut next, mut scratch) = (state.to_vec(), Vec::new(), Vec::new());
    let mut kept = Vec::with_capacity(suffix.len());
    for &o in &suffix[1..] {
        let op = &task.operators[o as usize];
        if applicable(op, &s) {
            succ.apply(task, o, &s, &mut next, &mut scratch);
            std::mem::swap(&mut s, &mut next);
            kept.push(o);
        }
    }
    is_goal(task, &s).then_some(kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, TaskBuilder};

    /// A robot at a, b or c, and a key it may pick up at a.
    fn task() -> Task {
        TaskBuilder::new(&["(at a)", "(at b)", "(at c)", "(key)"], &["(done)"])
            .op("(go a b)", 1, &["(at a)"], &["(at b)"], &["(at a)"])
            .op("(go b a)", 1, &["(at b)"], &["(at a)"], &["(at b)"])
            .op("(go b c)", 1, &["(at b)"], &["(at c)"], &["(at b)"])
            .op("(take)", 5, &["(at a)"], &["(key)"], &[])
            .axiom("(done)", &["(at c)", "(key)"], &[])
            .init(&["(at a)"])
            .goal(&["(done)"], &[])
            .build()
    }

    fn ids(t: &Task, plan: &[&str]) -> Vec<OpId> {
        plan.iter()
            .map(|n| t.operators.iter().position(|o| o.name == *n).unwrap() as OpId)
            .collect()
    }

    fn eliminated(t: &Task, plan: &[&str]) -> Vec<String> {
        names(t, &eliminate(t, &ids(t, plan), None))
    }

    #[test]
    fn a_detour_and_the_steps_that_needed_it_are_removed() {
        let t = task();
        let plan = ["(go a b)", "(go b a)", "(take)", "(go a b)", "(go b c)"];
        // Dropping the first step also drops the step back, which needed it.
        assert_eq!(eliminated(&t, &plan), ["(take)", "(go a b)", "(go b c)"]);
    }

    #[test]
    fn a_plan_without_redundant_steps_is_kept_as_it_is() {
        let t = task();
        let plan = ["(take)", "(go a b)", "(go b c)"];
        assert_eq!(eliminated(&t, &plan), plan);
        // A repeated step that changes nothing goes.
        let repeated = ["(take)", "(take)", "(go a b)", "(go b c)"];
        assert_eq!(eliminated(&t, &repeated), plan);
    }

    #[test]
    fn the_work_bound_stops_the_pass_with_what_it_removed_so_far() {
        let t = task();
        let plan = ids(
            &t,
            &[
                "(take)", "(take)", "(go a b)", "(go b a)", "(go a b)", "(go b c)",
            ],
        );
        // The state is one word. Five are too few for the first candidate (a suffix
        // of six steps); six remove the repeated take, and the detour is not reached.
        assert_eq!(eliminate_within(&t, &plan, None, 5), plan);
        assert_eq!(
            names(&t, &eliminate_within(&t, &plan, None, 6)),
            ["(take)", "(go a b)", "(go b a)", "(go a b)", "(go b c)"]
        );
        assert_eq!(names(&t, &eliminate(&t, &plan, None)).len(), 3);
    }

    #[test]
    fn a_plan_that_does_not_reach_the_goal_is_returned_unchanged() {
        let t = task();
        let plan = ["(go a b)", "(go b c)"];
        assert_eq!(eliminated(&t, &plan), plan);
    }
}
