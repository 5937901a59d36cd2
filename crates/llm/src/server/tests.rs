//! The server over real sockets, with a small scripted model in place of a GGUF one.

use super::*;
use std::io::{Read, Write};

/// Five tokens `a`…`e`; token 4 stops; the prompt is one token per byte of the user
/// message; a user message "panic" panics.
struct Fake;

impl ServedModel for Fake {
    fn name(&self) -> String {
        "fake".into()
    }
    fn context(&self) -> usize {
        300
    }
    fn prompt_ids(&self, chat: &Chat) -> Result<Vec<u32>, LlmError> {
        Ok(vec![0; chat.user.len()])
    }
    fn distribution(&mut self, chat: &Chat) -> Result<Vec<f32>, LlmError> {
        assert!(chat.user != "panic", "scripted panic");
        Ok(vec![-0.1, -2.0, f32::NEG_INFINITY, -3.0, -4.0])
    }
    fn token_text(&self, id: u32) -> String {
        ["a", "b", "c", "d", "e"][id as usize].into()
    }
    fn complete(&mut self, chat: &Chat, g: &Generation) -> Result<Completion, LlmError> {
        self.distribution(chat)?;
        let n = g.max_tokens.min(3);
        Ok(Completion {
            text: "a".repeat(n),
            tokens: n,
            stopped: n < g.max_tokens,
        })
    }
    fn reset(&mut self) {}
}

struct Running {
    addr: String,
    stop: StopHandle,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.stop();
        if let Some(h) = self.handle.take() {
            h.join().unwrap();
        }
    }
}

fn start(options: ServerOptions) -> Running {
    let server = Server::bind_with("127.0.0.1:0", Fake, None, options).unwrap();
    let addr = server.addr();
    let stop = Server::stop_handle();
    let s = stop.clone();
    let handle = Some(std::thread::spawn(move || server.run(s)));
    Running { addr, stop, handle }
}

fn quick() -> ServerOptions {
    ServerOptions {
        idle_timeout: Duration::from_millis(300),
        request_timeout: Duration::from_secs(5),
        max_body: 4096,
        max_prompt_tokens: 32,
        ..ServerOptions::default()
    }
}

/// Sends raw bytes, returns the status and the JSON body.
fn raw(addr: &str, bytes: &[u8]) -> (u16, Value) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(bytes).unwrap();
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    let status = out[9..12].parse().unwrap();
    let body = out.split_once("\r\n\r\n").unwrap().1;
    (status, serde_json::from_str(body).unwrap_or(Value::Null))
}

fn post(addr: &str, path: &str, body: &Value, extra: &str) -> (u16, Value) {
    let b = body.to_string();
    let req = format!(
        "POST {path} HTTP/1.1\r\nHost: x\r\n{extra}Content-Length: {}\r\n\r\n{b}",
        b.len()
    );
    raw(addr, req.as_bytes())
}

fn get(addr: &str, path: &str) -> (u16, Value) {
    raw(
        addr,
        format!("GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").as_bytes(),
    )
}

fn hi(extra: Value) -> Value {
    let mut v = json!({"messages": [{"role": "user", "content": "hi"}]});
    for (k, x) in extra.as_object().unwrap() {
        v[k] = x.clone();
    }
    v
}

const CHAT: &str = "/v1/chat/completions";

#[test]
fn answers_with_logprobs_usage_and_finish_reasons() {
    let s = start(quick());
    let (st, v) = post(
        &s.addr,
        CHAT,
        &hi(json!({"logprobs": true, "top_logprobs": 20, "max_tokens": 1, "temperature": 0.001})),
        "",
    );
    assert_eq!(st, 200, "{v}");
    let tops = v["choices"][0]["logprobs"]["content"][0]["top_logprobs"]
        .as_array()
        .unwrap();
    assert_eq!(tops.len(), 5);
    assert!(
        tops.iter().all(|t| t["logprob"].is_f64()),
        "no null logprob: {v}"
    );
    assert_eq!(tops[4]["logprob"], -9999.0);
    assert_eq!(v["choices"][0]["finish_reason"], "length");
    assert_eq!(v["usage"]["prompt_tokens"], 2);
    let (_, v) = post(&s.addr, CHAT, &hi(json!({"max_tokens": 10})), "");
    assert_eq!(v["choices"][0]["message"]["content"], "aaa");
    assert_eq!(v["choices"][0]["finish_reason"], "stop");
    assert_eq!(get(&s.addr, "/v1/models").1["data"][0]["id"], "fake");
}

