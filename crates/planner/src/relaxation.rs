//! The delete relaxation shared by the relaxed heuristics and the landmark generator:
//! unary operators (one per add effect), with negative conditions made positive.
//!
//! A fact `f` that some condition requires to be false gets a *complement* fact `¬f`,
//! true in a state exactly when `f` is false. For a basic fact, `¬f` is added by the
//! operators that delete `f`. For a derived fact, `¬f` holds when every rule for `f`
//! has a false body literal, so its rules are the products of the negated body literals
//! (as Fast Downward's negated axioms). A rule through which `f` depends on itself is
//! taken as false for free, and when the product is too large `¬f` is treated as
//! always reachable: both keep the relaxation an over-approximation (no false dead
//! ends).

use crate::deadline::Deadline;
use crate::state::Bits;
use crate::task::{Cost, FactId, OpId, Task};
use rustc_hash::FxHashMap;
use std::time::Instant;

/// Above this many negated rules for one derived fact, its complement is free.
const MAX_NEGATED_RULES: usize = 64;

/// A unary relaxed operator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unary {
    /// Preconditions (facts and complements).
    pub pre: Vec<FactId>,
    /// The fact or complement it adds.
    pub eff: FactId,
    /// The operator it comes from; `None` for axioms and negated axioms.
    pub op: Option<OpId>,
}

/// Unary operators with more preconditions than this are tested for dominance
/// against exact duplicates only ([`Relaxation::undominated`]).
pub const MAX_PRECONDITIONS_TO_TEST: usize = 5;

/// The relaxed task.
#[derive(Clone, Debug, Default)]
pub struct Relaxation {
    n_basic: usize,
    /// Base fact of each complement (complement `k` is fact `n_basic + k`).
    complement_of: Vec<FactId>,
    comp: FxHashMap<FactId, FactId>,
    /// Unary operators.
    pub unary: Vec<Unary>,
    /// Goal facts and complements.
    pub goal: Vec<FactId>,
}

impl Relaxation {
    /// Builds the relaxation of `task`.
    pub fn new(task: &Task) -> Self {
        Self::new_until(task, None).expect("no deadline to pass")
    }

    /// [`Relaxation::new`], giving up (`None`) once `until` has passed.
    pub fn new_until(task: &Task, until: Option<Instant>) -> Option<Self> {
        let deadline = Deadline::new(until);
        let mut r = Relaxation {
            n_basic: task.num_facts(),
            ..Self::default()
        };
        let mut needed: Vec<FactId> = Vec::new();
        for op in &task.operators {
            needed.extend(&op.pre_neg);
            op.cond.iter().for_each(|c| needed.extend(&c.pre_neg));
        }
        task.axioms.iter().for_each(|a| needed.extend(&a.body_neg));
        needed.extend(&task.goal_neg);
        let mut queue: Vec<FactId> = Vec::new();
        for f in needed {
            r.complement(f, &mut queue);
        }
        r.positive_unary(task, &mut queue, &deadline)?;
        let derived = DerivedRules::new(task);
        let deleters = deleters(task);
        while let Some(f) = queue.pop() {
            if deadline.passed() {
                return None;
            }
            r.complement_rules(task, f, &derived, &deleters, &mut queue);
        }
        r.goal = task.goal.clone();
        r.goal
            .extend(task.goal_neg.clone().into_iter().map(|f| r.comp[&f]));
        r.goal.sort_unstable();
        r.goal.dedup();
        (!deadline.passed_now()).then_some(r)
    }

    /// Which unary operators no other dominates, as Fast Downward's
    /// `RelaxationHeuristic::simplify`: `o1` dominates `o2` when both add the same
    /// fact, `pre(o1) ⊆ pre(o2)` and `cost(o1) ≤ cost(o2)`, one of the two strictly
    /// or, both equal, `o1` comes first. A dominated operator never gives a cheaper
    /// relaxed path, so h_max and h_add keep their values without it; only ties
    /// between supporters change. Operators with more than
    /// [`MAX_PRECONDITIONS_TO_TEST`] preconditions are tested against exact
    /// duplicates only (their subsets are too many). `cost` is each operator's cost.
    pub fn undominated(&self, cost: &[Cost]) -> Vec<bool> {
        crate::dominance::undominated(&self.unary, self.num_facts(), cost)
    }

