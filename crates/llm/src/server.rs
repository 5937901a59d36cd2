//! `cocotamp llm serve`: the embedded backend behind an OpenAI-compatible HTTP API on
//! loopback (or any address): `POST /v1/chat/completions` with `logprobs`,
//! `top_logprobs`, `logit_bias`, `max_tokens`, `temperature`, `seed`, and a final
//! assistant message continued as a prefill; `POST /v1/embeddings`; `GET /v1/models`.
//! Requests are answered one at a time.

use crate::embedded::EmbeddedModel;
use crate::{Chat, Embedder, Generation, LanguageModel, LlmError};
use serde_json::{json, Value};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A running server.
pub struct Server {
    http: tiny_http::Server,
    model: EmbeddedModel,
    embedder: Option<Box<dyn Embedder + Send>>,
    name: String,
}

/// Stops a server from another thread.
#[derive(Clone)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Asks the server to stop after the request in progress.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

impl Server {
    /// Binds `addr` (e.g. `127.0.0.1:8080`; port 0 picks one).
    pub fn bind(
        addr: &str,
        model: EmbeddedModel,
        embedder: Option<Box<dyn Embedder + Send>>,
    ) -> Result<Server, LlmError> {
        let http = tiny_http::Server::http(addr).map_err(|e| LlmError::Server {
            url: addr.to_string(),
            prompt_id: "-".into(),
            message: format!("cannot listen: {e}"),
        })?;
        let name = model.name().to_string();
        Ok(Server {
            http,
            model,
            embedder,
            name,
        })
    }

    /// The bound address.
    pub fn addr(&self) -> String {
        self.http
            .server_addr()
            .to_ip()
            .map(|a| a.to_string())
            .unwrap_or_default()
    }

    /// Serves until `stop` is set.
    pub fn run(mut self, stop: StopHandle) {
        while !stop.0.load(Ordering::SeqCst) {
            let Ok(Some(mut req)) = self.http.recv_timeout(Duration::from_millis(100)) else {
                continue;
            };
            let mut body = String::new();
            let _ = req.as_reader().read_to_string(&mut body);
            let (status, answer) = self.handle(req.method(), req.url(), &body);
            let resp = tiny_http::Response::from_string(answer.to_string())
                .with_status_code(status)
                .with_header(
                    "Content-Type: application/json"
                        .parse::<tiny_http::Header>()
                        .expect("static header"),
                );
            let _ = req.respond(resp);
        }
    }

    /// A stop handle for [`Server::run`].
    pub fn stop_handle() -> StopHandle {
        StopHandle(Arc::new(AtomicBool::new(false)))
    }

    fn handle(&mut self, method: &tiny_http::Method, url: &str, body: &str) -> (u16, Value) {
        let path = url.split('?').next().unwrap_or("");
        let parsed: Result<Value, _> = if body.is_empty() {
            Ok(Value::Null)
        } else {
            serde_json::from_str(body)
        };
        let req = match parsed {
            Ok(v) => v,
            Err(e) => return error(400, &format!("the body is not JSON: {e}")),
        };
        let result = match (method, path) {
            (tiny_http::Method::Get, "/v1/models") => Ok(json!({
                "object": "list",
                "data": [{"id": self.name, "object": "model", "owned_by": "cocotamp"}],
            })),
            (tiny_http::Method::Post, "/v1/chat/completions") => self.chat(&req),
            (tiny_http::Method::Post, "/v1/embeddings") => self.embeddings(&req),
            _ => return error(404, &format!("no route {path}")),
        };
        match result {
            Ok(v) => (200, v),
            Err(Reject(status, msg)) => error(status, &msg),
        }
    }