#[test]
fn bad_requests_are_400s_and_the_server_stays_up() {
    let s = start(quick());
    for body in [
        hi(json!({"max_tokens": -5})),
        hi(json!({"max_tokens": "1"})),
        hi(json!({"logprobs": true, "top_logprobs": 1000})),
        hi(json!({"logprobs": true, "logit_bias": {"1": 1e308}})),
        hi(json!({"logprobs": true, "logit_bias": {"99": 1}})),
        hi(json!({"messages": [{"role": "user", "content": "x".repeat(40)}]})),
        hi(json!({"max_tokens": 299})),
    ] {
        let (st, v) = post(&s.addr, CHAT, &body, "");
        assert_eq!(st, 400, "{body} gave {v}");
        assert!(v["error"]["message"].is_string());
    }
    assert_eq!(
        raw(
            &s.addr,
            b"POST /v1/chat/completions HTTP/1.1\r\nContent-Length: 3\r\n\r\n{x}"
        )
        .0,
        400
    );
    assert_eq!(get(&s.addr, "/nowhere").0, 404);
    assert_eq!(get(&s.addr, CHAT).0, 405);
    assert_eq!(raw(&s.addr, b"garbage\r\n\r\n").0, 400);
    assert_eq!(
        raw(
            &s.addr,
            b"POST /v1/chat/completions HTTP/1.1\r\nContent-Length: 100000000\r\n\r\n"
        )
        .0,
        413
    );
    assert_eq!(
        raw(
            &s.addr,
            b"POST /v1/embeddings HTTP/1.1\r\nContent-Length: 13\r\n\r\n{\"input\":\"a\"}"
        )
        .0,
        404,
        "no embedder"
    );
    let (st, v) = post(
        &s.addr,
        CHAT,
        &hi(json!({"messages": [{"role": "user", "content": "panic"}], "logprobs": true})),
        "",
    );
    assert_eq!(st, 500);
    assert!(v["error"]["message"].as_str().unwrap().len() < 200);
    assert_eq!(post(&s.addr, CHAT, &hi(json!({})), "").0, 200);
}

#[test]
fn a_slow_client_holds_only_itself_and_times_out() {
    let s = start(quick());
    let mut slow = TcpStream::connect(&s.addr).unwrap();
    slow.write_all(b"POST /v1/chat/completions HTTP/1.1\r\nContent-Length: 1000\r\n\r\n{")
        .unwrap();
    let t = Instant::now();
    assert_eq!(get(&s.addr, "/v1/models").0, 200);
    assert_eq!(post(&s.addr, CHAT, &hi(json!({})), "").0, 200);
    assert!(t.elapsed() < Duration::from_secs(2));
    slow.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut out = String::new();
    let _ = slow.read_to_string(&mut out);
    assert!(out.starts_with("HTTP/1.1 408"), "{out}");
    let silent = TcpStream::connect(&s.addr).unwrap();
    assert_eq!(get(&s.addr, "/health").0, 200);
    drop(silent);
}

#[test]
fn too_many_connections_get_503() {
    let s = start(ServerOptions {
        max_connections: 2,
        ..quick()
    });
    let held: Vec<TcpStream> = (0..2)
        .map(|_| TcpStream::connect(&s.addr).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(get(&s.addr, "/health").0, 503);
    drop(held);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(get(&s.addr, "/health").0, 200);
}

#[test]
fn the_api_key_is_checked() {
    let s = start(ServerOptions {
        api_key: Some("sekret".into()),
        ..quick()
    });
    assert_eq!(post(&s.addr, CHAT, &hi(json!({})), "").0, 401);
    assert_eq!(
        post(
            &s.addr,
            CHAT,
            &hi(json!({})),
            "Authorization: Bearer nope\r\n"
        )
        .0,
        401
    );
    assert_eq!(get(&s.addr, "/v1/models").0, 401);
    assert_eq!(get(&s.addr, "/health").0, 200);
    assert_eq!(
        post(
            &s.addr,
            CHAT,
            &hi(json!({})),
            "Authorization: Bearer sekret\r\n"
        )
        .0,
        200
    );
}

#[test]
fn expect_continue_is_answered() {
    let s = start(quick());
    let b = hi(json!({})).to_string();
    let mut c = TcpStream::connect(&s.addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let head = format!(
        "POST {CHAT} HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: {}\r\n\r\n",
        b.len()
    );
    c.write_all(head.as_bytes()).unwrap();
    let mut first = [0u8; 25];
    c.read_exact(&mut first).unwrap();
    assert!(first.starts_with(b"HTTP/1.1 100 Continue"));
    c.write_all(b.as_bytes()).unwrap();
    let mut out = String::new();
    let _ = c.read_to_string(&mut out);
    assert!(out.starts_with("HTTP/1.1 200"), "{out}");
}

#[test]
fn a_load_of_clients_is_answered_beside_a_slow_one_and_oversize_bodies() {
    let s = start(ServerOptions {
        idle_timeout: Duration::from_secs(5),
        ..quick()
    });
    let mut slow = TcpStream::connect(&s.addr).unwrap();
    slow.write_all(b"POST /v1/chat/completions HTTP/1.1\r\nContent-Length: 500\r\n\r\n{\"mess")
        .unwrap();
    let clients: Vec<_> = (0..12)
        .map(|i| {
            let addr = s.addr.clone();
            std::thread::spawn(move || {
                let mut statuses = Vec::new();
                for k in 0..4 {
                    let (st, _) = if (i + k) % 5 == 0 {
                        raw(&addr, b"POST /v1/chat/completions HTTP/1.1\r\nContent-Length: 5000000\r\n\r\n")
                    } else {
                        post(&addr, CHAT, &hi(json!({"logprobs": true, "top_logprobs": 2})), "")
                    };
                    statuses.push(((i + k) % 5 == 0, st));
                }
                statuses
            })
        })
        .collect();
    for c in clients {
        for (oversize, st) in c.join().unwrap() {
            assert_eq!(st, if oversize { 413 } else { 200 });
        }
    }
    slow.write_all(b"ages\": []}").unwrap();
    drop(slow);
}
