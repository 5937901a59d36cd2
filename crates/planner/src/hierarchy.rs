//! Hierarchical planning by abstraction levels (ABSTRIPS, as PDDLStream's
//! `ABSTRIPSLayer`): level k ignores the preconditions (and goal literals) of the
//! predicates named by layers k and beyond, so the first level plans coarsely;
//! each later level must execute the previous level's plan as ordered subgoals,
//! with whatever other actions it needs in between, and the last level is the full
//! task. A refinement that fails falls back to searching the full task, so layers
//! never make a solvable task unsolvable (PDDLStream gives up there).
//!
//! Subgoals are compiled into the task: facts `(subgoal@i)` for i = 0..=n over an
//! abstract plan of n steps, and for each step i a copy of its operator that needs
//! `(subgoal@i)` and advances it to `(subgoal@i+1)`; the goal asks for
//! `(subgoal@n)`. The originals stay, so the refinement may repeat an action.

use crate::task::{FactId, Operator, Task};

/// One abstraction layer: the predicates whose literals its level and the levels
/// above it ignore.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Layer {
    /// Predicates whose positive preconditions are dropped (lowercase names).
    #[serde(default)]
    pub pos_pre: Vec<String>,
    /// Predicates whose negative preconditions are dropped.
    #[serde(default)]
    pub neg_pre: Vec<String>,
}

impl Layer {
    /// A layer that drops the positive preconditions of `predicates`.
    pub fn positive(predicates: &[&str]) -> Layer {
        Layer {
            pos_pre: predicates.iter().map(|p| p.to_lowercase()).collect(),
            neg_pre: Vec::new(),
        }
    }
}

/// The predicate of a fact name `(on a b)`.
fn predicate(name: &str) -> &str {
    name.trim_start_matches('(')
        .split([' ', ')'])
        .next()
        .unwrap_or_default()
}

/// Which facts level `level` ignores, positive and negative.
fn ignored(task: &Task, layers: &[Layer], level: usize) -> (Vec<bool>, Vec<bool>) {
    let mark = |names: &dyn Fn(&Layer) -> &Vec<String>| -> Vec<bool> {
        task.facts
            .iter()
            .map(|f| {
                let p = predicate(f);
                layers[level..]
                    .iter()
                    .any(|l| names(l).iter().any(|n| n.eq_ignore_ascii_case(p)))
            })
            .collect()
    };
    (mark(&|l| &l.pos_pre), mark(&|l| &l.neg_pre))
}

/// The task of level `level` (`level == layers.len()`: the full task), made to
/// follow `subgoals` (operator ids of the previous level's plan) in order.
pub fn level_task(task: &Task, layers: &[Layer], level: usize, subgoals: &[u32]) -> Task {
    let mut t = task.clone();
    if level < layers.len() {
        let (pos, neg) = ignored(task, layers, level);
        let keep = |v: &mut Vec<FactId>, drop: &[bool]| v.retain(|&f| !drop[f as usize]);
        for op in &mut t.operators {
            keep(&mut op.pre, &pos);
            keep(&mut op.pre_neg, &neg);
        }
        keep(&mut t.goal, &pos);
        keep(&mut t.goal_neg, &neg);
    }
    if !subgoals.is_empty() {
        add_subgoals(&mut t, subgoals);
    }
    t
}

/// Compiles the ordered `subgoals` into `t` (see the module's documentation).
fn add_subgoals(t: &mut Task, subgoals: &[u32]) {
    let first = t.facts.len() as FactId;
    for i in 0..=subgoals.len() {
        t.facts.push(format!("(subgoal@{i})"));
        t.derived.push(false);
    }
    t.init.push(first);
    t.goal.push(first + subgoals.len() as FactId);
    for (i, &o) in subgoals.iter().enumerate() {
        let here = first + i as FactId;
        let mut op: Operator = t.operators[o as usize].clone();
        op.pre.push(here);
        op.del.push(here);
        op.add.push(here + 1);
        t.operators.push(op);
    }
}

/// Maps a plan of a level task made with `subgoals` back to the operators of the
/// original task of `n` operators (the copy for subgoal i stands for `subgoals[i]`).
pub fn original_ops(n: usize, subgoals: &[u32], plan: &[u32]) -> Vec<u32> {
    plan.iter()
        .map(|&o| match (o as usize).checked_sub(n) {
            Some(i) => subgoals[i],
            None => o,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::operator as op;

    /// Facts: 0 (at a), 1 (at b), 2 (seen x).
    fn task() -> Task {
        Task {
            facts: vec!["(at a)".into(), "(at b)".into(), "(seen x)".into()],
            derived: vec![false; 3],
            init: vec![0],
            goal: vec![2],
            goal_reachable: true,
            operators: vec![
                op("(go a b)", &[0], &[1], &[0]),
                op("(look b)", &[1], &[2], &[]),
            ],
            cost_scale: 1,
            ..Task::default()
        }
    }

    #[test]
    fn an_abstract_level_drops_the_named_preconditions_only() {
        let t = level_task(&task(), &[Layer::positive(&["AT"])], 0, &[]);
        assert!(t.operators.iter().all(|o| o.pre.is_empty()));
        assert_eq!(t.goal, vec![2]);
        let full = level_task(&task(), &[Layer::positive(&["at"])], 1, &[]);
        assert_eq!(full.operators, task().operators);
    }

    #[test]
    fn subgoals_chain_copies_of_the_abstract_plan() {
        let base = task();
        let t = level_task(&base, &[Layer::positive(&["at"])], 1, &[1]);
        assert_eq!(t.facts[3], "(subgoal@0)");
        assert_eq!(t.init, vec![0, 3]);
        assert_eq!(t.goal, vec![2, 4]);
        let copy = &t.operators[2];
        assert_eq!(copy.name, "(look b)");
        assert_eq!(
            (copy.pre.clone(), copy.add.clone()),
            (vec![1, 3], vec![2, 4])
        );
        assert_eq!(
            original_ops(base.operators.len(), &[1], &[0, 2]),
            vec![0, 1]
        );
    }
}
