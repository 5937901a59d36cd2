//! Delete-relaxation heuristics over unary operators: h_max, h_add and h_FF (with
//! preferred operators from the relaxed plan). The unary operators come from
//! [`Relaxation`]: conditional effects add their conditions, axioms cost nothing, and
//! negative conditions are positive conditions on complement facts.

use crate::heuristic::{CostType, Heuristic};
use crate::relaxation::Relaxation;
use crate::state::StateId;
use crate::task::{Cost, FactId, OpId, Task};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::time::Instant;

/// Which relaxed heuristic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelaxedKind {
    /// Maximum over preconditions (admissible).
    Max,
    /// Sum over preconditions.
    Add,
    /// The cost of a relaxed plan extracted from h_add supporters.
    Ff,
}

const INF: Cost = Cost::MAX / 4;

/// Largest unary cost for which the exploration uses buckets instead of a heap.
const MAX_BUCKET_COST: Cost = 100;

/// Costs from here on go to the heap (the sums of h_add can grow far past the
/// operators' costs). The bucket vector grows to the largest cost pushed below it, so
/// the limit bounds it to about 1.5 MB: at 2^22, quantum-layout p11's first evaluation
/// spent 0.26 s growing a 100 MB vector of empty buckets.
const BUCKET_LIMIT: Cost = 1 << 16;

/// The exploration's priority queue: buckets for small integer costs (LIFO within a
/// bucket, as Fast Downward's), a binary heap otherwise.
#[derive(Default)]
struct Queue {
    buckets: Vec<Vec<FactId>>,
    /// Bit `c` is set while bucket `c` may hold entries, so that popping skips 64
    /// empty buckets a word (h_add's sums leave long runs of them: on quantum-layout
    /// p11 the scan bucket by bucket was a quarter of the search's time).
    occupied: Vec<u64>,
    current: usize,
    /// One past the highest bucket pushed to since the last clear: clearing and
    /// popping never scan beyond it (the bucket vector keeps its largest size, which
    /// h_add's sums can make millions long).
    top: usize,
    heap: BinaryHeap<Reverse<(Cost, FactId)>>,
    use_buckets: bool,
}

impl Queue {
    /// Empties both the buckets and the heap (an exploration that switched to the
    /// heap and stopped early leaves entries in it, which must not reach the next).
    fn clear(&mut self) {
        let to = self.top.min(self.buckets.len());
        let from = self.current.min(to);
        for b in &mut self.buckets[from..to] {
            b.clear();
        }
        let words = to.div_ceil(64).min(self.occupied.len());
        self.occupied[..words].fill(0);
        self.current = 0;
        self.top = 0;
        self.heap.clear();
    }

    #[inline(always)]
    fn push(&mut self, c: Cost, f: FactId) {
        if self.use_buckets && c < BUCKET_LIMIT {
            let c = c as usize;
            if c >= self.buckets.len() {
                self.buckets.resize_with(c + 1, Vec::new);
                self.occupied.resize(c / 64 + 1, 0);
            }
            self.buckets[c].push(f);
            self.occupied[c / 64] |= 1 << (c % 64);
            self.top = self.top.max(c + 1);
        } else {
            self.push_to_heap(c, f);
        }
    }

    /// [`Queue::push`] of a cost the buckets do not take (kept out of line, so that
    /// the bucket path inlines small).
    #[inline(never)]
    fn push_to_heap(&mut self, c: Cost, f: FactId) {
        if self.use_buckets {
            self.spill();
        }
        self.heap.push(Reverse((c, f)));
    }

    /// Moves what the buckets hold into the heap, which serves from now on.
    fn spill(&mut self) {
        self.use_buckets = false;
        let to = self.top.min(self.buckets.len());
        let from = self.current.min(to);
        for (c, b) in self.buckets[..to].iter_mut().enumerate().skip(from) {
            self.heap
                .extend(b.drain(..).map(|f| Reverse((c as Cost, f))));
        }
        let words = to.div_ceil(64).min(self.occupied.len());
        self.occupied[..words].fill(0);
        self.current = 0;
        self.top = 0;
    }

    #[inline]
    fn pop(&mut self) -> Option<(Cost, FactId)> {
        if !self.use_buckets {
            return self.heap.pop().map(|Reverse(x)| x);
        }
        while self.current < self.top {
            if let Some(f) = self.buckets[self.current].pop() {
                return Some((self.current as Cost, f));
            }
            self.occupied[self.current / 64] &= !(1 << (self.current % 64));
            self.current = self.next_occupied(self.current);
        }
        None
    }

