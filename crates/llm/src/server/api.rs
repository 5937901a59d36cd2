//! The OpenAI-compatible requests the server takes, checked field by field before
//! the model sees them: every value out of range is a 400 naming the field, never a
//! default put in its place.

use crate::{Chat, Generation};
use serde_json::{json, Value};

/// The most new tokens one request may ask for.
pub const MAX_NEW_TOKENS: usize = 4096;

/// The most `top_logprobs` (OpenAI's own limit).
pub const MAX_TOP_LOGPROBS: usize = 20;

/// The most `logit_bias` entries (OpenAI's own limit), and the bound on each value.
pub const MAX_BIASES: usize = 300;
const MAX_BIAS: f64 = 100.0;

/// The most texts one embeddings request may send.
pub const MAX_INPUTS: usize = 256;

/// A rejected request: the status and the message.
#[derive(Debug, PartialEq)]
pub struct Reject(pub u16, pub String);

fn bad(message: impl Into<String>) -> Reject {
    Reject(400, message.into())
}

/// A checked chat completion request.
#[derive(Debug, PartialEq)]
pub struct ChatRequest {
    /// System, user and prefill.
    pub chat: Chat,
    /// Decoding.
    pub generation: Generation,
    /// Whether to return the first token's log-probabilities.
    pub logprobs: bool,
    /// How many alternatives with them.
    pub top_logprobs: usize,
    /// Added to the logits of token ids (before the log-probabilities are read).
    pub logit_bias: Vec<(usize, f32)>,
}

/// Checks a chat completion request's body.
pub fn chat_request(v: &Value) -> Result<ChatRequest, Reject> {
    let obj = v
        .as_object()
        .ok_or_else(|| bad("the body must be a JSON object"))?;
    if obj.get("stream").and_then(Value::as_bool) == Some(true) {
        return Err(bad("stream: streaming is not supported"));
    }
    if let Some(n) = obj.get("n") {
        if n.as_u64() != Some(1) {
            return Err(bad("n: only 1 choice is supported"));
        }
    }
    if let Some(p) = obj.get("top_p") {
        if p.as_f64() != Some(1.0) {
            return Err(bad("top_p: only 1 is supported"));
        }
    }
    let max_tokens = match obj.get("max_completion_tokens").or(obj.get("max_tokens")) {
        None | Some(Value::Null) => 256,
        Some(m) => int_in(m, "max_tokens", 1, MAX_NEW_TOKENS as u64)? as usize,
    };
    let temperature = match obj.get("temperature") {
        None | Some(Value::Null) => 0.0,
        Some(t) => t
            .as_f64()
            .filter(|t| (0.0..=2.0).contains(t))
            .ok_or_else(|| bad(format!("temperature: {t} is not a number from 0 to 2")))?,
    };
    let seed = match obj.get("seed") {
        None | Some(Value::Null) => 0,
        Some(s) => s
            .as_u64()
            .ok_or_else(|| bad(format!("seed: {s} is not a non-negative integer")))?,
    };
    let logprobs = match obj.get("logprobs") {
        None | Some(Value::Null) => false,
        Some(l) => l
            .as_bool()
            .ok_or_else(|| bad(format!("logprobs: {l} is not true or false")))?,
    };
    let top_logprobs = match obj.get("top_logprobs") {
        None | Some(Value::Null) => 0,
        Some(t) => int_in(t, "top_logprobs", 0, MAX_TOP_LOGPROBS as u64)? as usize,
    };
    if top_logprobs > 0 && !logprobs {
        return Err(bad("top_logprobs needs logprobs: true"));
    }
    Ok(ChatRequest {
        chat: chat_of(obj.get("messages"))?,
        generation: Generation {
            max_tokens,
            temperature,
            seed,
        },
        logprobs,
        top_logprobs,
        logit_bias: biases(obj.get("logit_bias"))?,
    })
}

fn int_in(v: &Value, name: &str, lo: u64, hi: u64) -> Result<u64, Reject> {
    v.as_u64()
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| bad(format!("{name}: {v} is not an integer from {lo} to {hi}")))
}

