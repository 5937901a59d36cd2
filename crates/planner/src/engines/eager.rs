//! Eager best-first search: A*, weighted A* and greedy best-first search. Successors are
//! evaluated when generated; a cheaper path to a known state re-opens it (A*, WA*).

use super::{Core, Start};
use crate::heuristic::Heuristic;
use crate::search::{Alternation, SearchEngine, SearchSpace, Stats, Step};
use crate::successor::{is_goal, SuccessorGenerator};
use crate::task::{Cost, Task};
use std::sync::Arc;

const DEAD: Cost = Cost::MAX;

/// Eager best-first search over one or more heuristics.
pub struct EagerSearch {
    core: Core,
    space: SearchSpace,
    heuristics: Vec<Box<dyn Heuristic>>,
    open: Alternation<(Cost, u32)>,
    /// `None`: greedy (key h); `Some(w)`: key g + w·h.
    weight: Option<Cost>,
    use_preferred: bool,
    h: Vec<Vec<Cost>>,
    closed: Vec<bool>,
    values: Vec<Cost>,
    best: Vec<Cost>,
    stats: Stats,
}

impl EagerSearch {
    /// An eager search. A* is `weight: Some(1)` with one admissible heuristic.
    pub fn new(
        task: Arc<Task>,
        succ: Arc<SuccessorGenerator>,
        heuristics: Vec<Box<dyn Heuristic>>,
        use_preferred: bool,
        weight: Option<Cost>,
    ) -> Self {
        let mut heuristics = heuristics;
        let Start {
            core,
            space,
            init,
            queues,
            use_preferred,
        } = Start::new(task, succ, &mut heuristics, use_preferred);
        let mut s = EagerSearch {
            core,
            space,
            best: vec![Cost::MAX; heuristics.len()],
            heuristics,
            open: Alternation::new(queues, false),
            weight,
            use_preferred,
            h: Vec::new(),
            closed: Vec::new(),
            values: Vec::new(),
            stats: Stats::default(),
        };
        if s.evaluate(init) {
            s.push(init, false);
        }
        s
    }

    fn evaluate(&mut self, id: u32) -> bool {
        self.stats.evaluated += 1;
        let mut values = std::mem::take(&mut self.values);
        let alive = self
            .core
            .evaluate(id, &mut self.heuristics, false, &mut values);
        let i = id as usize;
        if self.h.len() <= i {
            self.h.resize(i + 1, Vec::new());
            self.closed.resize(i + 1, false);
        }
        self.h[i] = if alive { values.clone() } else { vec![DEAD] };
        if !alive {
            self.stats.dead_ends += 1;
        }
        for (b, &v) in self.best.iter_mut().zip(&values) {
            if alive && v < *b {
                *b = v;
                if self.use_preferred {
                    self.open.boost_preferred(1000);
                }
            }
        }
        self.values = values;
        alive
    }

    fn push(&mut self, id: u32, preferred: bool) {
        let g = self.space.g(id);
        let n = self.heuristics.len();
        for i in 0..n {
            let h = self.h[id as usize][i];
            let key = match self.weight {
                None => h,
                Some(w) => g + w * h,
            };
            self.open.push(i, key, h, (g, id));
            if preferred {
                self.open.push(n + i, key, h, (g, id));
            }
        }
    }
}

impl SearchEngine for EagerSearch {
    fn step(&mut self) -> Step {
        let id = loop {
            let Some((g, id)) = self.open.pop() else {
                return Step::Exhausted;
            };
            if self.closed[id as usize] && g >= self.space.g(id) || g > self.space.g(id) {
                continue;
            }
            break id;
        };
        if is_goal(&self.core.task, self.core.reg.get(id)) {
            return Step::Solved(self.space.trace(id));
        }
        if self.closed[id as usize] {
            self.stats.reopened += 1;
        }
        self.closed[id as usize] = true;
        self.stats.expanded += 1;
        if self.use_preferred {
            let mut v = Vec::new();
            self.core.evaluate(id, &mut self.heuristics, true, &mut v);
        }
        self.core.applicable(id);
        let ops = std::mem::take(&mut self.core.ops);
        let preferred = std::mem::take(&mut self.core.preferred);
        let g = self.space.g(id);
        for &op in &ops {
            self.stats.generated += 1;
            let (succ, new) = self.core.reach(id, op, &mut self.heuristics);
            let g2 = g + self.core.task.operators[op as usize].cost;
            if new {
                self.space.set(succ, id, op, g2);
                if !self.evaluate(succ) {
                    continue;
                }
            } else if self.weight.is_none()
                || g2 >= self.space.g(succ)
                || self.h[succ as usize][0] == DEAD
            {
                continue;
            } else {
                self.space.set(succ, id, op, g2);
            }
            let pref = self.use_preferred && preferred.binary_search(&op).is_ok();
            self.push(succ, pref);
        }
        self.core.ops = ops;
        self.core.preferred = preferred;
        Step::Continue
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }

    fn memory_bytes(&self) -> usize {
        self.core.reg.memory_bytes() + self.space.memory_bytes() + self.open.entries() * 40
    }
}