    fn chat(&mut self, req: &Value) -> Result<Value, Reject> {
        let chat = chat_of(req)?;
        let max_tokens = req.get("max_tokens").and_then(Value::as_u64).unwrap_or(256) as usize;
        let top = req.get("top_logprobs").and_then(Value::as_u64).unwrap_or(0) as usize;
        let want_logprobs = req
            .get("logprobs")
            .and_then(Value::as_bool)
            .unwrap_or(false);
        let gen = Generation {
            max_tokens,
            temperature: req
                .get("temperature")
                .and_then(Value::as_f64)
                .unwrap_or(0.0),
            seed: req.get("seed").and_then(Value::as_u64).unwrap_or(0),
        };
        let mut logprobs = Value::Null;
        let mut content = None;
        if want_logprobs {
            let mut lp = self
                .model
                .next_token_distribution(&chat)
                .map_err(internal)?;
            apply_bias(&mut lp, req.get("logit_bias"));
            let mut order: Vec<usize> = (0..lp.len()).collect();
            order.sort_by(|&a, &b| lp[b].total_cmp(&lp[a]));
            let entry =
                |i: usize| json!({"token": self.model.token_text(i as u32), "logprob": lp[i]});
            let tops: Vec<Value> = order.iter().take(top.max(1)).map(|&i| entry(i)).collect();
            let first = order[0];
            if max_tokens <= 1 {
                content = Some(self.model.token_text(first as u32));
            }
            logprobs = json!({"content": [{
                "token": self.model.token_text(first as u32),
                "logprob": lp[first],
                "top_logprobs": tops,
            }]});
        }
        let content = match content {
            Some(c) => c,
            None => self.model.generate(&chat, &gen).map_err(internal)?,
        };
        Ok(json!({
            "id": "cocotamp-chat",
            "object": "chat.completion",
            "model": self.name,
            "choices": [{
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "logprobs": logprobs,
                "finish_reason": "stop",
            }],
        }))
    }

    fn embeddings(&mut self, req: &Value) -> Result<Value, Reject> {
        let Some(e) = self.embedder.as_mut() else {
            return Err(Reject(
                404,
                "this server has no embedding model (--embedder)".into(),
            ));
        };
        let texts: Vec<String> = match req.get("input") {
            Some(Value::String(s)) => vec![s.clone()],
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| v.as_str().map(String::from))
                .collect::<Option<_>>()
                .ok_or_else(|| Reject(400, "input must be strings".into()))?,
            _ => return Err(Reject(400, "input is missing".into())),
        };
        let vs = e.embed(&texts).map_err(internal)?;
        let data: Vec<Value> = vs
            .iter()
            .enumerate()
            .map(|(i, v)| json!({"object": "embedding", "index": i, "embedding": v}))
            .collect();
        Ok(json!({"object": "list", "data": data, "model": e.model_id()}))
    }
}

struct Reject(u16, String);

fn internal(e: LlmError) -> Reject {
    Reject(500, e.to_string())
}

fn error(status: u16, message: &str) -> (u16, Value) {
    (
        status,
        json!({"error": {"message": message, "type": "invalid_request_error"}}),
    )
}

/// The chat of a request: system, user, and a final assistant message as prefill.
fn chat_of(req: &Value) -> Result<Chat, Reject> {
    let msgs = req
        .get("messages")
        .and_then(Value::as_array)
        .ok_or_else(|| Reject(400, "messages is missing".into()))?;
    let mut chat = Chat::user("");
    for m in msgs {
        let role = m.get("role").and_then(Value::as_str).unwrap_or("");
        let content = m
            .get("content")
            .and_then(Value::as_str)
            .ok_or_else(|| Reject(400, "a message has no string content".into()))?;
        match role {
            "system" => chat.system = Some(content.to_string()),
            "user" => chat.user = content.to_string(),
            "assistant" => chat.assistant_prefix = content.to_string(),
            other => return Err(Reject(400, format!("unknown role `{other}`"))),
        }
    }
    Ok(chat)
}

/// Adds `logit_bias` and renormalises (as OpenAI's API does).
fn apply_bias(lp: &mut [f32], bias: Option<&Value>) {
    let Some(Value::Object(map)) = bias else {
        return;
    };
    for (k, v) in map {
        if let (Ok(i), Some(b)) = (k.parse::<usize>(), v.as_f64()) {
            if let Some(x) = lp.get_mut(i) {
                *x += b as f32;
            }
        }
    }
    let m = lp.iter().copied().fold(f32::MIN, f32::max);
    let z: f64 = lp.iter().map(|&x| ((x - m) as f64).exp()).sum();
    let log_z = m as f64 + z.ln();
    for x in lp.iter_mut() {
        *x = (*x as f64 - log_z) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_become_chats_and_bias_renormalises() {
        let req = json!({"messages": [
            {"role": "system", "content": "S"},
            {"role": "user", "content": "U"},
            {"role": "assistant", "content": "The answer is ("}]});
        let chat = chat_of(&req).ok().unwrap();
        assert_eq!(
            chat,
            Chat::user("U")
                .with_system("S")
                .with_prefix("The answer is (")
        );
        assert!(chat_of(&json!({"messages": [{"role": "tool", "content": "x"}]})).is_err());
        let mut lp = vec![(0.5f32).ln(), (0.25f32).ln(), (0.25f32).ln()];
        apply_bias(&mut lp, Some(&json!({"1": 100, "2": 100})));
        assert!((lp[1].exp() - 0.5).abs() < 1e-5 && (lp[2].exp() - 0.5).abs() < 1e-5);
    }
}
