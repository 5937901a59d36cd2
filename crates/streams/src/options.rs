//! The options every stream algorithm takes, and the clock their time limit is
//! measured on.

use planner::SearchConfig;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A source of time: how long since some fixed start. The algorithms read it only to
/// hold their time limit, so a caller that drives it (a test, a simulation with its
/// own time) gets the same decisions on any machine.
pub trait Clock: Send + Sync + std::fmt::Debug {
    /// Time since the clock's start.
    fn now(&self) -> Duration;
}

/// The wall clock (monotonic), from its creation.
#[derive(Debug)]
pub struct WallClock(Instant);

impl Default for WallClock {
    fn default() -> Self {
        WallClock(Instant::now())
    }
}

impl Clock for WallClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// Options of the stream algorithms.
#[derive(Clone, Debug)]
pub struct Options {
    /// The classical planner's configuration (default: A* with h_FF, cost-sensitive,
    /// as PDDLStream's `ff-astar`).
    pub search: SearchConfig,
    /// Limit for the whole solve, on [`Options::clock`].
    pub time_limit: Duration,
    /// The complexity level the search starts at (PDDLStream's
    /// `initial_complexity`): a problem whose plans need streams chained k deep
    /// solves faster from level k, skipping the searches of the levels below.
    pub initial_level: u32,
    /// Highest complexity level tried.
    pub max_level: u32,
    /// The adaptive algorithm's binding steps between searches, per entry of the
    /// stream plan a search found; when a search finds nothing, this many steps per
    /// queued binding before the level rises (PDDLStream's `search_sample_ratio`,
    /// counted in work instead of seconds so that solves are deterministic; default
    /// 2, the best of 0.5–8 on the examples' benchmark).
    pub search_sample_ratio: f64,
    /// The adaptive algorithm returns the first plan it binds that costs less than
    /// this (PDDLStream's `success_cost`; default: any plan). Below that, it keeps
    /// the cheapest plan found and returns it when an optimistic plan is no cheaper or
    /// the search at the current level finds none (or at once, a plan that costs no
    /// more than its optimistic bound). Not a proof of optimality: a higher level
    /// could still hold a cheaper plan.
    pub success_cost: f64,
    /// Abstraction levels of each classical search (PDDLStream's `hierarchy` of
    /// `ABSTRIPSLayer`s; see [`planner::hierarchy`]): empty, one level.
    pub hierarchy: Vec<planner::Layer>,
    /// Print the search / sampling interleaving on standard error.
    pub verbose: bool,
    /// What the time limit is measured on: the wall clock, or one the caller drives
    /// (a test's, a simulation's).
    pub clock: Arc<dyn Clock>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            search: SearchConfig::preset("astar-ff").expect("preset"),
            time_limit: Duration::from_secs(60),
            initial_level: 0,
            max_level: 20,
            search_sample_ratio: 2.0,
            success_cost: f64::INFINITY,
            hierarchy: Vec::new(),
            verbose: false,
            clock: Arc::new(WallClock::default()),
        }
    }
}

impl Options {
    /// Time on the clock since `start` (a reading of [`Options::clock`]).
    pub fn since(&self, start: Duration) -> Duration {
        self.clock.now().saturating_sub(start)
    }

    /// Whether the time limit has passed since `start`.
    pub fn out_of_time(&self, start: Duration) -> bool {
        self.since(start) >= self.time_limit
    }
}
