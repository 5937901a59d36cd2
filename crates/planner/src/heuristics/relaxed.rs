//! Delete-relaxation heuristics over unary operators: h_max, h_add and h_FF (with
//! preferred operators from the relaxed plan). Conditional effects become unary
//! operators with the effect condition added; axioms become zero-cost unary operators;
//! negative conditions are ignored, as in the delete relaxation.

use crate::heuristic::{CostType, Heuristic};
use crate::state::Bits;
use crate::task::{Cost, FactId, OpId, Task};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;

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
const NO_OP: OpId = OpId::MAX;

/// A delete-relaxation heuristic.
pub struct Relaxed {
    kind: RelaxedKind,
    task: Arc<Task>,
    pre_start: Vec<u32>,
    pre: Vec<FactId>,
    eff: Vec<FactId>,
    cost: Vec<Cost>,
    op: Vec<OpId>,
    op_cost: Vec<Cost>,
    precond_of_start: Vec<u32>,
    precond_of: Vec<u32>,
    // Scratch, reset per evaluation.
    fact_cost: Vec<Cost>,
    supporter: Vec<u32>,
    unsat: Vec<u32>,
    acc: Vec<Cost>,
    heap: BinaryHeap<Reverse<(Cost, FactId)>>,
    op_marked: Vec<bool>,
    fact_marked: Vec<bool>,
    is_goal: Vec<bool>,
}

impl Relaxed {
    /// Builds the unary operators of `task`.
    pub fn new(task: Arc<Task>, kind: RelaxedKind, cost_type: CostType) -> Self {
        let mut h = Relaxed {
            kind,
            pre_start: vec![0],
            pre: Vec::new(),
            eff: Vec::new(),
            cost: Vec::new(),
            op: Vec::new(),
            op_cost: task
                .operators
                .iter()
                .map(|o| cost_type.cost(&task, o))
                .collect(),
            precond_of_start: Vec::new(),
            precond_of: Vec::new(),
            fact_cost: vec![INF; task.num_facts()],
            supporter: vec![u32::MAX; task.num_facts()],
            unsat: Vec::new(),
            acc: Vec::new(),
            heap: BinaryHeap::new(),
            op_marked: vec![false; task.operators.len()],
            fact_marked: vec![false; task.num_facts()],
            is_goal: vec![false; task.num_facts()],
            task: task.clone(),
        };
        for &g in &task.goal {
            h.is_goal[g as usize] = true;
        }
        for (i, op) in task.operators.iter().enumerate() {
            let c = h.op_cost[i];
            for &a in &op.add {
                h.push_unary(&op.pre, a, c, i as OpId);
            }
            for ce in op.cond.iter().filter(|ce| ce.add) {
                let mut pre = op.pre.clone();
                pre.extend(&ce.pre);
                pre.sort_unstable();
                pre.dedup();
                h.push_unary(&pre, ce.fact, c, i as OpId);
            }
        }
        for ax in &task.axioms {
            h.push_unary(&ax.body, ax.head, 0, NO_OP);
        }
        h.index_preconditions(task.num_facts());
        h
    }

    fn push_unary(&mut self, pre: &[FactId], eff: FactId, cost: Cost, op: OpId) {
        if pre.contains(&eff) {
            return;
        }
        self.pre.extend_from_slice(pre);
        self.pre_start.push(self.pre.len() as u32);
        self.eff.push(eff);
        self.cost.push(cost);
        self.op.push(op);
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
        for u in 0..self.eff.len() {
            for k in self.pre_start[u]..self.pre_start[u + 1] {
                let f = self.pre[k as usize] as usize;
                self.precond_of[count[f] as usize] = u as u32;
                count[f] += 1;
            }
        }
        self.unsat = (0..self.eff.len())
            .map(|u| self.pre_start[u + 1] - self.pre_start[u])
            .collect();
        self.acc = vec![0; self.eff.len()];
    }

    fn reach(&mut self, f: FactId, c: Cost, u: u32) {
        if c < self.fact_cost[f as usize] {
            self.fact_cost[f as usize] = c;
            self.supporter[f as usize] = u;
            self.heap.push(Reverse((c, f)));
        }
    }

    /// Runs the relaxed exploration; returns the goal's h_max or h_add value.
    fn explore(&mut self, state: &[u64]) -> Option<Cost> {
        self.fact_cost.fill(INF);
        self.heap.clear();
        for u in 0..self.eff.len() {
            self.unsat[u] = self.pre_start[u + 1] - self.pre_start[u];
            self.acc[u] = 0;
        }
        for f in 0..self.task.num_facts() as FactId {
            if state.bit(f) {
                self.reach(f, 0, u32::MAX);
            }
        }
        for u in 0..self.eff.len() {
            if self.unsat[u] == 0 {
                let c = self.cost[u];
                self.reach(self.eff[u], c, u as u32);
            }
        }
        let mut goals_left = self.task.goal.len();
        let mut goal_value: Cost = 0;
        let max = self.kind == RelaxedKind::Max;
        while let Some(Reverse((c, f))) = self.heap.pop() {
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
                let u = self.precond_of[k as usize] as usize;
                self.acc[u] = if max {
                    self.acc[u].max(c)
                } else {
                    (self.acc[u] + c).min(INF)
                };
                self.unsat[u] -= 1;
                if self.unsat[u] == 0 {
                    let nc = (self.acc[u] + self.cost[u]).min(INF);
                    self.reach(self.eff[u], nc, u as u32);
                }
            }
        }
        (goals_left == 0).then_some(goal_value)
    }

    /// Marks a relaxed plan from the supporters; returns its cost.
    fn relaxed_plan(&mut self, state: &[u64], mut preferred: Option<&mut Vec<OpId>>) -> Cost {
        let mut total = 0;
        let mut stack: Vec<FactId> = self.task.goal.clone();
        let mut marked_facts = Vec::new();
        let mut marked_ops = Vec::new();
        while let Some(f) = stack.pop() {
            if self.fact_marked[f as usize] || state.bit(f) {
                continue;
            }
            self.fact_marked[f as usize] = true;
            marked_facts.push(f);
            let u = self.supporter[f as usize] as usize;
            let pre = &self.pre[self.pre_start[u] as usize..self.pre_start[u + 1] as usize];
            stack.extend_from_slice(pre);
            let op = self.op[u];
            if op != NO_OP && !self.op_marked[op as usize] {
                self.op_marked[op as usize] = true;
                marked_ops.push(op);
                total += self.op_cost[op as usize];
                if let Some(p) = preferred.as_deref_mut() {
                    if pre.iter().all(|&q| state.bit(q)) {
                        p.push(op);
                    }
                }
            }
        }
        for f in marked_facts {
            self.fact_marked[f as usize] = false;
        }
        for o in marked_ops {
            self.op_marked[o as usize] = false;
        }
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

    fn evaluate(&mut self, state: &[u64], preferred: Option<&mut Vec<OpId>>) -> Option<Cost> {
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
