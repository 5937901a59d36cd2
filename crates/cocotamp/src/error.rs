//! What can go wrong in the application.

/// An error of the application library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A language model, embedder or cache failed.
    #[error(transparent)]
    Llm(#[from] llm::LlmError),
    /// A study's overrides or files are wrong.
    #[error(transparent)]
    Study(#[from] experiments::Error),
    /// An episode parameter is out of range.
    #[error(transparent)]
    Params(#[from] agent::params::InvalidParameter),
    /// A model file cannot be identified.
    #[error("cannot identify the model {path}: {reason}")]
    Model {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A household cannot be generated.
    #[error("{0}")]
    Household(String),
    /// No copy of the language model could be lent.
    #[error("{0}")]
    Pool(String),
    /// A name of a method, setup or layout is unknown (the message lists the known).
    #[error("{0}")]
    Config(String),
    /// The language model could not advise about a household.
    #[error("asking about {household}: {source}")]
    Advice {
        /// Its layout and seed.
        household: String,
        /// Why.
        source: Box<Error>,
    },
    /// The co-location model cannot be calibrated.
    #[error("cannot calibrate the co-location model: {0}")]
    Calibration(String),
}