/// The chat of a request: an optional system message first, one user message, and
/// optionally a final assistant message continued as a prefill.
pub fn chat_of(messages: Option<&Value>) -> Result<Chat, Reject> {
    let msgs = messages
        .and_then(Value::as_array)
        .filter(|m| !m.is_empty())
        .ok_or_else(|| bad("messages: a non-empty array is required"))?;
    let mut chat = Chat::user("");
    let mut users = 0;
    for (i, m) in msgs.iter().enumerate() {
        let role = m.get("role").and_then(Value::as_str).unwrap_or("");
        let content = content_of(m.get("content")).ok_or_else(|| {
            bad(format!(
                "messages[{i}].content: a string or text parts is required"
            ))
        })?;
        match role {
            "system" | "developer" if i == 0 => chat.system = Some(content),
            "user" => {
                users += 1;
                chat.user = content;
            }
            "assistant" if i + 1 == msgs.len() => chat.assistant_prefix = content,
            "system" | "developer" => {
                return Err(bad(format!("messages[{i}]: a system message goes first")))
            }
            "assistant" => {
                return Err(bad(format!(
                "messages[{i}]: an assistant message is taken only last, as the answer's beginning"
            )))
            }
            other => return Err(bad(format!("messages[{i}].role: unknown role `{other}`"))),
        }
    }
    if users != 1 {
        return Err(bad(format!(
            "messages: exactly one user message is supported (found {users})"
        )));
    }
    Ok(chat)
}

/// A message's content: a string, or an array of `{"type": "text", "text": …}` parts.
fn content_of(v: Option<&Value>) -> Option<String> {
    match v? {
        Value::String(s) => Some(s.clone()),
        Value::Array(parts) => parts
            .iter()
            .map(|p| {
                (p.get("type")?.as_str()? == "text")
                    .then(|| p.get("text")?.as_str().map(String::from))?
            })
            .collect::<Option<Vec<_>>>()
            .map(|t| t.concat()),
        _ => None,
    }
}

fn biases(v: Option<&Value>) -> Result<Vec<(usize, f32)>, Reject> {
    let map = match v {
        None | Some(Value::Null) => return Ok(Vec::new()),
        Some(Value::Object(m)) => m,
        Some(_) => return Err(bad("logit_bias: an object of token id → bias is required")),
    };
    if map.len() > MAX_BIASES {
        return Err(bad(format!("logit_bias: at most {MAX_BIASES} entries")));
    }
    map.iter()
        .map(|(k, b)| {
            let id: usize = k
                .parse()
                .map_err(|_| bad(format!("logit_bias: key `{k}` is not a token id")))?;
            let b = b
                .as_f64()
                .filter(|b| (-MAX_BIAS..=MAX_BIAS).contains(b))
                .ok_or_else(|| {
                    bad(format!(
                        "logit_bias[{k}]: {b} is not a number from -100 to 100"
                    ))
                })?;
            Ok((id, b as f32))
        })
        .collect()
}

/// The texts of an embeddings request.
pub fn embedding_inputs(v: &Value) -> Result<Vec<String>, Reject> {
    let texts: Vec<String> = match v.get("input") {
        Some(Value::String(s)) => vec![s.clone()],
        Some(Value::Array(a)) if !a.is_empty() => a
            .iter()
            .map(|v| v.as_str().map(String::from))
            .collect::<Option<_>>()
            .ok_or_else(|| bad("input: strings are required"))?,
        _ => {
            return Err(bad(
                "input: a string or a non-empty array of strings is required",
            ))
        }
    };
    if texts.len() > MAX_INPUTS {
        return Err(bad(format!(
            "input: at most {MAX_INPUTS} texts per request"
        )));
    }
    Ok(texts)
}

/// Adds the biases and renormalises (as OpenAI's API does). A token id past the
/// vocabulary is a 400.
pub fn apply_bias(lp: &mut [f32], bias: &[(usize, f32)]) -> Result<(), Reject> {
    if bias.is_empty() {
        return Ok(());
    }
    for &(i, b) in bias {
        let n = lp.len();
        let x = lp.get_mut(i).ok_or_else(|| {
            bad(format!(
                "logit_bias: token id {i} is past the vocabulary ({n})"
            ))
        })?;
        *x += b;
    }
    let m = lp.iter().copied().fold(f32::MIN, f32::max);
    let z: f64 = lp.iter().map(|&x| ((x - m) as f64).exp()).sum();
    let log_z = m as f64 + z.ln();
    for x in lp.iter_mut() {
        *x = (*x as f64 - log_z) as f32;
    }
    Ok(())
}

/// A log-probability as JSON: finite, with −∞ as −9999 (OpenAI's own floor), so that
/// no client reads a `null`.
pub fn logprob(x: f32) -> f64 {
    if x.is_finite() {
        (x as f64).max(-9999.0)
    } else {
        -9999.0
    }
}

