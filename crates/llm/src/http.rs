//! An OpenAI-compatible client (GPT-4o, vLLM, llama.cpp server, Ollama, and
//! `cocotamp llm serve`): chat completions with `logprobs`/`top_logprobs` (and
//! `logit_bias` when the candidates' token ids are known) for next-token
//! probabilities, plain completions for generation, and `/v1/embeddings`. Base URL and
//! key come from the caller (flags, or `OPENAI_BASE_URL` / `OPENAI_API_KEY`); every
//! request has a timeout and is retried with exponential backoff on connection errors,
//! 429 and 5xx. An unreachable server, a timeout, or an answer without usable
//! log-probabilities is an error naming the prompt id, never a uniform prior.

use crate::cache::AnswerCache;
use crate::{Chat, Embedder, Generation, LanguageModel, LlmError};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::time::Duration;

/// Client settings.
#[derive(Clone, Debug, PartialEq)]
pub struct HttpConfig {
    /// Base URL including `/v1`, e.g. `https://api.openai.com/v1`.
    pub base_url: String,
    /// Bearer key, if any.
    pub api_key: Option<String>,
    /// Model name sent to the server.
    pub model: String,
    /// Embedding model name.
    pub embedding_model: String,
    /// Per-request timeout.
    pub timeout: Duration,
    /// Retries after the first attempt.
    pub retries: u32,
    /// First backoff; doubled after each retry.
    pub backoff: Duration,
    /// Send the assistant prefix as a final assistant message (prefill), which
    /// llama.cpp, vLLM and `cocotamp llm serve` continue; off for APIs that do not.
    pub prefill: bool,
    /// How many top log-probabilities to ask for (OpenAI allows up to 20).
    pub top_logprobs: usize,
    /// Token ids of candidate strings on this server, for `logit_bias`.
    pub token_ids: BTreeMap<String, u32>,
}

impl HttpConfig {
    /// Settings for `base_url` and `model`, with the key from `OPENAI_API_KEY`.
    pub fn new(base_url: &str, model: &str) -> HttpConfig {
        HttpConfig {
            base_url: base_url.trim_end_matches('/').to_string(),
            api_key: std::env::var("OPENAI_API_KEY")
                .ok()
                .filter(|k| !k.is_empty()),
            model: model.to_string(),
            embedding_model: "text-embedding-3-small".into(),
            timeout: Duration::from_secs(60),
            retries: 3,
            backoff: Duration::from_millis(500),
            prefill: true,
            top_logprobs: 20,
            token_ids: BTreeMap::new(),
        }
    }
}

/// The OpenAI-compatible client.
pub struct OpenAiClient {
    config: HttpConfig,
    agent: ureq::Agent,
}

impl OpenAiClient {
    /// A client for `config`.
    pub fn new(config: HttpConfig) -> OpenAiClient {
        let agent = ureq::Agent::config_builder()
            .timeout_global(Some(config.timeout))
            .http_status_as_error(false)
            .build()
            .into();
        OpenAiClient { config, agent }
    }

    /// The settings.
    pub fn config(&self) -> &HttpConfig {
        &self.config
    }

    fn server_err(&self, url: &str, prompt_id: &str, message: String) -> LlmError {
        LlmError::Server {
            url: url.to_string(),
            prompt_id: prompt_id.to_string(),
            message,
        }
    }

    /// POSTs `body` to `path` with retries; the decoded JSON answer.
    fn post(&self, path: &str, body: &Value, prompt_id: &str) -> Result<Value, LlmError> {
        let url = format!("{}{path}", self.config.base_url);
        let mut wait = self.config.backoff;
        let mut last = String::new();
        for attempt in 0..=self.config.retries {
            if attempt > 0 {
                std::thread::sleep(wait);
                wait *= 2;
            }
            let mut req = self
                .agent
                .post(&url)
                .header("Content-Type", "application/json");
            if let Some(k) = &self.config.api_key {
                req = req.header("Authorization", &format!("Bearer {k}"));
            }
            match req.send(body.to_string().as_bytes()) {
                Err(e) => last = format!("cannot reach the server: {e}"),
                Ok(mut resp) => {
                    let status = resp.status().as_u16();
                    let text = resp.body_mut().read_to_string().unwrap_or_default();
                    if status == 429 || status >= 500 {
                        last = format!("HTTP {status}: {}", snippet(&text));
                        continue;
                    }
                    if status != 200 {
                        return Err(self.server_err(
                            &url,
                            prompt_id,
                            format!("HTTP {status}: {}", snippet(&text)),
                        ));
                    }
                    return serde_json::from_str(&text).map_err(|e| LlmError::BadAnswer {
                        prompt_id: prompt_id.to_string(),
                        message: format!(
                            "{url} answered with something that is not JSON ({e}): {}",
                            snippet(&text)
                        ),
                    });
                }
            }
        }
        Err(self.server_err(
            &url,
            prompt_id,
            format!("{last} (after {} attempts)", self.config.retries + 1),
        ))
    }

    fn messages(&self, chat: &Chat) -> Vec<Value> {
        let mut m = Vec::new();
        if let Some(s) = &chat.system {
            m.push(json!({"role": "system", "content": s}));
        }
        m.push(json!({"role": "user", "content": chat.user}));
        if self.config.prefill && !chat.assistant_prefix.is_empty() {
            m.push(json!({"role": "assistant", "content": chat.assistant_prefix}));
        }
        m
    }
}

