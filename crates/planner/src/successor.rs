//! Applicable operators and successor states.
//!
//! Each operator is watched by one of its preconditions — the one that occurs in the
//! fewest operators, which tends to be a fact that is rarely true — so finding the
//! applicable operators of a state costs time in the operators whose watched fact
//! holds, not in all operators.

use crate::axioms::AxiomEvaluator;
use crate::state::Bits;
use crate::task::{FactId, OpId, Operator, Task};

/// Finds applicable operators and applies them.
pub struct SuccessorGenerator {
    watch: Vec<Vec<OpId>>,
    always: Vec<OpId>,
    axioms: AxiomEvaluator,
    /// Per operator, its conditional effects with one positive condition and no
    /// negative one, as (condition, fact, add), in one flat list (most conditional
    /// effects are such; reading them needs no pointer per effect).
    simple_start: Vec<u32>,
    simple: Vec<(FactId, FactId, bool)>,
    /// Per operator, the indices of its other conditional effects.
    general: Vec<Vec<u32>>,
}

/// Whether `op` is applicable in `state`.
#[inline]
pub fn applicable(op: &Operator, state: &[u64]) -> bool {
    op.pre.iter().all(|&f| state.bit(f)) && !op.pre_neg.iter().any(|&f| state.bit(f))
}

impl SuccessorGenerator {
    /// Indexes a task's operators.
    pub fn new(task: &Task) -> Self {
        let n = task.num_facts();
        let mut occurrences = vec![0u32; n];
        for op in &task.operators {
            for &f in &op.pre {
                occurrences[f as usize] += 1;
            }
        }
        let mut watch = vec![Vec::new(); n];
        let mut always = Vec::new();
        for (i, op) in task.operators.iter().enumerate() {
            match op
                .pre
                .iter()
                .min_by_key(|&&f| (occurrences[f as usize], std::cmp::Reverse(f)))
            {
                Some(&f) => watch[f as usize].push(i as OpId),
                None => always.push(i as OpId),
            }
        }
        let mut simple_start = vec![0];
        let mut simple = Vec::new();
        let mut general = Vec::with_capacity(task.operators.len());
        for op in &task.operators {
            let mut other = Vec::new();
            for (i, c) in op.cond.iter().enumerate() {
                match (&c.pre[..], c.pre_neg.is_empty()) {
                    (&[p], true) => simple.push((p, c.fact, c.add)),
                    _ => other.push(i as u32),
                }
            }
            simple_start.push(simple.len() as u32);
            general.push(other);
        }
        SuccessorGenerator {
            watch,
            always,
            axioms: AxiomEvaluator::new(task),
            simple_start,
            simple,
            general,
        }
    }

    /// Appends the operators applicable in `state` to `out`, in ascending id order.
    pub fn applicable_ops(&self, task: &Task, state: &[u64], out: &mut Vec<OpId>) {
        let start = out.len();
        for (wi, &word) in state.iter().enumerate() {
            let mut w = word;
            while w != 0 {
                let f = (wi as u32) * 64 + w.trailing_zeros();
                w &= w - 1;
                if let Some(ops) = self.watch.get(f as usize) {
                    for &o in ops {
                        if applicable(&task.operators[o as usize], state) {
                            out.push(o);
                        }
                    }
                }
            }
        }
        out.extend(
            self.always
                .iter()
                .copied()
                .filter(|&o| applicable(&task.operators[o as usize], state)),
        );
        out[start..].sort_unstable();
    }

