//! Search engines, one per file.

mod eager;
mod lazy;

pub use eager::EagerSearch;
pub use lazy::LazySearch;

use crate::heuristic::Heuristic;
use crate::state::StateRegistry;
use crate::successor::SuccessorGenerator;
use crate::task::{Cost, OpId, Task};
use std::sync::Arc;

/// What both engines set up the same way: the core with the initial state registered,
/// its search-space entry, and the queue layout (one queue per heuristic, plus one
/// preferred-only queue per heuristic when some heuristic gives preferred operators).
pub(crate) struct Start {
    pub core: Core,
    pub space: crate::search::SearchSpace,
    pub init: u32,
    pub queues: Vec<bool>,
    pub use_preferred: bool,
}

impl Start {
    pub fn new(
        task: Arc<Task>,
        succ: Arc<SuccessorGenerator>,
        heuristics: &mut [Box<dyn Heuristic>],
        use_preferred: bool,
    ) -> Self {
        let use_preferred = use_preferred && heuristics.iter().any(|h| h.has_preferred());
        let mut queues: Vec<bool> = heuristics.iter().map(|_| false).collect();
        if use_preferred {
            queues.extend(heuristics.iter().map(|_| true));
        }
        let mut core = Core::new(task, succ);
        let init = core.initial(heuristics);
        let mut space = crate::search::SearchSpace::default();
        space.set(init, u32::MAX, OpId::MAX, 0);
        Start {
            core,
            space,
            init,
            queues,
            use_preferred,
        }
    }
}

/// What every engine holds: the task, successor generation, and the state registry.
pub(crate) struct Core {
    pub task: Arc<Task>,
    pub succ: Arc<SuccessorGenerator>,
    pub reg: StateRegistry,
    pub next: Vec<u64>,
    pub scratch: Vec<u32>,
    pub ops: Vec<OpId>,
    pub preferred: Vec<OpId>,
}

impl Core {
    pub fn new(task: Arc<Task>, succ: Arc<SuccessorGenerator>) -> Self {
        let words = crate::state::words_for(task.num_facts());
        Core {
            task,
            succ,
            reg: StateRegistry::new(words),
            next: Vec::new(),
            scratch: Vec::new(),
            ops: Vec::new(),
            preferred: Vec::new(),
        }
    }

    /// Registers the initial state.
    pub fn initial(&mut self, hs: &mut [Box<dyn Heuristic>]) -> u32 {
        let mut s = vec![0u64; crate::state::words_for(self.task.num_facts())];
        for &f in &self.task.init {
            crate::state::Bits::set_bit(s.as_mut_slice(), f);
        }
        self.succ.complete(&mut s, &mut self.scratch);
        let id = self.reg.insert(&s).0;
        hs.iter_mut().for_each(|h| h.notify_initial(id));
        id
    }

    /// Registers the successor of `parent` under `op`, telling the heuristics when it
    /// is new.
    pub fn reach(&mut self, parent: u32, op: OpId, hs: &mut [Box<dyn Heuristic>]) -> (u32, bool) {
        let (id, new) = self.successor(parent, op);
        if new {
            hs.iter_mut()
                .for_each(|h| h.notify_transition(parent, op, id));
        }
        (id, new)
    }

    /// Registers the successor of state `id` under `op`.
    pub fn successor(&mut self, id: u32, op: OpId) -> (u32, bool) {
        let state = self.reg.get(id);
        self.succ
            .apply(&self.task, op, state, &mut self.next, &mut self.scratch);
        self.reg.insert(&self.next)
    }

    /// Evaluates every heuristic on state `id`; `None` if any proves a dead end.
    /// Preferred operators (sorted, deduplicated) are left in `self.preferred`.
    pub fn evaluate(
        &mut self,
        id: u32,
        hs: &mut [Box<dyn Heuristic>],
        want_preferred: bool,
        out: &mut Vec<Cost>,
    ) -> bool {
        out.clear();
        self.preferred.clear();
        let state = self.reg.get(id);
        for h in hs.iter_mut() {
            let pref = (want_preferred && h.has_preferred()).then_some(&mut self.preferred);
            match h.evaluate(state, id, pref) {
                Some(v) => out.push(v),
                None => return false,
            }
        }
        self.preferred.sort_unstable();
        self.preferred.dedup();
        true
    }

    /// Fills `self.ops` with the operators applicable in state `id`.
    pub fn applicable(&mut self, id: u32) {
        self.ops.clear();
        let state = self.reg.get(id);
        self.succ.applicable_ops(&self.task, state, &mut self.ops);
    }
}