    /// The complement of `f`, created (and queued for its rules) on first use.
    fn complement(&mut self, f: FactId, queue: &mut Vec<FactId>) -> FactId {
        if let Some(&c) = self.comp.get(&f) {
            return c;
        }
        let c = (self.n_basic + self.complement_of.len()) as FactId;
        self.complement_of.push(f);
        self.comp.insert(f, c);
        queue.push(f);
        c
    }

    fn with_complements(
        &mut self,
        pos: &[FactId],
        neg: &[FactId],
        queue: &mut Vec<FactId>,
    ) -> Vec<FactId> {
        let mut pre = pos.to_vec();
        for &f in neg {
            pre.push(self.complement(f, queue));
        }
        pre.sort_unstable();
        pre.dedup();
        pre
    }

    fn push(&mut self, pre: Vec<FactId>, eff: FactId, op: Option<OpId>) {
        if !pre.contains(&eff) {
            self.unary.push(Unary { pre, eff, op });
        }
    }

    /// The unary operators of the operators' and axioms' add effects; `None` once
    /// `deadline` has passed.
    fn positive_unary(
        &mut self,
        task: &Task,
        queue: &mut Vec<FactId>,
        deadline: &Deadline,
    ) -> Option<()> {
        for (i, op) in task.operators.iter().enumerate() {
            if deadline.passed() {
                return None;
            }
            let base = self.with_complements(&op.pre, &op.pre_neg, queue);
            for &a in &op.add {
                self.push(base.clone(), a, Some(i as OpId));
            }
            for c in op.cond.iter().filter(|c| c.add) {
                let mut pre = self.with_complements(&c.pre, &c.pre_neg, queue);
                pre.extend(&base);
                pre.sort_unstable();
                pre.dedup();
                self.push(pre, c.fact, Some(i as OpId));
            }
        }
        for ax in &task.axioms {
            let pre = self.with_complements(&ax.body, &ax.body_neg, queue);
            self.push(pre, ax.head, None);
        }
        Some(())
    }

    /// The rules that add the complement of `f` (`deleters[f]`: the operators that
    /// delete `f`, unconditionally or not, in order).
    fn complement_rules(
        &mut self,
        task: &Task,
        f: FactId,
        derived: &DerivedRules,
        deleters: &[Vec<u32>],
        queue: &mut Vec<FactId>,
    ) {
        let c = self.comp[&f];
        if !task.derived[f as usize] {
            for &i in &deleters[f as usize] {
                let op = &task.operators[i as usize];
                if op.del.contains(&f) {
                    let pre = self.with_complements(&op.pre, &op.pre_neg, queue);
                    self.push(pre, c, Some(i as OpId));
                }
                for ce in op.cond.iter().filter(|ce| !ce.add && ce.fact == f) {
                    let mut pre = self.with_complements(&op.pre, &op.pre_neg, queue);
                    pre.extend(self.with_complements(&ce.pre, &ce.pre_neg, queue));
                    pre.sort_unstable();
                    pre.dedup();
                    self.push(pre, c, Some(i as OpId));
                }
            }
            return;
        }
        // A rule through which `f` depends on itself is taken as false for free:
        // `¬f` then needs only the other rules false (an over-approximation; with
        // no other rule, `¬f` is free).
        let rules: Vec<&crate::task::Axiom> = derived.rules[f as usize]
            .iter()
            .map(|&a| &task.axioms[a as usize])
            .filter(|a| !derived.recursive(task, a))
            .collect();
        let size = rules.iter().try_fold(1usize, |acc, a| {
            acc.checked_mul(a.body.len() + a.body_neg.len())
        });
        if size.is_none_or(|s| s > MAX_NEGATED_RULES) {
            self.push(Vec::new(), c, None);
            return;
        }
        // One negated literal per rule, in every combination.
        let mut combos: Vec<Vec<FactId>> = vec![Vec::new()];
        for a in rules {
            let mut options: Vec<FactId> =
                a.body.iter().map(|&b| self.complement(b, queue)).collect();
            options.extend(&a.body_neg);
            combos = combos
                .iter()
                .flat_map(|prefix| {
                    options
                        .iter()
                        .map(move |&o| [prefix.as_slice(), &[o]].concat())
                })
                .collect();
        }
        for mut pre in combos {
            pre.sort_unstable();
            pre.dedup();
            self.push(pre, c, None);
        }
    }

