//! PDDLStream in Rust. A stream problem is a PDDL domain, a stream file whose streams
//! are bound to Rust code (samplers, generators, tests, cost functions), objects with
//! opaque values, initial facts and a goal (given in code, or read from a problem file
//! with [`StreamProblem::from_pddl`]). The algorithms interleave calling streams
//! (which certify facts about new objects) with classical planning on the facts:
//!
//! - [`solve_incremental`]: call every stream instance up to a complexity level, plan
//!   on the certified facts, raise the level;
//! - [`solve_focused`]: plan with optimistic stream outputs, evaluate the streams that
//!   plan needs (its preimage, replayed step by step), bind the real values, retry with
//!   the failed instances disabled until the level rises;
//! - [`solve_adaptive`]: focused with a queue of skeletons whose bindings are sampled
//!   between searches, deterministic for a seed (the split counts work, not time).
//!
//! Streams with `:fluents` ([`from_fluent_fn`], [`from_fluent_gen_fn`]) receive the
//! facts of those predicates in the state of the plan step that needs them (focused
//! and adaptive only). Every solve reports per-action costs and, when it fails, which
//! goals were relaxed-unreachable, the calls and failures per stream and the stream
//! instance that blocked the cheapest optimistic plan ([`Stats`]).
//!
//! ```
//! use streams::{from_fn, solve_incremental, Options, Outcome, StreamMap, StreamProblem, Value};
//! let domain = pddl::parse_domain(&pddl::Source::new("d", "(define (domain line)
//!   (:predicates (conf ?q) (step ?a ?b) (at ?q))
//!   (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b))
//!      :effect (and (at ?b) (not (at ?a)))))")).unwrap();
//! let file = pddl::parse_streams(&pddl::Source::new("s", "(define (stream line)
//!   (:stream next :inputs (?a) :domain (conf ?a) :outputs (?b)
//!      :certified (and (conf ?b) (step ?a ?b))))"), &domain).unwrap();
//! let map = StreamMap::new().stream("next", from_fn::<1, 1>(|[a]| {
//!     let x = *a.get::<i64>()?;
//!     (x < 10).then(|| [Value::new(x + 1)])
//! }));
//! let mut p = StreamProblem::new(domain, file);
//! let q0 = p.object("q0", Value::new(0i64));
//! let q3 = p.object("q3", Value::new(3i64));
//! p.init("conf", &[q0]).unwrap();
//! p.init("at", &[q0]).unwrap();
//! p.goal_facts(&[("at", &[q3])]).unwrap();
//! let report = solve_incremental(&mut p, &map, &Options::default()).unwrap();
//! let Outcome::Solved(plan) = &report.outcome else { panic!("{:?}", report.outcome) };
//! assert_eq!(plan.steps.len(), 3);
//! ```

mod adaptive;
mod algorithm;
mod bindings;
mod external;
mod focused;
mod incremental;
mod options;
mod preimage;
mod problem;
mod report;
mod sampler;
mod session;
mod store;
mod value;

pub use adaptive::solve_adaptive;
pub use algorithm::Algorithm;
pub use bindings::{BindingError, StreamMap};
pub use external::{External, JsonValue, SpawnError};
pub use focused::solve_focused;
pub use incremental::solve_incremental;
pub use options::{Clock, Options, WallClock};
pub use problem::{Fact, ProblemError, StreamProblem};
pub use report::{Outcome, Plan, Report, Stats, Step};
pub use sampler::{
    from_fluent_fn, from_fluent_gen_fn, from_fn, from_gen_fn, from_sampler, from_test, CostFn,
    Fluents, Generator, Outputs, PredicateFn, StreamError, StreamImpl,
};
pub use value::{Object, ObjectId, ObjectTable, Value, ValueLike};

/// Errors that stop a solve before or outside the search.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The bindings do not match the stream file.
    #[error(transparent)]
    Binding(#[from] BindingError),
    /// The problem is malformed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The classical planner rejected the task.
    #[error(transparent)]
    Planner(#[from] planner::PlanError),
    /// The algorithm cannot evaluate a stream with `:fluents` (as PDDLStream, only the
    /// focused and adaptive algorithms can: they know the state of each plan step).
    #[error("stream `{0}` has `:fluents`, which only the focused and adaptive algorithms evaluate (they know each plan step's state); use one of them")]
    FluentsUnsupported(String),
}