    /// The first bucket from `from` on whose bit is set, or `top` if none is.
    fn next_occupied(&self, from: usize) -> usize {
        let mut w = from / 64;
        let mut bits = self.occupied[w] & (!0u64 << (from % 64));
        while bits == 0 {
            w += 1;
            if w * 64 >= self.top {
                return self.top;
            }
            bits = self.occupied[w];
        }
        (w * 64 + bits.trailing_zeros() as usize).min(self.top)
    }
}
const NO_OP: OpId = OpId::MAX;

/// The bit of a `precond_of` entry marking a group with a single precondition (most
/// of the unary operators of conditional effects: rubiks-cube's are all such).
const SINGLE: u32 = 1 << 31;

/// Per-evaluation state of a unary operator, valid only when `stamp` is the current
/// generation (so an evaluation resets only what it touches).
#[derive(Clone, Copy, Default)]
struct Counter {
    unsat: u32,
    stamp: u32,
    acc: Cost,
}

/// A delete-relaxation heuristic.
pub struct Relaxed {
    kind: RelaxedKind,
    relaxation: Relaxation,
    /// Unary operators with equal preconditions and cost are one group with several
    /// effects, so an evaluation touches one counter for all of them.
    pre_start: Vec<u32>,
    pre: Vec<FactId>,
    cost: Vec<Cost>,
    eff_start: Vec<u32>,
    /// (fact, operator) of each effect.
    effs: Vec<(FactId, OpId)>,
    eff_group: Vec<u32>,
    op_cost: Vec<Cost>,
    precond_of_start: Vec<u32>,
    /// The groups each fact is a precondition of; [`SINGLE`] marks a group with that
    /// one precondition, which fires at once without its counter.
    precond_of: Vec<u32>,
    // Scratch, reset per evaluation.
    fact_cost: Vec<Cost>,
    supporter: Vec<u32>,
    counters: Vec<Counter>,
    queue: Queue,
    bucketable: bool,
    generation: u32,
    no_pre: Vec<u32>,
    op_marked: Vec<bool>,
    fact_marked: Vec<bool>,
    is_goal: Vec<bool>,
    scratch_facts: Vec<FactId>,
    /// The relaxed plan's scratch: facts to support, facts and operators marked.
    plan_stack: Vec<FactId>,
    marked_facts: Vec<FactId>,
    marked_ops: Vec<OpId>,
}

impl Relaxed {
    /// Builds the unary operators of `task`.
    pub fn new(task: Arc<Task>, kind: RelaxedKind, cost_type: CostType) -> Self {
        Self::new_until(task, kind, cost_type, None).expect("no deadline to pass")
    }

    /// [`Relaxed::new`], giving up (`None`) once `until` has passed.
    pub fn new_until(
        task: Arc<Task>,
        kind: RelaxedKind,
        cost_type: CostType,
        until: Option<Instant>,
    ) -> Option<Self> {
        let relaxation = Relaxation::new_until(&task, until)?;
        let n = relaxation.num_facts();
        let mut h = Relaxed {
            kind,
            pre_start: vec![0],
            pre: Vec::new(),
            cost: Vec::new(),
            eff_start: vec![0],
            effs: Vec::new(),
            eff_group: Vec::new(),
            op_cost: task
                .operators
                .iter()
                .map(|o| cost_type.cost(&task, o))
                .collect(),
            precond_of_start: Vec::new(),
            precond_of: Vec::new(),
            fact_cost: vec![INF; n],
            supporter: vec![u32::MAX; n],
            counters: Vec::new(),
            queue: Queue::default(),
            bucketable: false,
            generation: 0,
            no_pre: Vec::new(),
            op_marked: vec![false; task.operators.len()],
            fact_marked: vec![false; n],
            is_goal: vec![false; n],
            scratch_facts: Vec::new(),
            plan_stack: Vec::new(),
            marked_facts: Vec::new(),
            marked_ops: Vec::new(),
            relaxation: Relaxation::default(),
        };
        for &g in &relaxation.goal {
            h.is_goal[g as usize] = true;
        }
        h.group(&relaxation);
        h.index_preconditions(n);
        h.relaxation = relaxation;
        h.bucketable = h.cost.iter().all(|&c| c <= MAX_BUCKET_COST);
        h.no_pre = (0..h.cost.len() as u32)
            .filter(|&u| h.pre_start[u as usize + 1] == h.pre_start[u as usize])
            .collect();
        tracing::debug!(
            facts = n,
            unary = h.effs.len(),
            groups = h.cost.len(),
            preconditions = h.pre.len(),
            "delete relaxation"
        );
        Some(h)
    }

