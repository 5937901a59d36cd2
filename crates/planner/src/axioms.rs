//! Derived facts: stratification of ground axioms, and their evaluation in a state
//! (stratum by stratum, with counters, as Fast Downward's axiom evaluator does).

use crate::error::PlanError;
use crate::state::Bits;
use crate::task::{Axiom, FactId, Task};

/// Sorts axioms by stratum. Returns the axioms and the start index of each stratum
/// (plus a final end index).
pub fn stratify(
    axioms: Vec<Axiom>,
    facts: &[String],
    derived: &[bool],
) -> Result<(Vec<Axiom>, Vec<usize>), PlanError> {
    let n = facts.len();
    // Graph over facts: body fact -> head fact, for derived body facts.
    let mut edges: Vec<Vec<(u32, bool)>> = vec![Vec::new(); n];
    for a in &axioms {
        for &b in &a.body {
            if derived[b as usize] {
                edges[b as usize].push((a.head, false));
            }
        }
        for &b in &a.body_neg {
            if derived[b as usize] {
                edges[b as usize].push((a.head, true));
            }
        }
    }
    let comp = tarjan(&edges);
    // Components come out in reverse topological order; levels in topological order.
    let n_comp = comp.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut level = vec![0usize; n_comp];
    let mut order: Vec<usize> = (0..n).filter(|&f| derived[f]).collect();
    order.sort_by_key(|&f| std::cmp::Reverse(comp[f]));
    for &f in &order {
        for &(h, neg) in &edges[f] {
            let (cf, ch) = (comp[f] as usize, comp[h as usize] as usize);
            if cf == ch && neg {
                return Err(PlanError::Unstratifiable(facts[h as usize].clone()));
            }
            let need = level[cf] + usize::from(neg);
            if level[ch] < need {
                level[ch] = need;
            }
        }
    }
    let mut axioms = axioms;
    axioms.sort_by_key(|a| level[comp[a.head as usize] as usize]);
    let mut starts = Vec::new();
    let mut prev = usize::MAX;
    for (i, a) in axioms.iter().enumerate() {
        let l = level[comp[a.head as usize] as usize];
        if l != prev {
            starts.push(i);
            prev = l;
        }
    }
    starts.push(axioms.len());
    Ok((axioms, starts))
}

/// The axioms whose heads something needs (as Fast Downward's translator keeps only
/// the necessary axiom literals): a derived fact is needed when a goal, an
/// operator's precondition or an effect's condition mentions it, or the body of an
/// axiom of a needed fact does. The others' facts are then never derived, which no
/// condition reads.
pub(crate) fn relevant(
    axioms: Vec<Axiom>,
    derived: &[bool],
    conditions: impl IntoIterator<Item = FactId>,
) -> Vec<Axiom> {
    let mut needed = vec![false; derived.len()];
    let mut stack: Vec<FactId> = Vec::new();
    let need = |f: FactId, needed: &mut Vec<bool>, stack: &mut Vec<FactId>| {
        if derived[f as usize] && !needed[f as usize] {
            needed[f as usize] = true;
            stack.push(f);
        }
    };
    for f in conditions {
        need(f, &mut needed, &mut stack);
    }
    let mut by_head: Vec<Vec<u32>> = vec![Vec::new(); derived.len()];
    for (i, a) in axioms.iter().enumerate() {
        by_head[a.head as usize].push(i as u32);
    }
    while let Some(f) = stack.pop() {
        for &i in &by_head[f as usize] {
            let a = &axioms[i as usize];
            for &b in a.body.iter().chain(&a.body_neg) {
                need(b, &mut needed, &mut stack);
            }
        }
    }
    axioms
        .into_iter()
        .filter(|a| needed[a.head as usize])
        .collect()
}

