//! Which language model and embedder answer, and through which cache: a plain
//! description of a backend (the command line's flags map onto it) and the models
//! it opens.

use crate::Error;
use llm::cache::{AnswerCache, Cached, CachedEmbedder};
use llm::embedded::{EmbeddedModel, LoadOptions};
use llm::http::{HttpConfig, OpenAiClient};
use llm::prior::PriorMethod;
use llm::{Embedder, LanguageModel};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The default embedded model (fetched by `scripts/fetch-models`).
pub const DEFAULT_GGUF: &str = "qwen2.5-coder-1.5b-instruct-q4_k_m.gguf";
/// The other installable GGUF model.
pub const SMALL_GGUF: &str = "SmolLM2-135M-Instruct.Q4_1.gguf";
/// The embedding model's folder.
pub const MINILM_DIR: &str = "all-MiniLM-L6-v2";

/// A language model that can be sent between threads.
pub type Model = Box<dyn LanguageModel + Send>;

/// How a prior is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PriorReading {
    /// MCQA for servers and embedded models of 500 MB or more, cloze for smaller ones.
    Auto,
    /// Letter MCQA (the CoCo-TAMP paper's appendix B).
    Mcqa,
    /// Option likelihood in a cloze sentence.
    Cloze,
}

/// A backend: an embedded GGUF model or an OpenAI-compatible server, the answer
/// cache, and whether only cached answers may be used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BackendSpec {
    /// A GGUF file to run in-process (none: the default under the models folder).
    pub model: Option<PathBuf>,
    /// An OpenAI-compatible server's base URL.
    pub server: Option<String>,
    /// The model name sent to the server.
    pub server_model: String,
    /// The embedding model name sent to the server.
    pub server_embedding_model: String,
    /// Do not send the answer's beginning as a final assistant message.
    pub no_prefill: bool,
    /// Request timeout, seconds.
    pub timeout: u64,
    /// CPU threads of the embedded model.
    pub threads: usize,
    /// The answer cache (none: `answers.sqlite` in the models folder).
    pub cache: Option<PathBuf>,
    /// Only replay cached answers.
    pub offline: bool,
}

impl Default for BackendSpec {
    fn default() -> Self {
        BackendSpec {
            model: None,
            server: None,
            server_model: "gpt-4o".into(),
            server_embedding_model: "text-embedding-3-small".into(),
            no_prefill: false,
            timeout: 60,
            threads: 1,
            cache: None,
            offline: false,
        }
    }
}

impl BackendSpec {
    /// Opens the answer cache.
    pub fn open_cache(&self) -> Result<AnswerCache, Error> {
        Ok(AnswerCache::open(&self.cache_path())?)
    }

    /// Where the answer cache is.
    pub fn cache_path(&self) -> PathBuf {
        self.cache
            .clone()
            .unwrap_or_else(|| llm::models_dir().join("answers.sqlite"))
    }

    fn http(&self, url: &str) -> OpenAiClient {
        let mut c = HttpConfig::new(url, &self.server_model);
        c.embedding_model = self.server_embedding_model.clone();
        c.prefill = !self.no_prefill;
        c.timeout = std::time::Duration::from_secs(self.timeout);
        OpenAiClient::new(c)
    }

    /// The GGUF path to load.
    pub fn gguf(&self) -> PathBuf {
        self.model
            .clone()
            .unwrap_or_else(|| llm::models_dir().join(DEFAULT_GGUF))
    }

    /// The backend in one line, for study records: `server:URL#MODEL` or the GGUF path.
    pub fn describe(&self) -> String {
        match (&self.server, &self.model) {
            (Some(url), _) => format!("server:{url}#{}", self.server_model),
            (None, Some(path)) => path.display().to_string(),
            (None, None) => format!("embedded default ({DEFAULT_GGUF})"),
        }
    }

    /// The backend a study file's `llm` names, as [`BackendSpec::describe`] writes it
    /// (empty or `embedded default (…)`: the default GGUF; `server:URL#MODEL`; else a
    /// GGUF path), keeping this one's cache, threads and other settings.
    pub fn with_llm(&self, llm: &str) -> BackendSpec {
        let mut b = self.clone();
        (b.model, b.server) = (None, None);
        if llm.is_empty() || llm.starts_with("embedded default") {
            return b;
        }
        if let Some(rest) = llm.strip_prefix("server:") {
            let (url, model) = rest.rsplit_once('#').unwrap_or((rest, &self.server_model));
            b.server = Some(url.to_string());
            b.server_model = model.to_string();
        } else {
            b.model = Some(PathBuf::from(llm));
        }
        b
    }