    /// Groups the relaxation's undominated unary operators by (preconditions, cost).
    fn group(&mut self, relaxation: &Relaxation) {
        type Key<'a> = (&'a [FactId], Cost);
        let mut groups: rustc_hash::FxHashMap<Key, Vec<(FactId, OpId)>> = Default::default();
        let mut order: Vec<Key> = Vec::new();
        let costs: Vec<Cost> = (relaxation.unary.iter())
            .map(|u| u.op.map_or(0, |o| self.op_cost[o as usize]))
            .collect();
        let keep = relaxation.undominated(&costs);
        for (i, u) in relaxation
            .unary
            .iter()
            .enumerate()
            .filter(|&(i, _)| keep[i])
        {
            let key = (u.pre.as_slice(), costs[i]);
            let entry = groups.entry(key).or_insert_with(|| {
                order.push(key);
                Vec::new()
            });
            entry.push((u.eff, u.op.unwrap_or(NO_OP)));
        }
        for key in order {
            let effects = &groups[&key];
            let g = self.cost.len() as u32;
            self.pre.extend_from_slice(key.0);
            self.pre_start.push(self.pre.len() as u32);
            self.cost.push(key.1);
            for &e in effects {
                self.effs.push(e);
                self.eff_group.push(g);
            }
            self.eff_start.push(self.effs.len() as u32);
        }
    }

    fn index_preconditions(&mut self, n_facts: usize) {
        let mut count = vec![0u32; n_facts + 1];
        for &f in &self.pre {
            count[f as usize + 1] += 1;
        }
        for i in 0..n_facts {
            count[i + 1] += count[i];
        }
        self.precond_of_start = count.clone();
        self.precond_of = vec![0; self.pre.len()];
        for u in 0..self.cost.len() {
            let single = self.pre_start[u + 1] - self.pre_start[u] == 1;
            let entry = u as u32 | if single { SINGLE } else { 0 };
            for k in self.pre_start[u]..self.pre_start[u + 1] {
                let f = self.pre[k as usize] as usize;
                self.precond_of[count[f] as usize] = entry;
                count[f] += 1;
            }
        }
        self.counters = vec![Counter::default(); self.cost.len()];
    }

    #[inline(always)]
    fn reach(&mut self, f: FactId, c: Cost, e: u32) {
        if c < self.fact_cost[f as usize] {
            self.fact_cost[f as usize] = c;
            self.supporter[f as usize] = e;
            self.queue.push(c, f);
        }
    }

    /// Reaches every effect of group `u` at cost `c`.
    #[inline(always)]
    fn fire(&mut self, u: usize, c: Cost) {
        for e in self.eff_start[u]..self.eff_start[u + 1] {
            let f = self.effs[e as usize].0;
            self.reach(f, c, e);
        }
    }

    /// Runs the relaxed exploration; returns the goal's h_max or h_add value.
    fn explore(&mut self, state: &[u64]) -> Option<Cost> {
        self.fact_cost.fill(INF);
        self.queue.clear();
        self.queue.use_buckets = self.bucketable;
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.counters.iter_mut().for_each(|c| c.stamp = 0);
            self.generation = 1;
        }
        let mut initial = std::mem::take(&mut self.scratch_facts);
        initial.clear();
        self.relaxation.for_each_true(state, |f| initial.push(f));
        for &f in &initial {
            self.reach(f, 0, u32::MAX);
        }
        self.scratch_facts = initial;
        for i in 0..self.no_pre.len() {
            let u = self.no_pre[i] as usize;
            self.fire(u, self.cost[u]);
        }
        let mut goals_left = self.relaxation.goal.len();
        let mut goal_value: Cost = 0;
        let max = self.kind == RelaxedKind::Max;
        while let Some((c, f)) = self.queue.pop() {
            if c > self.fact_cost[f as usize] {
                continue;
            }
            if self.is_goal[f as usize] {
                goal_value = if max {
                    goal_value.max(c)
                } else {
                    goal_value + c
                };
                goals_left -= 1;
                if goals_left == 0 {
                    break;
                }
            }
            let (s, e) = (
                self.precond_of_start[f as usize],
                self.precond_of_start[f as usize + 1],
            );
            for k in s..e {
                let entry = self.precond_of[k as usize];
                if entry & SINGLE != 0 {
                    let u = (entry & !SINGLE) as usize;
                    self.fire(u, (c + self.cost[u]).min(INF));
                    continue;
                }
                let u = entry as usize;
                let gen = self.generation;
                let st = &mut self.counters[u];
                if st.stamp != gen {
                    st.stamp = gen;
                    st.unsat = self.pre_start[u + 1] - self.pre_start[u];
                    st.acc = 0;
                }
                st.acc = if max {
                    st.acc.max(c)
                } else {
                    (st.acc + c).min(INF)
                };
                st.unsat -= 1;
                if st.unsat == 0 {
                    let nc = (st.acc + self.cost[u]).min(INF);
                    self.fire(u, nc);
                }
            }
        }
        (goals_left == 0).then_some(goal_value)
    }

    /// Marks a relaxed plan from the supporters; returns its cost.
    fn relaxed_plan(&mut self, state: &[u64], mut preferred: Option<&mut Vec<OpId>>) -> Cost {
        let mut total = 0;
        let mut stack = std::mem::take(&mut self.plan_stack);
        let mut marked_facts = std::mem::take(&mut self.marked_facts);
        let mut marked_ops = std::mem::take(&mut self.marked_ops);
        stack.clear();
        stack.extend_from_slice(&self.relaxation.goal);
        while let Some(f) = stack.pop() {
            if self.fact_marked[f as usize] || self.relaxation.holds(f, state) {
                continue;
            }
            self.fact_marked[f as usize] = true;
            marked_facts.push(f);
            let e = self.supporter[f as usize] as usize;
            let u = self.eff_group[e] as usize;
            let pre = &self.pre[self.pre_start[u] as usize..self.pre_start[u + 1] as usize];
            stack.extend_from_slice(pre);
            let op = self.effs[e].1;
            if op == NO_OP {
                continue;
            }
            if !self.op_marked[op as usize] {
                self.op_marked[op as usize] = true;
                marked_ops.push(op);
                total += self.op_cost[op as usize];
            }
            // As Fast Downward's h_FF: an operator is preferred when any of its unary
            // operators in the relaxed plan (one per conditional effect) is applicable.
            if let Some(p) = preferred.as_deref_mut() {
                if pre.iter().all(|&q| self.relaxation.holds(q, state)) {
                    p.push(op);
                }
            }
        }
        for f in marked_facts.drain(..) {
            self.fact_marked[f as usize] = false;
        }
        for o in marked_ops.drain(..) {
            self.op_marked[o as usize] = false;
        }
        self.plan_stack = stack;
        self.marked_facts = marked_facts;
        self.marked_ops = marked_ops;
        total
    }
}

