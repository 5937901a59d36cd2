//! Lazy best-first search (Fast Downward's `lazy_greedy` / `lazy_wastar`): successors
//! are queued with their parent's heuristic values and evaluated only when popped.
//! Several heuristics and preferred-operator queues are used in alternation, with a
//! boost for the preferred queues whenever a heuristic reaches a new best value.

use super::{Core, Start};
use crate::heuristic::{CostType, Heuristic};
use crate::search::{Alternation, SearchEngine, SearchSpace, Stats, Step};
use crate::successor::{is_goal, SuccessorGenerator};
use crate::task::{Cost, OpId, Task};
use std::sync::Arc;

/// Lazy greedy or weighted-A* search.
pub struct LazySearch {
    core: Core,
    space: SearchSpace,
    heuristics: Vec<Box<dyn Heuristic>>,
    open: Alternation<(u32, OpId)>,
    weight: Option<Cost>,
    cost_type: CostType,
    use_preferred: bool,
    boost: i64,
    best: Vec<Cost>,
    values: Vec<Cost>,
    stats: Stats,
    pending: Option<u32>,
    /// Paths of this cost or more are pruned (anytime search: the best plan so far).
    bound: Option<Cost>,
}

impl LazySearch {
    /// A lazy search; `weight: None` is greedy, `Some(w)` orders by g + w·h.
    /// `boost` is added to the preferred queues' turn on progress (Fast Downward: 1000).
    pub fn new(
        task: Arc<Task>,
        succ: Arc<SuccessorGenerator>,
        heuristics: Vec<Box<dyn Heuristic>>,
        use_preferred: bool,
        weight: Option<Cost>,
        cost_type: CostType,
        boost: i64,
    ) -> Self {
        let mut heuristics = heuristics;
        let Start {
            core,
            space,
            init,
            queues,
            use_preferred,
        } = Start::new(task, succ, &mut heuristics, use_preferred);
        LazySearch {
            core,
            space,
            best: vec![Cost::MAX; heuristics.len()],
            heuristics,
            open: Alternation::new(queues, true),
            weight,
            cost_type,
            use_preferred,
            boost,
            values: Vec::new(),
            stats: Stats::default(),
            pending: Some(init),
            bound: None,
        }
    }

    /// Prunes every path whose real (scaled) cost reaches `bound`, as Fast
    /// Downward's `bound=` does: only plans cheaper than it are found.
    pub fn with_bound(mut self, bound: Option<Cost>) -> Self {
        self.bound = bound;
        self
    }

    /// Evaluates a newly reached state and queues its successors.
    fn expand(&mut self, id: u32) -> Step {
        if is_goal(&self.core.task, self.core.reg.get(id)) {
            return Step::Solved(self.space.trace(id));
        }
        self.stats.evaluated += 1;
        let mut values = std::mem::take(&mut self.values);
        let alive = self
            .core
            .evaluate(id, &mut self.heuristics, self.use_preferred, &mut values);
        if !alive {
            self.stats.dead_ends += 1;
            self.values = values;
            return Step::Continue;
        }
        self.stats.expanded += 1;
        let mut progress = false;
        for (b, &v) in self.best.iter_mut().zip(&values) {
            if v < *b {
                *b = v;
                progress = true;
            }
        }
        if self.stats.expanded == 1 {
            tracing::debug!(values = ?values, "initial heuristic values");
        } else if progress {
            tracing::trace!(best = ?self.best, expanded = self.stats.expanded, "new best heuristic values");
        }
        if progress && self.use_preferred {
            self.open.boost_preferred(self.boost);
        }
        self.core.applicable(id);
        let g = self.space.g(id);
        let n_h = self.heuristics.len();
        for &op in &self.core.ops {
            self.stats.generated += 1;
            let opc = self
                .cost_type
                .cost(&self.core.task, &self.core.task.operators[op as usize]);
            let pref = self.use_preferred && self.core.preferred.binary_search(&op).is_ok();
            for (i, &h) in values.iter().enumerate() {
                let key = match self.weight {
                    None => h,
                    Some(w) => g + opc + w * h,
                };
                self.open.push(i, key, 0, (id, op));
                if pref {
                    self.open.push(n_h + i, key, 0, (id, op));
                }
            }
        }
        self.values = values;
        Step::Continue
    }
}

impl SearchEngine for LazySearch {
    fn step(&mut self) -> Step {
        if let Some(init) = self.pending.take() {
            return self.expand(init);
        }
        loop {
            let Some((parent, op)) = self.open.pop() else {
                return Step::Exhausted;
            };
            let g = self.space.g(parent) + self.core.task.operators[op as usize].cost;
            if self.bound.is_some_and(|b| g >= b) {
                continue;
            }
            let (id, new) = self.core.reach(parent, op, &mut self.heuristics);
            // Weighted A* reopens a state reached again more cheaply (Fast Downward's
            // `lazy_wastar`, `reopen_closed=true`); greedy search never does.
            let cheaper = !new && self.weight.is_some() && g < self.space.g(id);
            if !new && !cheaper {
                continue;
            }
            self.stats.reopened += u64::from(cheaper);
            self.space.set(id, parent, op, g);
            return self.expand(id);
        }
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }

    fn memory_bytes(&self) -> usize {
        self.core.reg.memory_bytes() + self.space.memory_bytes() + self.open.entries() * 8
    }
}
