//! Common sense from language models (the CoCo-TAMP paper's appendices B, E, G, J).
//!
//! One trait, [`LanguageModel`], gives what the priors need from a model: next-token
//! log-probabilities restricted to candidate tokens (the option letters of a
//! multiple-choice question), log-likelihoods of continuations (cloze scoring), and
//! short generation. [`Embedder`] gives sentence embeddings. Implementations:
//! [`embedded::EmbeddedModel`] runs a GGUF file in-process on the CPU with candle (its
//! tokenizer and chat template read from the file), [`minilm::MiniLm`] embeds with
//! all-MiniLM-L6-v2, [`http::OpenAiClient`] talks to any OpenAI-compatible server, and
//! [`cache::Cached`] wraps any of them with a persistent SQLite answer cache.
//! [`prior`] builds the MCQA and cloze priors, with position debiasing; [`prompts`]
//! holds every prompt.

pub mod cache;
pub mod decoder;
pub mod embedded;
pub mod eval;
mod gguf_check;
pub mod http;
pub mod minilm;
pub mod prior;
pub mod prompts;
pub mod reuse;
pub mod server;
mod template;
mod tokenizer;

use serde::{Deserialize, Serialize};

/// A chat prompt: an optional system message, the user's message, and the beginning
/// of the assistant's answer (e.g. `The answer is (`), which the model continues.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Chat {
    /// System message.
    pub system: Option<String>,
    /// User message.
    pub user: String,
    /// Start of the assistant's turn.
    pub assistant_prefix: String,
}

impl Chat {
    /// A chat with only a user message.
    pub fn user(text: impl Into<String>) -> Chat {
        Chat {
            system: None,
            user: text.into(),
            assistant_prefix: String::new(),
        }
    }

    /// With a system message.
    pub fn with_system(mut self, text: impl Into<String>) -> Chat {
        self.system = Some(text.into());
        self
    }

    /// With the assistant's turn begun.
    pub fn with_prefix(mut self, text: impl Into<String>) -> Chat {
        self.assistant_prefix = text.into();
        self
    }
}

/// Decoding parameters of [`LanguageModel::generate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Generation {
    /// Most new tokens.
    pub max_tokens: usize,
    /// 0 for greedy decoding.
    pub temperature: f64,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for Generation {
    fn default() -> Self {
        Generation {
            max_tokens: 96,
            temperature: 0.0,
            seed: 0,
        }
    }
}

/// What can go wrong asking a model.
#[derive(Debug, thiserror::Error)]
pub enum LlmError {
    /// A model file is missing.
    #[error("model file {path} not found; `{fetch}` fetches it")]
    MissingModel {
        /// The path looked at.
        path: String,
        /// The command that fetches it.
        fetch: String,
    },
    /// The model file could not be read or run.
    #[error("model {model}: {message}")]
    Model {
        /// Which model.
        model: String,
        /// What failed.
        message: String,
    },
    /// A server could not be reached, timed out, or answered with an error.
    #[error("{url}: {message} (prompt {prompt_id})")]
    Server {
        /// Endpoint.
        url: String,
        /// Prompt id (its cache key).
        prompt_id: String,
        /// What happened.
        message: String,
    },
    /// An answer without what was asked for (no usable log-probabilities, a garbled
    /// answer).
    #[error("unusable answer to prompt {prompt_id}: {message}")]
    BadAnswer {
        /// Prompt id.
        prompt_id: String,
        /// What is wrong.
        message: String,
    },
    /// The backend cannot do this.
    #[error("{backend} cannot {what}")]
    Unsupported {
        /// Backend.
        backend: String,
        /// What was asked.
        what: String,
    },
    /// The answer cache failed.
    #[error("answer cache {path}: {message}")]
    Cache {
        /// Database file.
        path: String,
        /// What failed.
        message: String,
    },
}

/// A language model.
pub trait LanguageModel {
    /// Identifies backend and model for the cache, e.g. `embedded:sha256:…`.
    fn model_id(&self) -> String;

    /// Log-probabilities of each candidate as the next token after `chat` (each
    /// candidate a string that is one token, such as a letter), over the full
    /// vocabulary, not renormalised.
    fn next_token_logprobs(
        &mut self,
        chat: &Chat,
        candidates: &[String],
    ) -> Result<Vec<f64>, LlmError>;

    /// Log-likelihood of each continuation text after `chat`'s assistant prefix.
    fn continuation_logprobs(
        &mut self,
        chat: &Chat,
        continuations: &[String],
    ) -> Result<Vec<f64>, LlmError>;

    /// Generates the rest of the assistant's answer.
    fn generate(&mut self, chat: &Chat, params: &Generation) -> Result<String, LlmError>;
}

/// A sentence-embedding model.
pub trait Embedder {
    /// Identifies backend and model for the cache.
    fn model_id(&self) -> String;

    /// Unit-length embeddings, one per text.
    fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError>;
}

/// Cosine similarity of two vectors.
pub fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum();
    let na: f64 = a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        dot / (na * nb)
    }
}

/// Where models live ([`models_location`]).
pub fn models_dir() -> std::path::PathBuf {
    models_location().0
}

/// Where the models folder is, and by which rule (the first that applies):
/// `$COCOTAMP_MODELS`; a `models/` folder beside the executable or up to three levels
/// above it (a checkout's `target/release/cocotamp` finds the checkout's `models/`, a
/// binary installed as `PREFIX/bin/cocotamp` finds `PREFIX/models`); the checkout the binary
/// was built from, if its `models/` still exists; else `models/` in the working
/// directory.
pub fn models_location() -> (std::path::PathBuf, String) {
    if let Ok(d) = std::env::var("COCOTAMP_MODELS") {
        return (d.into(), "from $COCOTAMP_MODELS".into());
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(d) = exe
            .ancestors()
            .skip(1)
            .take(4)
            .map(|a| a.join("models"))
            .find(|d| d.is_dir())
        {
            return (d, format!("found above the executable ({})", exe.display()));
        }
    }
    let built = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    if built.is_dir() {
        let built = built.canonicalize().unwrap_or(built);
        return (built, "the checkout this binary was built from".into());
    }
    (
        "models".into(),
        "none found: models/ in the working directory".into(),
    )
}