impl Heuristic for Relaxed {
    fn name(&self) -> &'static str {
        match self.kind {
            RelaxedKind::Max => "hmax",
            RelaxedKind::Add => "add",
            RelaxedKind::Ff => "ff",
        }
    }

    fn evaluate(
        &mut self,
        state: &[u64],
        _: StateId,
        preferred: Option<&mut Vec<OpId>>,
    ) -> Option<Cost> {
        let value = self.explore(state)?;
        match self.kind {
            RelaxedKind::Ff => Some(self.relaxed_plan(state, preferred)),
            _ => Some(value),
        }
    }

    fn has_preferred(&self) -> bool {
        self.kind == RelaxedKind::Ff
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, state, TaskBuilder};

    /// `b` serves both goals: h_max 4, h_add 7 (it counts `b` twice), h_FF 6.
    fn two_goals(scale: Cost) -> Arc<Task> {
        let t = TaskBuilder::new(&["(a)", "(b)", "(g1)", "(g2)"], &[])
            .op("(to-b)", scale, &["(a)"], &["(b)"], &[])
            .op("(b-g1)", 2 * scale, &["(b)"], &["(g1)"], &[])
            .op("(b-g2)", 3 * scale, &["(b)"], &["(g2)"], &[])
            .op("(a-g2)", 10 * scale, &["(a)"], &["(g2)"], &[])
            .init(&["(a)"])
            .goal(&["(g1)", "(g2)"], &[])
            .build();
        Arc::new(t)
    }

    fn value(task: &Arc<Task>, kind: RelaxedKind, cost: CostType, facts: &[&str]) -> Option<Cost> {
        let mut h = Relaxed::new(task.clone(), kind, cost);
        h.evaluate(&state(task, facts), 0, None)
    }

    fn all_three(task: &Arc<Task>, cost: CostType, facts: &[&str]) -> [Option<Cost>; 3] {
        [RelaxedKind::Max, RelaxedKind::Add, RelaxedKind::Ff].map(|k| value(task, k, cost, facts))
    }

    #[test]
    fn hmax_hadd_and_hff_take_the_worked_out_values() {
        let t = two_goals(1);
        assert_eq!(
            all_three(&t, CostType::Normal, &["(a)"]),
            [Some(4), Some(7), Some(6)]
        );
        assert_eq!(
            all_three(&t, CostType::Normal, &["(b)"]),
            [Some(3), Some(5), Some(5)]
        );
        assert_eq!(
            all_three(&t, CostType::Normal, &["(g1)", "(g2)"]),
            [Some(0); 3]
        );
    }

    #[test]
    fn cost_types_change_which_supporters_are_cheapest() {
        let t = two_goals(1);
        // Unit costs: (a-g2) reaches g2 in one step.
        assert_eq!(
            all_three(&t, CostType::One, &["(a)"]),
            [Some(2), Some(3), Some(3)]
        );
        // Costs 2, 3, 4, 11.
        assert_eq!(
            all_three(&t, CostType::PlusOne, &["(a)"]),
            [Some(6), Some(11), Some(9)]
        );
    }

    #[test]
    fn large_costs_use_the_heap_and_give_the_same_values_scaled() {
        let t = two_goals(1000);
        assert_eq!(
            all_three(&t, CostType::Normal, &["(a)"]),
            [Some(4000), Some(7000), Some(6000)]
        );
    }

    #[test]
    fn an_unreachable_goal_is_a_dead_end() {
        let t = two_goals(1);
        assert_eq!(all_three(&t, CostType::Normal, &[]), [None; 3]);
        assert_eq!(all_three(&t, CostType::Normal, &["(g1)"]), [None; 3]);
    }

    #[test]
    fn preferred_operators_are_the_applicable_ones_of_the_relaxed_plan() {
        let t = two_goals(1);
        let mut h = Relaxed::new(t.clone(), RelaxedKind::Ff, CostType::Normal);
        let mut preferred = Vec::new();
        h.evaluate(&state(&t, &["(a)"]), 0, Some(&mut preferred));
        assert_eq!(names(&t, &preferred), ["(to-b)"]);
        preferred.clear();
        h.evaluate(&state(&t, &["(b)"]), 1, Some(&mut preferred));
        preferred.sort_unstable();
        assert_eq!(names(&t, &preferred), ["(b-g1)", "(b-g2)"]);
    }

    #[test]
    fn an_operator_is_preferred_when_any_of_its_effects_in_the_relaxed_plan_is_applicable() {
        // (toggle) is in the relaxed plan twice: for g2 through its effect that needs
        // the key (not applicable yet) and for g1 through its plain one (applicable).
        let t = TaskBuilder::new(&["(s)", "(k)", "(g1)", "(g2)"], &[])
            .op("(toggle)", 1, &["(s)"], &["(g1)"], &[])
            .when(&["(k)"], "(g2)", true)
            .op("(key)", 1, &["(s)"], &["(k)"], &[])
            .init(&["(s)"])
            .goal(&["(g1)", "(g2)"], &[])
            .build();
        let t = Arc::new(t);
        let mut h = Relaxed::new(t.clone(), RelaxedKind::Ff, CostType::Normal);
        let mut preferred = Vec::new();
        assert_eq!(
            h.evaluate(&state(&t, &["(s)"]), 0, Some(&mut preferred)),
            Some(2)
        );
        preferred.sort_unstable();
        assert_eq!(names(&t, &preferred), ["(toggle)", "(key)"]);
    }

    #[test]
    fn a_dominated_achiever_never_supports_the_relaxed_plan() {
        // (wide) needs more than (narrow) for the same fact at the same cost and comes
        // first, so without the dominance test it would be the supporter of (g).
        let t = TaskBuilder::new(&["(x)", "(y)", "(g)"], &[])
            .op("(wide)", 1, &["(x)", "(y)"], &["(g)"], &[])
            .op("(narrow)", 1, &["(x)"], &["(g)"], &[])
            .init(&["(x)", "(y)"])
            .goal(&["(g)"], &[])
            .build();
        let t = Arc::new(t);
        let mut h = Relaxed::new(t.clone(), RelaxedKind::Ff, CostType::Normal);
        let mut preferred = Vec::new();
        let s = state(&t, &["(x)", "(y)"]);
        assert_eq!(h.evaluate(&s, 0, Some(&mut preferred)), Some(1));
        assert_eq!(names(&t, &preferred), ["(narrow)"]);
    }

    #[test]
    fn a_negative_precondition_costs_the_delete_that_makes_it_true() {
        let t = TaskBuilder::new(&["(x)", "(g)"], &[])
            .op("(clear)", 5, &[], &[], &["(x)"])
            .op("(finish)", 1, &[], &["(g)"], &[])
            .not_pre(&["(x)"])
            .init(&["(x)"])
            .goal(&["(g)"], &[])
            .build();
        let t = Arc::new(t);
        assert_eq!(all_three(&t, CostType::Normal, &["(x)"]), [Some(6); 3]);
        assert_eq!(all_three(&t, CostType::Normal, &[]), [Some(1); 3]);
        let mut h = Relaxed::new(t.clone(), RelaxedKind::Ff, CostType::Normal);
        let mut preferred = Vec::new();
        h.evaluate(&state(&t, &["(x)"]), 0, Some(&mut preferred));
        assert_eq!(names(&t, &preferred), ["(clear)"]);
    }

    #[test]
    fn a_negative_goal_and_a_conditional_effect_are_relaxed_as_conditions() {
        let t = TaskBuilder::new(&["(s)", "(k)", "(g)"], &[])
            .op("(use)", 1, &["(s)"], &[], &[])
            .when(&["(k)"], "(g)", true)
            .op("(key)", 4, &["(s)"], &["(k)"], &["(s)"])
            .init(&["(s)"])
            .goal(&["(g)"], &["(s)"])
            .build();
        let t = Arc::new(t);
        // g needs k (4) then use (1); not-s comes with the key (4).
        assert_eq!(
            all_three(&t, CostType::Normal, &["(s)"]),
            [Some(5), Some(9), Some(5)]
        );
    }

    #[test]
    fn the_queue_keeps_its_entries_when_it_leaves_the_buckets_and_forgets_them_when_cleared() {
        let mut q = Queue {
            use_buckets: true,
            ..Queue::default()
        };
        q.push(3, 7);
        q.push(1, 8);
        q.push(BUCKET_LIMIT + 5, 9);
        assert_eq!(q.pop(), Some((1, 8)));
        assert_eq!(q.pop(), Some((3, 7)));
        q.push(BUCKET_LIMIT * 2, 10);
        q.clear();
        q.use_buckets = true;
        q.push(2, 11);
        q.push(BUCKET_LIMIT, 12);
        // The entries of before the clear are gone.
        assert_eq!(q.pop(), Some((2, 11)));
        assert_eq!(q.pop(), Some((BUCKET_LIMIT, 12)));
        assert_eq!(q.pop(), None);
    }

    #[test]
    fn the_buckets_pop_in_cost_order_across_long_empty_runs_and_lifo_within_one() {
        let mut q = Queue {
            use_buckets: true,
            ..Queue::default()
        };
        for (c, f) in [(5000, 1), (63, 2), (64, 3), (0, 4), (64, 5), (5000, 6)] {
            q.push(c, f);
        }
        assert_eq!(q.pop(), Some((0, 4)));
        assert_eq!(q.pop(), Some((63, 2)));
        // Pushed while popping, at the cost being popped: served before the rest.
        q.push(63, 7);
        assert_eq!(q.pop(), Some((63, 7)));
        let rest: Vec<_> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(rest, [(64, 5), (64, 3), (5000, 6), (5000, 1)]);
        q.clear();
        q.push(130, 8);
        assert_eq!(q.pop(), Some((130, 8)));
        assert_eq!(q.pop(), None);
    }
}
