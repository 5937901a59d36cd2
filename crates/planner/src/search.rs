//! The search interface. An engine is a state machine advanced by [`SearchEngine::step`];
//! one driver loop ([`run`]) owns the clock and the budgets, so no engine reads the time
//! itself. Unsolvable, solved and out-of-budget are statuses, not errors.

use crate::state::StateId;
use crate::task::{Cost, OpId};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Limits on one search.
#[derive(Clone, Debug, Default)]
pub struct Budget {
    /// Wall-clock limit, from the start of the search call ([`crate::solve`] and
    /// [`crate::solve_facts`] count normalisation, grounding and the heuristics'
    /// set-up too, and each gives up when it passes). Checked at every expansion.
    /// Parsing is the caller's: `cocotamp plan` gives the planner what is left
    /// after it.
    pub time: Option<Duration>,
    /// Limit on expanded states.
    pub expansions: Option<u64>,
    /// Limit on the engine's own memory (states, open lists), in bytes.
    pub memory_bytes: Option<usize>,
    /// Where the run publishes its progress for another thread to show.
    pub watch: Option<Arc<Watch>>,
}

/// A run's progress, published as it goes (for a caller on another thread to show,
/// as Fast Downward prints its periodic lines): the grounded task's size once
/// grounding is done, then the search's counters every 128 steps.
#[derive(Debug, Default)]
pub struct Watch {
    grounded: AtomicBool,
    facts: AtomicUsize,
    operators: AtomicUsize,
    axioms: AtomicUsize,
    expanded: AtomicU64,
    evaluated: AtomicU64,
}

/// What a [`Watch`] says now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Seen {
    /// The grounded task's facts, operators and axioms, once grounding is done.
    pub grounded: Option<(usize, usize, usize)>,
    /// States expanded so far (by the current search level).
    pub expanded: u64,
    /// States evaluated so far (by the current search level).
    pub evaluated: u64,
}

impl Watch {
    /// What the run has published so far.
    pub fn seen(&self) -> Seen {
        let grounded = self.grounded.load(Ordering::Acquire).then(|| {
            (
                self.facts.load(Ordering::Relaxed),
                self.operators.load(Ordering::Relaxed),
                self.axioms.load(Ordering::Relaxed),
            )
        });
        Seen {
            grounded,
            expanded: self.expanded.load(Ordering::Relaxed),
            evaluated: self.evaluated.load(Ordering::Relaxed),
        }
    }

    /// Publishes the grounded task's size.
    pub(crate) fn set_grounded(&self, task: &crate::task::Task) {
        self.facts.store(task.num_facts(), Ordering::Relaxed);
        self.operators
            .store(task.operators.len(), Ordering::Relaxed);
        self.axioms.store(task.axioms.len(), Ordering::Relaxed);
        self.grounded.store(true, Ordering::Release);
    }

    fn set_stats(&self, stats: &Stats) {
        self.expanded.store(stats.expanded, Ordering::Relaxed);
        self.evaluated.store(stats.evaluated, Ordering::Relaxed);
    }
}

/// Which budget ran out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exhausted {
    /// Time.
    Time,
    /// Expansions.
    Expansions,
    /// Memory.
    Memory,
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// A plan was found.
    Solved(Vec<OpId>),
    /// The whole reachable state space was searched without reaching the goal.
    Unsolvable,
    /// A budget ran out first.
    BudgetExhausted(Exhausted),
}

/// Counters every engine keeps.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// States expanded.
    pub expanded: u64,
    /// States evaluated by the heuristics.
    pub evaluated: u64,
    /// Successors generated.
    pub generated: u64,
    /// States re-opened with a cheaper path.
    pub reopened: u64,
    /// States evaluated as dead ends.
    pub dead_ends: u64,
}

impl Stats {
    /// Adds `other`'s counters to these.
    pub fn add(&mut self, other: &Stats) {
        self.expanded += other.expanded;
        self.evaluated += other.evaluated;
        self.generated += other.generated;
        self.reopened += other.reopened;
        self.dead_ends += other.dead_ends;
    }
}

/// What one step produced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    /// Keep going.
    Continue,
    /// A goal state was reached by this plan.
    Solved(Vec<OpId>),
    /// Nothing is left to search.
    Exhausted,
}

/// A search engine.
pub trait SearchEngine {
    /// Advances the search by one expansion (or a bounded amount of work).
    fn step(&mut self) -> Step;
    /// Counters so far.
    fn stats(&self) -> &Stats;
    /// Approximate bytes held by the engine.
    fn memory_bytes(&self) -> usize;
}

/// Drives `engine` until it solves, exhausts, or a budget runs out.
pub fn run(engine: &mut dyn SearchEngine, budget: &Budget) -> Status {
    let start = Instant::now();
    let mut steps: u64 = 0;
    loop {
        match engine.step() {
            Step::Continue => {}
            Step::Solved(plan) => return Status::Solved(plan),
            Step::Exhausted => return Status::Unsolvable,
        }
        steps += 1;
        if budget
            .expansions
            .is_some_and(|m| engine.stats().expanded >= m)
        {
            return Status::BudgetExhausted(Exhausted::Expansions);
        }
        // The clock every step (an expansion of a large task can take tens of
        // milliseconds, so a budget checked every 128 steps could be overrun by
        // seconds); memory, which costs more to measure, every 128.
        if budget.time.is_some_and(|t| start.elapsed() >= t) {
            return Status::BudgetExhausted(Exhausted::Time);
        }
        if !steps.is_multiple_of(128) {
            continue;
        }
        if let Some(w) = &budget.watch {
            w.set_stats(engine.stats());
        }
        if budget
            .memory_bytes
            .is_some_and(|m| engine.memory_bytes() >= m)
        {
            return Status::BudgetExhausted(Exhausted::Memory);
        }
    }
}