fn snippet(text: &str) -> String {
    let t: String = text.chars().take(200).collect();
    if t.len() < text.len() {
        t + "…"
    } else {
        t
    }
}

/// The prompt id of a chat (the first 16 hex digits of its cache key).
pub fn prompt_id(model: &str, kind: &str, chat: &Chat) -> String {
    let req = serde_json::to_string(chat).unwrap_or_default();
    AnswerCache::key(model, kind, &req)[..16].to_string()
}

/// Normalises a returned token for matching a candidate: no surrounding blanks and
/// no opening parenthesis (`" (B"` → `B`).
fn bare(token: &str) -> &str {
    token.trim().trim_start_matches('(').trim()
}

impl LanguageModel for OpenAiClient {
    fn model_id(&self) -> String {
        format!("http:{}:{}", self.config.base_url, self.config.model)
    }

    fn next_token_logprobs(
        &mut self,
        chat: &Chat,
        candidates: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        let id = prompt_id(&LanguageModel::model_id(self), "next_token", chat);
        let bias: serde_json::Map<String, Value> = candidates
            .iter()
            .filter_map(|c| self.config.token_ids.get(c))
            .map(|t| (t.to_string(), json!(100)))
            .collect();
        let mut body = json!({
            "model": self.config.model,
            "messages": self.messages(chat),
            "max_tokens": 1,
            "temperature": 0,
            "logprobs": true,
            "top_logprobs": self.config.top_logprobs,
        });
        if !bias.is_empty() {
            body["logit_bias"] = Value::Object(bias);
        }
        let answer = self.post("/chat/completions", &body, &id)?;
        let top = answer
            .pointer("/choices/0/logprobs/content/0/top_logprobs")
            .and_then(Value::as_array)
            .ok_or_else(|| LlmError::BadAnswer {
                prompt_id: id.clone(),
                message: "the answer has no choices[0].logprobs.content[0].top_logprobs".into(),
            })?;
        let mut out = vec![f64::NEG_INFINITY; candidates.len()];
        for entry in top {
            let (Some(tok), Some(lp)) = (
                entry.get("token").and_then(Value::as_str),
                entry.get("logprob").and_then(Value::as_f64),
            ) else {
                continue;
            };
            if let Some(i) = candidates.iter().position(|c| c == bare(tok)) {
                // Several spellings of one candidate (`B`, ` B`) add up.
                out[i] = log_add(out[i], lp);
            }
        }
        if out.iter().all(|x| x.is_infinite()) {
            return Err(LlmError::BadAnswer {
                prompt_id: id,
                message: format!(
                    "none of {candidates:?} is among the top {} tokens",
                    top.len()
                ),
            });
        }
        Ok(out)
    }

    fn continuation_logprobs(
        &mut self,
        _chat: &Chat,
        _continuations: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        Err(LlmError::Unsupported {
            backend: "the OpenAI-compatible backend".into(),
            what: "score continuations (chat APIs do not return prompt log-probabilities); use the mcqa prior".into(),
        })
    }

    fn generate(&mut self, chat: &Chat, params: &Generation) -> Result<String, LlmError> {
        let id = prompt_id(&LanguageModel::model_id(self), "generate", chat);
        let body = json!({
            "model": self.config.model,
            "messages": self.messages(chat),
            "max_tokens": params.max_tokens,
            "temperature": params.temperature,
            "seed": params.seed,
        });
        let answer = self.post("/chat/completions", &body, &id)?;
        answer
            .pointer("/choices/0/message/content")
            .and_then(Value::as_str)
            .map(String::from)
            .ok_or_else(|| LlmError::BadAnswer {
                prompt_id: id,
                message: "the answer has no choices[0].message.content".into(),
            })
    }
}

impl Embedder for OpenAiClient {
    fn model_id(&self) -> String {
        format!(
            "http:{}:{}",
            self.config.base_url, self.config.embedding_model
        )
    }

    fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
        let id = AnswerCache::key(&Embedder::model_id(self), "embed", &texts.join("\n"))[..16]
            .to_string();
        let body = json!({"model": self.config.embedding_model, "input": texts});
        let answer = self.post("/embeddings", &body, &id)?;
        let bad = |m: &str| LlmError::BadAnswer {
            prompt_id: id.clone(),
            message: m.to_string(),
        };
        let data = answer
            .get("data")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("the answer has no data array"))?;
        if data.len() != texts.len() {
            return Err(bad("the answer has the wrong number of embeddings"));
        }
        let mut out = vec![Vec::new(); texts.len()];
        for (k, d) in data.iter().enumerate() {
            let i = d
                .get("index")
                .and_then(Value::as_u64)
                .map_or(k, |i| i as usize);
            let v: Vec<f32> = d
                .get("embedding")
                .and_then(Value::as_array)
                .ok_or_else(|| bad("an entry has no embedding"))?
                .iter()
                .map(|x| x.as_f64().map(|f| f as f32))
                .collect::<Option<_>>()
                .ok_or_else(|| bad("an embedding has a non-number"))?;
            *out.get_mut(i)
                .ok_or_else(|| bad("an index is out of range"))? = v;
        }
        Ok(out)
    }
}

fn log_add(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY {
        return b;
    }
    let m = a.max(b);
    m + ((a - m).exp() + (b - m).exp()).ln()
}
