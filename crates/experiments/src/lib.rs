//! Studies of the CoCo-TAMP agent, as the paper's ablation (the CoCo-TAMP paper's appendix L):
//! a [`Study`] (layouts × methods × problems, from a TOML file, flags or a preset)
//! expands into [`Job`]s; a [`ResultsDir`] keeps the study's configuration and an
//! append-only JSON-lines file of episode records, so an interrupted study resumes with
//! only the missing episodes and a record is never half-read; [`run`] runs the jobs on
//! worker threads with a progress line; shards of a study run anywhere and
//! [`merge`] combines them, checking for duplicates and gaps; [`report()`] makes the
//! tables (mean ± std, paired differences with t-based 95 % intervals, the paper's
//! numbers beside ours) and the plots.
//!
//! The crate knows nothing about robots or language models: an episode is a closure
//! from a [`Job`] to a JSON record with a `result` object (`success`, `replans`,
//! `planning_time`, `execution_time`), which studies and reports read typed as a
//! [`Summary`].

mod changes;
mod overrides;
mod paper;
mod progress;
pub mod report;
mod runner;
pub mod stats;
mod store;
mod study;
mod summary;

pub use changes::StudyChanges;
pub use overrides::Overrides;
pub use progress::Progress;
pub use report::{belief_rank, report, ReportFiles};
pub use runner::run;
pub use store::{merge, MergeSummary, ResultsDir};
pub use study::{Colocation, Job, Shard, Study};
pub use summary::{InitialBelief, Outcome, PriorScore, Summary};

/// What can go wrong in a study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why (in the message, so not also a source printed again).
        reason: std::io::Error,
    },
    /// A study file or flag is malformed.
    #[error("{0}")]
    Config(String),
    /// The results folder belongs to another study, or is in a bad state.
    #[error("{0}")]
    Results(String),
}

impl Error {
    fn io(path: &std::path::Path, reason: std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            reason,
        }
    }
}