/// An error body as OpenAI's API writes them.
pub fn error_body(status: u16, message: &str) -> Value {
    let kind = match status {
        401 => "authentication_error",
        500 => "server_error",
        503 => "server_busy",
        _ => "invalid_request_error",
    };
    json!({"error": {"message": message, "type": kind, "code": status}})
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(extra: Value) -> Value {
        let mut v = json!({"messages": [{"role": "user", "content": "hi"}]});
        for (k, x) in extra.as_object().unwrap() {
            v[k] = x.clone();
        }
        v
    }

    #[test]
    fn a_plain_request_gets_the_defaults() {
        let r = chat_request(&req(json!({}))).unwrap();
        assert_eq!(r.chat, Chat::user("hi"));
        assert_eq!(r.generation.max_tokens, 256);
        assert_eq!(r.generation.temperature, 0.0);
        assert!(!r.logprobs && r.top_logprobs == 0 && r.logit_bias.is_empty());
    }

    #[test]
    fn every_out_of_range_field_is_named() {
        for (extra, field) in [
            (json!({"max_tokens": -5}), "max_tokens"),
            (json!({"max_tokens": "1"}), "max_tokens"),
            (json!({"max_tokens": 0}), "max_tokens"),
            (json!({"max_tokens": 1_000_000}), "max_tokens"),
            (json!({"temperature": -1}), "temperature"),
            (json!({"temperature": "hot"}), "temperature"),
            (json!({"seed": -3}), "seed"),
            (json!({"logprobs": "yes"}), "logprobs"),
            (
                json!({"logprobs": true, "top_logprobs": 1000}),
                "top_logprobs",
            ),
            (json!({"top_logprobs": 3}), "top_logprobs"),
            (json!({"logit_bias": {"5": 1e308}}), "logit_bias"),
            (json!({"logit_bias": {"x": 1}}), "logit_bias"),
            (json!({"logit_bias": [1]}), "logit_bias"),
            (json!({"stream": true}), "stream"),
            (json!({"n": 2}), "n"),
            (json!({"top_p": 0.5}), "top_p"),
            (json!({"messages": []}), "messages"),
            (
                json!({"messages": [{"role": "tool", "content": "x"}]}),
                "role",
            ),
            (
                json!({"messages": [{"role": "user", "content": 3}]}),
                "content",
            ),
            (
                json!({"messages": [{"role": "assistant", "content": "a"}, {"role": "user", "content": "b"}]}),
                "assistant",
            ),
            (
                json!({"messages": [{"role": "user", "content": "a"}, {"role": "user", "content": "b"}]}),
                "one user",
            ),
        ] {
            let Err(Reject(400, m)) = chat_request(&req(extra.clone())) else {
                panic!("{extra} was accepted");
            };
            assert!(m.contains(field), "{extra}: {m}");
        }
        assert!(chat_request(&json!([1])).is_err());
    }

    #[test]
    fn text_parts_prefill_and_bias() {
        let r = chat_request(&json!({"messages": [
            {"role": "system", "content": "S"},
            {"role": "user", "content": [{"type": "text", "text": "U"}, {"type": "text", "text": "V"}]},
            {"role": "assistant", "content": "The answer is ("}],
            "logprobs": true, "top_logprobs": 20, "logit_bias": {"1": 100, "2": 100}}))
        .unwrap();
        assert_eq!(
            r.chat,
            Chat::user("UV")
                .with_system("S")
                .with_prefix("The answer is (")
        );
        let mut lp = vec![(0.5f32).ln(), (0.25f32).ln(), (0.25f32).ln()];
        apply_bias(&mut lp, &r.logit_bias).unwrap();
        assert!((lp[1].exp() - 0.5).abs() < 1e-5 && (lp[2].exp() - 0.5).abs() < 1e-5);
        assert!(apply_bias(&mut lp, &[(3, 1.0)]).is_err());
        assert_eq!(logprob(f32::NEG_INFINITY), -9999.0);
        assert_eq!(logprob(-0.5), -0.5);
    }

    #[test]
    fn embedding_inputs_are_bounded() {
        assert_eq!(embedding_inputs(&json!({"input": "a"})).unwrap(), vec!["a"]);
        assert!(embedding_inputs(&json!({"input": []})).is_err());
        assert!(embedding_inputs(&json!({"input": [1]})).is_err());
        let many: Vec<String> = (0..300).map(|i| i.to_string()).collect();
        assert!(embedding_inputs(&json!({ "input": many })).is_err());
    }
}