    /// The basic fact that complement `f` negates; `None` when `f` is basic.
    pub fn negated(&self, f: FactId) -> Option<FactId> {
        (f as usize)
            .checked_sub(self.n_basic)
            .map(|k| self.complement_of[k])
    }

    /// The complement of basic fact `f`, where some condition needs one.
    pub fn complement_id(&self, f: FactId) -> Option<FactId> {
        self.comp.get(&f).copied()
    }

    /// Number of facts including complements.
    pub fn num_facts(&self) -> usize {
        self.n_basic + self.complement_of.len()
    }

    /// Whether fact or complement `f` holds in `state`.
    #[inline]
    pub fn holds(&self, f: FactId, state: &[u64]) -> bool {
        match (f as usize).checked_sub(self.n_basic) {
            None => state.bit(f),
            Some(k) => !state.bit(self.complement_of[k]),
        }
    }

    /// Calls `visit` with every fact and complement that holds in `state`.
    pub fn for_each_true(&self, state: &[u64], mut visit: impl FnMut(FactId)) {
        for (wi, &word) in state.iter().enumerate() {
            let mut w = word;
            while w != 0 {
                let f = (wi as u32) * 64 + w.trailing_zeros();
                w &= w - 1;
                if (f as usize) < self.n_basic {
                    visit(f);
                }
            }
        }
        for (k, &f) in self.complement_of.iter().enumerate() {
            if !state.bit(f) {
                visit((self.n_basic + k) as FactId);
            }
        }
    }

    /// A name for fact or complement `f`.
    pub fn fact_name<'t>(&self, task: &'t Task, f: FactId) -> std::borrow::Cow<'t, str> {
        match (f as usize).checked_sub(self.n_basic) {
            None => task.facts[f as usize].as_str().into(),
            Some(k) => format!("(not {})", task.facts[self.complement_of[k] as usize]).into(),
        }
    }
}

/// Per basic fact, the operators that delete it (unconditionally or by a conditional
/// effect), each once, in increasing order: so that the rules of a complement need
/// not scan every operator.
fn deleters(task: &Task) -> Vec<Vec<u32>> {
    let mut by_fact: Vec<Vec<u32>> = vec![Vec::new(); task.num_facts()];
    for (i, op) in task.operators.iter().enumerate() {
        let conditional = op.cond.iter().filter(|c| !c.add).map(|c| c.fact);
        for f in op.del.iter().copied().chain(conditional) {
            let list = &mut by_fact[f as usize];
            if list.last() != Some(&(i as u32)) {
                list.push(i as u32);
            }
        }
    }
    by_fact
}

/// The rules of each derived fact, and which derived facts depend on each other
/// through positive body literals (a cycle of the dependency graph).
struct DerivedRules {
    /// The axioms (indices) of each fact.
    rules: Vec<Vec<u32>>,
    /// The strongly connected component of each fact in the graph head → positive
    /// derived body literal.
    component: Vec<u32>,
}

impl DerivedRules {
    fn new(task: &Task) -> Self {
        let n = task.num_facts();
        let mut rules = vec![Vec::new(); n];
        for (i, a) in task.axioms.iter().enumerate() {
            rules[a.head as usize].push(i as u32);
        }
        let successors = |f: usize| {
            rules[f].iter().flat_map(|&a| {
                let body = &task.axioms[a as usize].body;
                body.iter().copied().filter(|&b| task.derived[b as usize])
            })
        };
        let component = strongly_connected(n, successors);
        DerivedRules { rules, component }
    }

