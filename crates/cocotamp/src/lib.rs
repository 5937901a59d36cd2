//! The cocotamp application: the paper's methods as data, their initial beliefs and
//! co-location strengths from a language model, the oracle or the household
//! generator, one episode of a method in a household with its record, and the
//! language-model backends they use. The `cocotamp` binary parses arguments and
//! prints; everything it runs is here (and in the crates below it).
//!
//! ```
//! let m = cocotamp::parse_method("mcqa+co-model").unwrap();
//! assert!(m.colocation && m.llm_prior());
//! assert!(cocotamp::parse_method("mqca").is_err());
//! ```

mod advice;
mod backend;
mod ceiling;
mod episode;
mod error;
pub mod figures;
mod method;
mod play;
mod pool;
mod precompute;
mod priors;
mod questions;
mod record;
mod replay;
mod study;
mod watched;

pub use advice::{advise, Advice};
pub use backend::{BackendSpec, Model, PriorReading, DEFAULT_GGUF, MINILM_DIR, SMALL_GGUF};
pub use ceiling::{ceiling, Ceiling};
pub use episode::{
    base_params, episode, episode_watched, initial_belief, Played, Settings, RESERVED,
};
pub use error::Error;
pub use method::{methods, parse_method, Method, PriorSource};
pub use pddl::spelling::did_you_mean;
pub use play::{household, play, Request};
pub use pool::{Loader, ModelPool};
pub use precompute::precompute;
pub use priors::{calibrate, describe, oracle, posterior};
pub use questions::{build as eval_questions, options as prior_options};
pub use record::{Line, Record, RecordError, SCHEMA};
pub use replay::replay_view;
pub use study::{
    answer_files, calibrate_study, check_study, methods_named, needs_calibration, run_study,
    setup_of, study_household, true_places, Workers, ANSWERS,
};
pub use watched::{Audience, Notice, Say, Watched};

/// The version and the commit this build comes from (`git describe`; `-dirty` when
/// the sources differ from it), as `--version` prints it.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("COCOTAMP_COMMIT"),
    ")"
);
