//! Only the facts the goal depends on, as Fast Downward's translator keeps only the
//! variables that are the goal's ancestors in the causal graph ("126 of 471 variables
//! necessary").
//!
//! A fact is relevant when the goal mentions it, or when it is a precondition of an
//! operator (or the condition of an effect, or the body of an axiom) that changes a
//! relevant fact. Effects on the other facts are dropped and operators left with no
//! effect are removed: those facts then keep their initial values, so states that
//! differ only in them are one state to the search, and the relaxed heuristics no
//! longer explore them. Every plan of the pruned task is a plan of the original one
//! (an operator kept needs only relevant facts, and a removed operator changes none),
//! and a plan of the original one is a plan of the pruned task once the steps that
//! change nothing the goal depends on are left out.

use crate::task::{Axiom, FactId, Operator};

/// Where a fact is changed: by an operator's unconditional effects (`None`) or by one
/// of its conditional effects (`Some(k)`).
type Change = (usize, Option<usize>);

/// Prunes `ops` and `axioms` to the facts the goal depends on (see the module docs);
/// returns the operators kept, with their costs, in their order.
pub(crate) fn prune<C>(
    ops: Vec<(Operator, C)>,
    axioms: &mut Vec<Axiom>,
    goal: impl IntoIterator<Item = FactId>,
    num_facts: usize,
) -> Vec<(Operator, C)> {
    let relevant = relevant_facts(&ops, axioms, goal, num_facts);
    tracing::debug!(
        relevant = relevant.iter().filter(|&&r| r).count(),
        facts = num_facts,
        "facts the goal depends on"
    );
    axioms.retain(|a| relevant[a.head as usize]);
    ops.into_iter()
        .filter_map(|(mut op, c)| {
            op.add.retain(|&f| relevant[f as usize]);
            op.del.retain(|&f| relevant[f as usize]);
            op.cond.retain(|e| relevant[e.fact as usize]);
            let changes = !(op.add.is_empty() && op.del.is_empty() && op.cond.is_empty());
            changes.then_some((op, c))
        })
        .collect()
}

/// Which facts the goal depends on.
fn relevant_facts<C>(
    ops: &[(Operator, C)],
    axioms: &[Axiom],
    goal: impl IntoIterator<Item = FactId>,
    num_facts: usize,
) -> Vec<bool> {
    let mut changed_by: Vec<Vec<Change>> = vec![Vec::new(); num_facts];
    for (i, (op, _)) in ops.iter().enumerate() {
        for &f in op.add.iter().chain(&op.del) {
            changed_by[f as usize].push((i, None));
        }
        for (k, e) in op.cond.iter().enumerate() {
            changed_by[e.fact as usize].push((i, Some(k)));
        }
    }
    let mut derived_by: Vec<Vec<usize>> = vec![Vec::new(); num_facts];
    for (i, a) in axioms.iter().enumerate() {
        derived_by[a.head as usize].push(i);
    }
    let mut need = Needed {
        relevant: vec![false; num_facts],
        stack: Vec::new(),
    };
    need.all(&goal.into_iter().collect::<Vec<_>>());
    let mut op_needed = vec![false; ops.len()];
    while let Some(f) = need.stack.pop() {
        for &(i, k) in &changed_by[f as usize] {
            let op = &ops[i].0;
            if !std::mem::replace(&mut op_needed[i], true) {
                need.all(&op.pre);
                need.all(&op.pre_neg);
            }
            if let Some(k) = k {
                need.all(&op.cond[k].pre);
                need.all(&op.cond[k].pre_neg);
            }
        }
        for &i in &derived_by[f as usize] {
            need.all(&axioms[i].body);
            need.all(&axioms[i].body_neg);
        }
    }
    need.relevant
}

/// The facts found relevant so far, and those whose dependencies are still to follow.
struct Needed {
    relevant: Vec<bool>,
    stack: Vec<FactId>,
}

impl Needed {
    /// Marks `facts` relevant.
    fn all(&mut self, facts: &[FactId]) {
        for &f in facts {
            if !std::mem::replace(&mut self.relevant[f as usize], true) {
                self.stack.push(f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::CondEffect;

    fn op(name: &str, pre: &[FactId], add: &[FactId], del: &[FactId]) -> (Operator, ()) {
        (crate::testing::operator(name, pre, add, del), ())
    }

    #[test]
    fn effects_on_facts_the_goal_does_not_depend_on_are_dropped() {
        // Facts: 0 goal, 1 needed for 0, 2 a trace left by the op adding 0 (read only
        // by op `c`, which changes nothing else), 3 changed only by `c`.
        let ops = vec![
            op("(a)", &[1], &[0, 2], &[1]),
            op("(b)", &[], &[1], &[]),
            op("(c)", &[2], &[3], &[]),
        ];
        let mut axioms = Vec::new();
        let kept = prune(ops, &mut axioms, [0], 4);
        let names: Vec<&str> = kept.iter().map(|(o, _)| o.name.as_str()).collect();
        assert_eq!(names, ["(a)", "(b)"], "(c) changes nothing the goal needs");
        assert_eq!(kept[0].0.add, [0], "the trace (2) is no longer added");
        assert_eq!(kept[0].0.del, [1], "the needed fact is still deleted");
    }

    #[test]
    fn conditions_of_relevant_effects_and_axiom_bodies_are_relevant() {
        // 0 derived from 1 and not 2; 1 added when 3 holds; 4 and 5 unrelated.
        let mut axioms = vec![
            Axiom {
                head: 0,
                body: vec![1],
                body_neg: vec![2],
            },
            Axiom {
                head: 4,
                body: vec![5],
                body_neg: Vec::new(),
            },
        ];
        let mut with_cond = op("(a)", &[], &[], &[]);
        with_cond.0.cond = vec![
            CondEffect {
                pre: vec![3],
                pre_neg: Vec::new(),
                fact: 1,
                add: true,
            },
            CondEffect {
                pre: vec![5],
                pre_neg: Vec::new(),
                fact: 5,
                add: false,
            },
        ];
        let ops = vec![
            with_cond,
            op("(b)", &[], &[3, 2], &[]),
            op("(c)", &[], &[5], &[]),
        ];
        let kept = prune(ops, &mut axioms, [0], 6);
        assert_eq!(axioms.len(), 1, "the axiom of 4 is not needed");
        assert_eq!(kept.len(), 2, "(c) only changes 5");
        assert_eq!(kept[0].0.cond.len(), 1, "the effect on 5 is dropped");
        assert_eq!(
            kept[1].0.add,
            [3, 2],
            "3 conditions a relevant effect, 2 an axiom"
        );
    }
}