/// Strongly connected components (iterative Tarjan); returns a component id per node.
fn tarjan(edges: &[Vec<(u32, bool)>]) -> Vec<u32> {
    let n = edges.len();
    let mut index = vec![u32::MAX; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![u32::MAX; n];
    let mut stack = Vec::new();
    let mut next_index = 0u32;
    let mut next_comp = 0u32;
    for root in 0..n {
        if index[root] != u32::MAX {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = next_index;
        low[root] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            if let Some(&(w, _)) = edges[v].get(*i) {
                *i += 1;
                let w = w as usize;
                if index[w] == u32::MAX {
                    index[w] = next_index;
                    low[w] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp[w] = next_comp;
                        if w == v {
                            break;
                        }
                    }
                    next_comp += 1;
                }
            }
        }
    }
    comp
}

/// Evaluates derived facts in a state.
#[derive(Clone, Debug, Default)]
pub struct AxiomEvaluator {
    layers: Vec<(usize, usize)>,
    /// Per axiom: positive body facts of its own stratum.
    same: Vec<Vec<FactId>>,
    /// Per axiom: positive body facts of lower strata or basic.
    lower: Vec<Vec<FactId>>,
    neg: Vec<Vec<FactId>>,
    heads: Vec<FactId>,
    /// Per fact: axioms of the fact's stratum that have it in their positive body.
    watchers: Vec<Vec<u32>>,
    derived_facts: Vec<FactId>,
}

impl AxiomEvaluator {
    /// Prepares the evaluator for a task.
    pub fn new(task: &Task) -> Self {
        let n = task.num_facts();
        let mut stratum_of = vec![usize::MAX; n];
        let layers: Vec<(usize, usize)> =
            task.axiom_layers.windows(2).map(|w| (w[0], w[1])).collect();
        for (k, &(s, e)) in layers.iter().enumerate() {
            for a in &task.axioms[s..e] {
                stratum_of[a.head as usize] = k;
            }
        }
        let mut ev = AxiomEvaluator {
            layers: layers.clone(),
            watchers: vec![Vec::new(); n],
            derived_facts: (0..n as FactId)
                .filter(|&f| task.derived[f as usize])
                .collect(),
            ..Self::default()
        };
        for (k, &(s, e)) in layers.iter().enumerate() {
            for (i, a) in task.axioms[s..e].iter().enumerate() {
                let id = (s + i) as u32;
                let (same, lower): (Vec<FactId>, Vec<FactId>) =
                    a.body.iter().partition(|&&b| stratum_of[b as usize] == k);
                for &b in &same {
                    ev.watchers[b as usize].push(id);
                }
                ev.same.push(same);
                ev.lower.push(lower);
                ev.neg.push(a.body_neg.clone());
                ev.heads.push(a.head);
            }
        }
        ev
    }

    /// Whether there is anything to evaluate.
    pub fn is_empty(&self) -> bool {
        self.heads.is_empty()
    }

