//! Why an episode ended before its goal: [`EpisodeError`], whose message is what the
//! record's `failure` says.

use belief::CategoricalError;

/// What a belief advisor (LGBU) may fail with: its own error, boxed.
pub type AdviceError = Box<dyn std::error::Error + Send + Sync>;

/// An episode that ended without reaching its goal.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeError {
    /// An episode parameter is out of range (nothing ran).
    #[error(transparent)]
    Params(#[from] crate::params::InvalidParameter),
    /// The priors cannot start a belief (wrong lengths, no positive weight).
    #[error("bad priors: {0}")]
    Priors(CategoricalError),
    /// The stream planner stopped with an error before or outside its search.
    #[error(transparent)]
    Solve(#[from] streams::SolveError),
    /// The stream planner found no plan (out of time, or none exists).
    #[error("no plan: {outcome}; {stats}")]
    NoPlan {
        /// How the search ended.
        outcome: String,
        /// Its counters.
        stats: String,
    },
    /// A plan's step lacks a value its action needs (a mismatch between the domain
    /// and the bindings: a bug).
    #[error("{0}")]
    MalformedStep(&'static str),
    /// A plan's step names an action the executive does not know.
    #[error("unknown action {0}")]
    UnknownAction(String),
    /// The belief rejected an observation.
    #[error(transparent)]
    Belief(#[from] CategoricalError),
    /// The belief advisor failed.
    #[error("{0}")]
    Advisor(AdviceError),
    /// The belief advisor's answer cannot replace the belief.
    #[error("the belief advisor's answer: {0}")]
    Advice(CategoricalError),
    /// The episode planned as often as it may.
    #[error("replan cap of {0} reached")]
    ReplanCap(usize),
}