    /// Whether `a`'s head depends on itself through `a`.
    fn recursive(&self, task: &Task, a: &crate::task::Axiom) -> bool {
        let head = self.component[a.head as usize];
        a.body
            .iter()
            .any(|&b| task.derived[b as usize] && self.component[b as usize] == head)
    }
}

/// The strongly connected component of each of `n` nodes (Tarjan's algorithm, without
/// recursion).
fn strongly_connected<I: Iterator<Item = FactId>>(
    n: usize,
    successors: impl Fn(usize) -> I,
) -> Vec<u32> {
    const NONE: u32 = u32::MAX;
    let (mut index, mut low, mut component) = (vec![NONE; n], vec![0u32; n], vec![NONE; n]);
    let (mut stack, mut on_stack, mut next, mut count) = (Vec::new(), vec![false; n], 0u32, 0u32);
    for root in 0..n {
        if index[root] != NONE {
            continue;
        }
        let mut calls: Vec<(usize, I)> = vec![(root, successors(root))];
        (index[root], low[root]) = (next, next);
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some((v, edges)) = calls.last_mut() {
            let v = *v;
            if let Some(w) = edges.next() {
                let w = w as usize;
                if index[w] == NONE {
                    (index[w], low[w]) = (next, next);
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    calls.push((w, successors(w)));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some((u, _)) = calls.last() {
                low[*u] = low[*u].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    component[w] = count;
                    if w == v {
                        break;
                    }
                }
                count += 1;
            }
        }
    }
    component
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{id_in, state, TaskBuilder};

    /// The rules of each fact or complement, by name, as `pre -> eff`.
    fn rules(task: &Task, r: &Relaxation) -> Vec<String> {
        let mut out: Vec<String> = r
            .unary
            .iter()
            .map(|u| {
                let pre: Vec<_> = u.pre.iter().map(|&f| r.fact_name(task, f)).collect();
                format!("{} -> {}", pre.join(" "), r.fact_name(task, u.eff))
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn a_unary_operator_is_dominated_by_a_cheaper_or_equal_one_with_fewer_preconditions() {
        let t = TaskBuilder::new(&["(x)", "(y)", "(z)", "(g)"], &[])
            .op("(a)", 2, &["(x)"], &["(g)"], &[])
            .op("(more-pre)", 2, &["(x)", "(y)"], &["(g)"], &[])
            .op("(cheaper)", 1, &["(x)", "(y)"], &["(g)"], &[])
            .op("(again)", 2, &["(x)"], &["(g)"], &[])
            .op("(dearer-no-pre)", 3, &[], &["(g)"], &[])
            .op("(other-effect)", 2, &["(x)", "(y)"], &["(z)"], &[])
            .goal(&["(g)"], &[])
            .build();
        let r = Relaxation::new(&t);
        let cost: Vec<Cost> = r
            .unary
            .iter()
            .map(|u| t.operators[u.op.unwrap() as usize].cost)
            .collect();
        let keep = r.undominated(&cost);
        let mut kept: Vec<&str> = (r.unary.iter().zip(&keep))
            .filter(|(_, &k)| k)
            .map(|(u, _)| t.operators[u.op.unwrap() as usize].name.as_str())
            .collect();
        kept.sort_unstable();
        assert_eq!(
            kept,
            ["(a)", "(cheaper)", "(dearer-no-pre)", "(other-effect)"]
        );
    }

    #[test]
    fn a_basic_complement_is_added_by_the_operators_that_delete_the_fact() {
        let t = TaskBuilder::new(&["(x)", "(y)", "(g)"], &[])
            .op("(drop)", 1, &["(y)"], &[], &["(x)"])
            .op("(go)", 1, &[], &["(g)"], &[])
            .not_pre(&["(x)"])
            .goal(&["(g)"], &["(y)"])
            .build();
        let r = Relaxation::new(&t);
        assert_eq!(r.num_facts(), 5, "complements of x and y");
        assert_eq!(rules(&t, &r), ["(not (x)) -> (g)", "(y) -> (not (x))"]);
        let s = state(&t, &["(x)"]);
        let holds: Vec<_> = (0..5)
            .filter(|&f| r.holds(f, &s))
            .map(|f| r.fact_name(&t, f))
            .collect();
        assert_eq!(holds, ["(x)", "(not (y))"]);
        let mut visited = Vec::new();
        r.for_each_true(&s, |f| visited.push(f));
        assert_eq!(visited, [id_in(&t, "(x)"), 4]);
        assert_eq!(r.goal, [id_in(&t, "(g)"), 4]);
    }

    #[test]
    fn a_deadline_that_has_passed_gives_no_relaxation() {
        let t = TaskBuilder::new(&["(x)", "(g)"], &[])
            .op("(go)", 1, &[], &["(g)"], &["(x)"])
            .goal(&["(g)"], &["(x)"])
            .build();
        let passed = Some(std::time::Instant::now());
        assert!(Relaxation::new_until(&t, passed).is_none());
        let later = std::time::Instant::now().checked_add(std::time::Duration::from_secs(3600));
        let r = Relaxation::new_until(&t, later).expect("an hour is enough");
        assert_eq!(rules(&t, &r), rules(&t, &Relaxation::new(&t)));
    }

    #[test]
    fn a_derived_complement_needs_one_false_body_literal_per_rule() {
        let t = TaskBuilder::new(&["(a)", "(b)", "(c)", "(g)"], &["(d)"])
            .axiom("(d)", &["(a)", "(b)"], &[])
            .axiom("(d)", &[], &["(c)"])
            .op("(go)", 1, &[], &["(g)"], &[])
            .not_pre(&["(d)"])
            .build();
        let r = Relaxation::new(&t);
        assert_eq!(r.num_facts(), 9);
        assert_eq!(
            rules(&t, &r),
            [
                "(a) (b) -> (d)",
                "(c) (not (a)) -> (not (d))",
                "(c) (not (b)) -> (not (d))",
                "(not (c)) -> (d)",
                "(not (d)) -> (g)",
            ]
        );
    }

    #[test]
    fn a_derived_complement_ignores_only_the_rules_through_which_it_is_recursive() {
        // p ← e, p ← q, q ← p: ¬p needs ¬e (the cycle's rules are taken as false).
        let t = TaskBuilder::new(&["(e)", "(g)"], &["(p)", "(q)"])
            .axiom("(p)", &["(e)"], &[])
            .axiom("(p)", &["(q)"], &[])
            .axiom("(q)", &["(p)"], &[])
            .op("(go)", 1, &[], &["(g)"], &[])
            .not_pre(&["(p)", "(q)"])
            .build();
        let r = Relaxation::new(&t);
        let rules = rules(&t, &r);
        assert!(
            rules.contains(&"(not (e)) -> (not (p))".to_string()),
            "{rules:?}"
        );
        assert!(rules.contains(&" -> (not (q))".to_string()), "{rules:?}");
        assert!(!rules.contains(&" -> (not (p))".to_string()), "{rules:?}");
    }

    #[test]
    fn a_positive_dependency_without_a_cycle_is_not_recursive() {
        // a ← u, u ← e: ¬a needs ¬u, which needs ¬e, although all are one stratum.
        let t = TaskBuilder::new(&["(e)", "(g)"], &["(a)", "(u)"])
            .axiom("(a)", &["(u)"], &[])
            .axiom("(u)", &["(e)"], &[])
            .op("(go)", 1, &[], &["(g)"], &[])
            .not_pre(&["(a)"])
            .build();
        let r = Relaxation::new(&t);
        let rules = rules(&t, &r);
        assert!(
            rules.contains(&"(not (u)) -> (not (a))".to_string()),
            "{rules:?}"
        );
        assert!(
            rules.contains(&"(not (e)) -> (not (u))".to_string()),
            "{rules:?}"
        );
    }

    #[test]
    fn components_are_the_cycles_of_the_graph() {
        // 0 → 1 → 2 → 0, 2 → 3, 4 alone.
        let edges: [&[u32]; 5] = [&[1], &[2], &[0, 3], &[], &[]];
        let c = strongly_connected(5, |v| edges[v].iter().copied());
        assert!(c[0] == c[1] && c[1] == c[2]);
        assert!(c[3] != c[0] && c[4] != c[0] && c[3] != c[4]);
    }
}