    /// The backends `cocotamp llm eval` asks, each with its name: this one alone when
    /// it is a server, else one per GGUF of `ggufs` (none given: the installed default
    /// and small models), named by its file.
    pub fn eval_targets(&self, ggufs: &[PathBuf]) -> Result<Vec<(String, BackendSpec)>, Error> {
        if self.is_http() {
            return Ok(vec![(self.server_model.clone(), self.clone())]);
        }
        let files: Vec<PathBuf> = if ggufs.is_empty() {
            [DEFAULT_GGUF, SMALL_GGUF]
                .iter()
                .map(|f| llm::models_dir().join(f))
                .filter(|p| p.exists())
                .collect()
        } else {
            ggufs.to_vec()
        };
        if files.is_empty() {
            return Err(Error::Config(format!(
                "no GGUF model is installed in {}; run scripts/fetch-models",
                llm::models_dir().display()
            )));
        }
        let named = |f: PathBuf| {
            let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
            let spec = BackendSpec {
                model: Some(f),
                ..self.clone()
            };
            (name.unwrap_or_default(), spec)
        };
        Ok(files.into_iter().map(named).collect())
    }

    /// An OpenAI-compatible server at `addr` of this backend's GGUF (loaded on
    /// `threads` threads, answering uncached) and, with `embedder`, of the MiniLM
    /// sentence embedder in the models folder.
    pub fn serve(
        &self,
        addr: &str,
        embedder: bool,
        options: llm::server::ServerOptions,
    ) -> Result<llm::server::Server, Error> {
        let threads = self.threads;
        let m = EmbeddedModel::load(&self.gguf(), &LoadOptions { threads })?;
        let e: Option<Box<dyn Embedder + Send>> = match embedder {
            true => Some(Box::new(llm::minilm::MiniLm::load(
                &llm::models_dir().join(MINILM_DIR),
            )?)),
            false => None,
        };
        Ok(llm::server::Server::bind_with(addr, m, e, options)?)
    }

    /// Whether the backend is a server.
    pub fn is_http(&self) -> bool {
        self.server.is_some()
    }

    /// The language model, behind the cache.
    pub fn language_model(&self) -> Result<Model, Error> {
        let cache = self.open_cache()?;
        if let Some(url) = &self.server {
            let c = self.http(url);
            let id = LanguageModel::model_id(&c);
            return Ok(Box::new(if self.offline {
                Cached::offline(id, cache)
            } else {
                Cached::new(c, id, cache)
            }));
        }
        let path = self.gguf();
        if self.offline {
            let id = llm::embedded::model_id_of(&path).map_err(|e| Error::Model {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            return Ok(Box::new(Cached::<EmbeddedModel>::offline(id, cache)));
        }
        let m = EmbeddedModel::load(
            &path,
            &LoadOptions {
                threads: self.threads,
            },
        )?;
        let id = m.model_id();
        Ok(Box::new(Cached::new(m, id, cache)))
    }

    /// The embedder, behind the cache.
    pub fn embedder(&self) -> Result<Box<dyn Embedder + Send>, Error> {
        let cache = self.open_cache()?;
        if let Some(url) = &self.server {
            let c = self.http(url);
            let id = Embedder::model_id(&c);
            return Ok(Box::new(CachedEmbedder::new(c, id, cache)));
        }
        let m = llm::minilm::MiniLm::load(&llm::models_dir().join(MINILM_DIR))?;
        let id = m.model_id();
        Ok(Box::new(CachedEmbedder::new(m, id, cache)))
    }

    /// The prior method `reading` stands for, by `cocotamp llm eval` (BENCHMARKS.md):
    /// `auto` is MCQA for servers and for embedded models of at least 500 MB
    /// (Qwen2.5-1.5B: 15/15 MCQA, 12/15 cloze), cloze for smaller ones (SmolLM2-135M
    /// answers "C" to everything: 6/15 MCQA, 12/15 cloze).
    pub fn resolve(&self, reading: PriorReading) -> PriorMethod {
        match reading {
            PriorReading::Mcqa => PriorMethod::Mcqa,
            PriorReading::Cloze => PriorMethod::Cloze,
            PriorReading::Auto if self.is_http() => PriorMethod::Mcqa,
            PriorReading::Auto => {
                let size = std::fs::metadata(self.gguf()).map_or(u64::MAX, |m| m.len());
                if size >= 500_000_000 {
                    PriorMethod::Mcqa
                } else {
                    PriorMethod::Cloze
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_study_files_llm_names_the_backend_it_was_written_from() {
        let base = BackendSpec {
            threads: 2,
            ..BackendSpec::default()
        };
        for b in [
            BackendSpec::default(),
            BackendSpec {
                model: Some("models/other.gguf".into()),
                ..BackendSpec::default()
            },
            BackendSpec {
                server: Some("http://127.0.0.1:8080/v1".into()),
                server_model: "qwen".into(),
                ..BackendSpec::default()
            },
        ] {
            let again = base.with_llm(&b.describe());
            assert_eq!((&again.model, &again.server), (&b.model, &b.server));
            assert_eq!(again.server_model, b.server_model);
            assert_eq!(again.threads, 2);
        }
        assert_eq!(base.with_llm(""), base);
    }
}