/// Parent pointers and path costs of registered states.
#[derive(Default)]
pub struct SearchSpace {
    parent: Vec<(StateId, OpId)>,
    g: Vec<Cost>,
}

impl SearchSpace {
    /// Records a state reached from `parent` by `op` with path cost `g`
    /// (`StateId::MAX` as parent for the initial state).
    pub fn set(&mut self, id: StateId, parent: StateId, op: OpId, g: Cost) {
        let i = id as usize;
        if i >= self.g.len() {
            self.parent.resize(i + 1, (StateId::MAX, OpId::MAX));
            self.g.resize(i + 1, Cost::MAX);
        }
        self.parent[i] = (parent, op);
        self.g[i] = g;
    }

    /// The path cost of a state.
    pub fn g(&self, id: StateId) -> Cost {
        self.g[id as usize]
    }

    /// The operator sequence leading to `id`.
    pub fn trace(&self, mut id: StateId) -> Vec<OpId> {
        let mut ops = Vec::new();
        while let Some(&(p, op)) = self.parent.get(id as usize) {
            if p == StateId::MAX {
                break;
            }
            ops.push(op);
            id = p;
        }
        ops.reverse();
        ops
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.parent.capacity() * 8 + self.g.capacity() * 8
    }
}

/// One queue of an [`Alternation`].
enum Queue<T> {
    /// Min-heap on (key, tie, insertion order).
    Heap(BinaryHeap<Reverse<(Cost, Cost, u64, T)>>),
    /// FIFO buckets per key, no tie key: compact entries for lazy search, where the
    /// queues hold every generated successor.
    Buckets(
        std::collections::BTreeMap<Cost, std::collections::VecDeque<T>>,
        usize,
    ),
}

impl<T: Ord> Queue<T> {
    fn len(&self) -> usize {
        match self {
            Queue::Heap(h) => h.len(),
            Queue::Buckets(_, n) => *n,
        }
    }

    fn pop(&mut self) -> Option<T> {
        match self {
            Queue::Heap(h) => h.pop().map(|Reverse((_, _, _, t))| t),
            Queue::Buckets(b, n) => {
                let mut first = b.first_entry()?;
                let t = first.get_mut().pop_front();
                if first.get().is_empty() {
                    first.remove();
                }
                *n -= 1;
                t
            }
        }
    }
}

/// Several priority queues used in turn, with boosts for preferred queues when the
/// search makes progress (Fast Downward's alternation open list).
pub struct Alternation<T: Ord> {
    queues: Vec<Queue<T>>,
    priority: Vec<i64>,
    preferred_only: Vec<bool>,
    seq: u64,
}

impl<T: Ord + Copy> Alternation<T> {
    /// Queues; `preferred_only[i]` marks queues that receive only preferred entries.
    /// With `fifo_buckets`, queues ignore the tie key and keep entries compactly in
    /// first-in first-out buckets per key.
    pub fn new(preferred_only: Vec<bool>, fifo_buckets: bool) -> Self {
        let queue = || {
            if fifo_buckets {
                Queue::Buckets(Default::default(), 0)
            } else {
                Queue::Heap(BinaryHeap::new())
            }
        };
        Alternation {
            queues: preferred_only.iter().map(|_| queue()).collect(),
            priority: vec![0; preferred_only.len()],
            preferred_only,
            seq: 0,
        }
    }

    /// Pushes an entry into queue `q` with primary and secondary keys.
    pub fn push(&mut self, q: usize, key: Cost, tie: Cost, item: T) {
        self.seq += 1;
        match &mut self.queues[q] {
            Queue::Heap(h) => h.push(Reverse((key, tie, self.seq, item))),
            Queue::Buckets(b, n) => {
                b.entry(key).or_default().push_back(item);
                *n += 1;
            }
        }
    }

    /// Whether queue `q` takes only preferred entries.
    pub fn is_preferred(&self, q: usize) -> bool {
        self.preferred_only[q]
    }

    /// Number of queues.
    pub fn len(&self) -> usize {
        self.queues.len()
    }

    /// Whether there are no queues.
    pub fn is_empty(&self) -> bool {
        self.queues.is_empty()
    }

    /// Pops from the non-empty queue with the lowest priority counter.
    pub fn pop(&mut self) -> Option<T> {
        let q = (0..self.queues.len())
            .filter(|&q| self.queues[q].len() > 0)
            .min_by_key(|&q| (self.priority[q], q))?;
        self.priority[q] += 1;
        self.queues[q].pop()
    }

    /// Favours the preferred queues for the next `amount` pops.
    pub fn boost_preferred(&mut self, amount: i64) {
        for q in 0..self.queues.len() {
            if self.preferred_only[q] {
                self.priority[q] -= amount;
            }
        }
    }

    /// Total queued entries.
    pub fn entries(&self) -> usize {
        self.queues.iter().map(Queue::len).sum()
    }
}