    /// Writes the successor of `state` under operator `id` of `task` into `next`
    /// (derived facts included). Conditions are read in `state`; deletes come
    /// before adds.
    pub fn apply(
        &self,
        task: &Task,
        id: OpId,
        state: &[u64],
        next: &mut Vec<u64>,
        scratch: &mut Vec<u32>,
    ) {
        let op = &task.operators[id as usize];
        next.clear();
        next.extend_from_slice(state);
        // The conditional adds wait in `scratch` until the deletes are done (the
        // axiom evaluator clears it before its own use).
        scratch.clear();
        let id = id as usize;
        let mut effect = |fact: FactId, add: bool| {
            if add {
                scratch.push(fact);
            } else {
                next.clear_bit(fact);
            }
        };
        let simple =
            &self.simple[self.simple_start[id] as usize..self.simple_start[id + 1] as usize];
        for &(p, fact, add) in simple {
            if state.bit(p) {
                effect(fact, add);
            }
        }
        for &i in &self.general[id] {
            let c = &op.cond[i as usize];
            if c.pre.iter().all(|&f| state.bit(f)) && !c.pre_neg.iter().any(|&f| state.bit(f)) {
                effect(c.fact, c.add);
            }
        }
        for &f in &op.del {
            next.clear_bit(f);
        }
        for &f in op.add.iter().chain(scratch.iter()) {
            next.set_bit(f);
        }
        self.axioms.evaluate(next, scratch);
    }

    /// Completes an initial assignment of basic facts with its derived facts.
    pub fn complete(&self, state: &mut [u64], scratch: &mut Vec<u32>) {
        self.axioms.evaluate(state, scratch);
    }
}

/// Whether `state` satisfies the task's goal.
pub fn is_goal(task: &Task, state: &[u64]) -> bool {
    task.goal.iter().all(|&f| state.bit(f)) && !task.goal_neg.iter().any(|&f| state.bit(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, state, TaskBuilder};

    fn task() -> Task {
        TaskBuilder::new(&["(p)", "(q)", "(r)", "(s)"], &["(d)"])
            .op("(need-p)", 1, &["(p)"], &["(r)"], &["(p)"])
            .op("(need-q-not-r)", 1, &["(q)"], &["(s)"], &[])
            .not_pre(&["(r)"])
            .op("(always)", 1, &[], &[], &[])
            .when(&["(p)"], "(q)", false)
            .when(&["(q)"], "(p)", true)
            .op("(keep-p)", 1, &["(p)", "(q)"], &["(p)"], &["(p)"])
            .axiom("(d)", &["(s)"], &[])
            .build()
    }

    fn applicable_names(t: &Task, facts: &[&str]) -> Vec<String> {
        let mut out = Vec::new();
        SuccessorGenerator::new(t).applicable_ops(t, &state(t, facts), &mut out);
        names(t, &out)
    }

    fn after(t: &Task, op: usize, facts: &[&str]) -> Vec<String> {
        let succ = SuccessorGenerator::new(t);
        let mut next = Vec::new();
        succ.apply(t, op as OpId, &state(t, facts), &mut next, &mut Vec::new());
        (0..t.num_facts())
            .filter(|&f| next.bit(f as FactId))
            .map(|f| t.facts[f].clone())
            .collect()
    }

    #[test]
    fn applicable_operators_come_in_id_order_and_respect_negative_preconditions() {
        let t = task();
        assert_eq!(
            applicable_names(&t, &["(p)", "(q)"]),
            ["(need-p)", "(need-q-not-r)", "(always)", "(keep-p)"]
        );
        assert_eq!(applicable_names(&t, &["(q)", "(r)"]), ["(always)"]);
        assert_eq!(applicable_names(&t, &[]), ["(always)"]);
    }

    #[test]
    fn effect_conditions_are_read_in_the_state_before_the_operator() {
        let t = task();
        // p deletes q and q adds p, both judged before either applies.
        assert_eq!(after(&t, 2, &["(p)", "(q)"]), ["(p)"]);
        assert_eq!(after(&t, 2, &["(q)"]), ["(p)", "(q)"]);
    }

    #[test]
    fn an_add_wins_over_a_delete_and_derived_facts_follow() {
        let t = task();
        assert_eq!(after(&t, 3, &["(p)", "(q)"]), ["(p)", "(q)"]);
        assert_eq!(after(&t, 0, &["(p)"]), ["(r)"]);
        assert_eq!(after(&t, 1, &["(q)"]), ["(q)", "(s)", "(d)"]);
        assert!(is_goal(
            &TaskBuilder::new(&["(p)"], &[]).goal(&[], &["(p)"]).build(),
            &[0]
        ));
    }
}