    /// Recomputes every derived fact of `state` from its basic facts.
    pub fn evaluate(&self, state: &mut [u64], scratch: &mut Vec<u32>) {
        if self.heads.is_empty() {
            return;
        }
        for &f in &self.derived_facts {
            state.clear_bit(f);
        }
        scratch.clear();
        scratch.resize(self.heads.len(), u32::MAX);
        let mut queue: Vec<FactId> = Vec::new();
        for &(s, e) in &self.layers {
            #[allow(clippy::needless_range_loop)]
            for a in s..e {
                let active = self.lower[a].iter().all(|&f| state.bit(f))
                    && !self.neg[a].iter().any(|&f| state.bit(f));
                if !active {
                    continue;
                }
                scratch[a] = self.same[a].len() as u32;
                if scratch[a] == 0 && !state.bit(self.heads[a]) {
                    state.set_bit(self.heads[a]);
                    queue.push(self.heads[a]);
                }
            }
            while let Some(f) = queue.pop() {
                for &a in &self.watchers[f as usize] {
                    let c = &mut scratch[a as usize];
                    if *c == u32::MAX || *c == 0 {
                        continue;
                    }
                    *c -= 1;
                    let h = self.heads[a as usize];
                    if *c == 0 && !state.bit(h) {
                        state.set_bit(h);
                        queue.push(h);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{id_in, state, TaskBuilder};

    #[test]
    fn only_the_axioms_something_needs_are_kept() {
        // Facts 0, 1 basic; 2 <- 3, 3 <- 0 (needed through 2); 4 <- 1 (needed by no one).
        let derived = [false, false, true, true, true];
        let ax = |head, body: &[FactId], body_neg: &[FactId]| Axiom {
            head,
            body: body.to_vec(),
            body_neg: body_neg.to_vec(),
        };
        let axioms = vec![ax(2, &[], &[3]), ax(3, &[0], &[]), ax(4, &[1], &[])];
        let kept = relevant(axioms.clone(), &derived, [0, 2]);
        assert_eq!(kept, axioms[..2].to_vec());
        assert!(relevant(axioms, &derived, [0, 1]).is_empty());
    }

    /// Reachability along edges as recursive axioms, and a negated derived fact above.
    fn chain() -> Task {
        TaskBuilder::new(
            &["(start)", "(e a b)", "(e b c)", "(e c d)"],
            &["(r a)", "(r b)", "(r c)", "(r d)", "(cut)"],
        )
        .axiom("(cut)", &[], &["(r d)"])
        .axiom("(r d)", &["(r c)", "(e c d)"], &[])
        .axiom("(r c)", &["(r b)", "(e b c)"], &[])
        .axiom("(r b)", &["(r a)", "(e a b)"], &[])
        .axiom("(r a)", &["(start)"], &[])
        .build()
    }

    fn derived_true(task: &Task, s: &[u64]) -> Vec<String> {
        (0..task.num_facts())
            .filter(|&f| task.derived[f] && s.bit(f as FactId))
            .map(|f| task.facts[f].clone())
            .collect()
    }

    #[test]
    fn a_negated_derived_fact_lies_in_a_higher_stratum() {
        let t = chain();
        assert_eq!(t.axiom_layers.len(), 3, "two strata");
        let first = &t.axioms[t.axiom_layers[1]..];
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].head, id_in(&t, "(cut)"));
    }

    #[test]
    fn evaluation_follows_recursion_and_negation_and_clears_stale_facts() {
        let t = chain();
        let ev = AxiomEvaluator::new(&t);
        let mut s = state(&t, &["(start)", "(e a b)", "(e b c)", "(r d)"]);
        ev.evaluate(&mut s, &mut Vec::new());
        assert_eq!(derived_true(&t, &s), ["(r a)", "(r b)", "(r c)", "(cut)"]);
        let mut s = state(&t, &["(start)", "(e a b)", "(e b c)", "(e c d)", "(cut)"]);
        ev.evaluate(&mut s, &mut Vec::new());
        assert_eq!(derived_true(&t, &s), ["(r a)", "(r b)", "(r c)", "(r d)"]);
        let mut s = state(&t, &["(e a b)", "(e b c)", "(e c d)"]);
        ev.evaluate(&mut s, &mut Vec::new());
        assert_eq!(derived_true(&t, &s), ["(cut)"]);
    }

    #[test]
    fn negation_through_a_cycle_is_refused_with_the_fact() {
        let facts: Vec<String> = ["(b)", "(p)", "(q)"].map(String::from).to_vec();
        let axioms = vec![
            Axiom {
                head: 1,
                body: vec![0],
                body_neg: vec![2],
            },
            Axiom {
                head: 2,
                body: vec![1],
                body_neg: vec![],
            },
        ];
        let err = stratify(axioms, &facts, &[false, true, true]).unwrap_err();
        assert!(
            matches!(&err, PlanError::Unstratifiable(f) if f == "(p)" || f == "(q)"),
            "{err}"
        );
    }
}
