//! `cocotamp llm serve`: a language model behind an OpenAI-compatible HTTP API:
//! `POST /v1/chat/completions` with `logprobs`, `top_logprobs`, `logit_bias`,
//! `max_tokens`, `temperature`, `seed`, and a final assistant message continued as a
//! prefill; `POST /v1/embeddings`; `GET /v1/models`; `GET /health`.
//!
//! Built to stay up whatever a client sends. Every connection has its own thread,
//! bounded in number, with deadlines on its reads, so a slow or silent client holds
//! only itself; bodies, prompts, new tokens, `top_logprobs` and `logit_bias` are
//! bounded and out-of-range values are a 400 naming the field (the `api` module); the model
//! answers one request at a time from a bounded queue (503 when it is full); a
//! failure inside the model is a short 500 and the server goes on (the model's
//! prompt cache is dropped). An optional API key is checked on every route but
//! `/health`.

mod api;
mod http;

pub use api::{MAX_NEW_TOKENS, MAX_TOP_LOGPROBS};

use crate::embedded::EmbeddedModel;
use crate::{Chat, Embedder, Generation, LlmError};
use api::{ChatRequest, Reject};
use serde_json::{json, Value};
use std::net::{TcpListener, TcpStream};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the server needs of a model.
pub trait ServedModel: Send {
    /// Its name, as `/v1/models` lists it.
    fn name(&self) -> String;
    /// Its context length, tokens.
    fn context(&self) -> usize;
    /// The prompt's token ids (the chat template applied).
    fn prompt_ids(&self, chat: &Chat) -> Result<Vec<u32>, LlmError>;
    /// Log-probabilities of every next token after `chat`.
    fn distribution(&mut self, chat: &Chat) -> Result<Vec<f32>, LlmError>;
    /// The text of one token.
    fn token_text(&self, id: u32) -> String;
    /// Generates a continuation.
    fn complete(&mut self, chat: &Chat, generation: &Generation) -> Result<Completion, LlmError>;
    /// Drops whatever state earlier requests left (after a failure).
    fn reset(&mut self);
}

/// A generated continuation.
#[derive(Clone, Debug, PartialEq)]
pub struct Completion {
    /// The text.
    pub text: String,
    /// Its tokens.
    pub tokens: usize,
    /// Whether it ended at a stop token (else at `max_tokens`).
    pub stopped: bool,
}

/// The server's limits and key.
#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// Required as `Authorization: Bearer KEY` when set.
    pub api_key: Option<String>,
    /// The most body bytes.
    pub max_body: usize,
    /// The most prompt tokens (memory grows with their square).
    pub max_prompt_tokens: usize,
    /// The most open connections.
    pub max_connections: usize,
    /// The most requests waiting for the model.
    pub queue: usize,
    /// The longest wait for a client's next bytes.
    pub idle_timeout: Duration,
    /// The longest a whole request may take to arrive.
    pub request_timeout: Duration,
    /// Print a line per request on stderr.
    pub log: bool,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            api_key: None,
            max_body: 1 << 20,
            max_prompt_tokens: 4096,
            max_connections: 64,
            queue: 16,
            idle_timeout: Duration::from_secs(10),
            request_timeout: Duration::from_secs(60),
            log: false,
        }
    }
}

/// A running server.
pub struct Server {
    listener: TcpListener,
    model: Box<dyn ServedModel>,
    embedder: Option<Box<dyn Embedder + Send>>,
    options: ServerOptions,
}

/// Stops a server from another thread.
#[derive(Clone)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Asks the server to stop after the requests in progress.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// A request for the model thread, with where its answer goes.
enum Job {
    Chat(ChatRequest),
    Embed(Vec<String>),
}

type Answer = (u16, Value);

/// What every connection thread shares.
struct Shared {
    options: ServerOptions,
    name: String,
    jobs: SyncSender<(Job, mpsc::Sender<Answer>)>,
    open: AtomicUsize,
}

impl Server {
    /// Binds `addr` (e.g. `127.0.0.1:8080`; port 0 picks one) with default limits.
    pub fn bind(
        addr: &str,
        model: impl ServedModel + 'static,
        embedder: Option<Box<dyn Embedder + Send>>,
    ) -> Result<Server, LlmError> {
        Server::bind_with(addr, model, embedder, ServerOptions::default())
    }

    /// Binds `addr` with `options`.
    pub fn bind_with(
        addr: &str,
        model: impl ServedModel + 'static,
        embedder: Option<Box<dyn Embedder + Send>>,
        options: ServerOptions,
    ) -> Result<Server, LlmError> {
        let listener = TcpListener::bind(addr).map_err(|e| LlmError::Server {
            url: addr.to_string(),
            prompt_id: "-".into(),
            message: format!("cannot listen: {e}"),
        })?;
        Ok(Server {
            listener,
            model: Box::new(model),
            embedder,
            options,
        })
    }

    /// The bound address.
    pub fn addr(&self) -> String {
        self.listener
            .local_addr()
            .map(|a| a.to_string())
            .unwrap_or_default()
    }

    /// Whether anyone beyond this machine can reach it.
    pub fn is_public(&self) -> bool {
        self.listener
            .local_addr()
            .is_ok_and(|a| !a.ip().is_loopback())
    }

    /// A stop handle for [`Server::run`].
    pub fn stop_handle() -> StopHandle {
        StopHandle(Arc::new(AtomicBool::new(false)))
    }

    /// Serves until `stop` is set.
    pub fn run(self, stop: StopHandle) {
        let (tx, rx) = mpsc::sync_channel(self.options.queue);
        let shared = Arc::new(Shared {
            name: self.model.name(),
            options: self.options.clone(),
            jobs: tx,
            open: AtomicUsize::new(0),
        });
        let (model, embedder) = (self.model, self.embedder);
        let max_prompt = self.options.max_prompt_tokens;
        let worker = std::thread::spawn(move || work(rx, model, embedder, max_prompt));
        let _ = self.listener.set_nonblocking(true);
        while !stop.0.load(Ordering::SeqCst) {
            match self.listener.accept() {
                Ok((stream, _)) => accept(stream, &shared),
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        }
        drop(shared);
        let _ = worker.join();
    }
}

/// Hands a new connection its thread, or answers 503 when too many are open.
fn accept(mut stream: TcpStream, shared: &Arc<Shared>) {
    let _ = stream.set_nonblocking(false);
    if shared.open.fetch_add(1, Ordering::SeqCst) >= shared.options.max_connections {
        shared.open.fetch_sub(1, Ordering::SeqCst);
        let body = api::error_body(503, "too many open connections; retry later");
        http::write_response(
            &mut stream,
            503,
            &[("Retry-After", "1".into())],
            &body.to_string(),
        );
        return;
    }
    let shared = Arc::clone(shared);
    std::thread::spawn(move || {
        let start = Instant::now();
        let line = serve_connection(&mut stream, &shared);
        shared.open.fetch_sub(1, Ordering::SeqCst);
        if let (true, Some((what, status))) = (shared.options.log, line) {
            eprintln!("{what} {status} {:.2} s", start.elapsed().as_secs_f64());
        }
    });
}

/// Reads, routes and answers one request; returns what to log.
fn serve_connection(stream: &mut TcpStream, shared: &Shared) -> Option<(String, u16)> {
    let limits = http::ReadLimits {
        max_body: shared.options.max_body,
        idle: shared.options.idle_timeout,
        total: shared.options.request_timeout,
    };
    let (what, (status, body)) = match http::read_request(stream, &limits) {
        Ok(req) => {
            let what = format!("{} {}", req.method, req.path);
            (what, route(&req, shared))
        }
        Err(e) => {
            let (status, message) = e.response()?;
            ("-".into(), (status, api::error_body(status, &message)))
        }
    };
    http::write_response(stream, status, &[], &body.to_string());
    Some((what, status))
}

fn route(req: &http::Request, shared: &Shared) -> Answer {
    let reject = |Reject(s, m): Reject| (s, api::error_body(s, &m));
    if (req.method.as_str(), req.path.as_str()) == ("GET", "/health") {
        return (200, json!({"status": "ok"}));
    }
    if let Err(r) = authorize(req, &shared.options) {
        return reject(r);
    }
    let job = match (req.method.as_str(), req.path.as_str()) {
        ("GET", "/v1/models") => {
            return (
                200,
                json!({"object": "list", "data": [{"id": shared.name, "object": "model", "owned_by": "cocotamp"}]}),
            )
        }
        ("POST", "/v1/chat/completions") => body_json(req)
            .and_then(|v| api::chat_request(&v))
            .map(Job::Chat),
        ("POST", "/v1/embeddings") => body_json(req)
            .and_then(|v| api::embedding_inputs(&v))
            .map(Job::Embed),
        (_, "/v1/models" | "/v1/chat/completions" | "/v1/embeddings" | "/health") => Err(Reject(
            405,
            format!("{} is not allowed on {}", req.method, req.path),
        )),
        _ => Err(Reject(404, format!("no route {}", req.path))),
    };
    match job {
        Ok(job) => ask(job, shared).unwrap_or_else(reject),
        Err(r) => reject(r),
    }
}

fn authorize(req: &http::Request, options: &ServerOptions) -> Result<(), Reject> {
    let Some(key) = &options.api_key else {
        return Ok(());
    };
    let given = req
        .header("authorization")
        .and_then(|h| h.strip_prefix("Bearer "))
        .unwrap_or("");
    let same = given.len() == key.len()
        && given
            .bytes()
            .zip(key.bytes())
            .fold(0u8, |acc, (a, b)| acc | (a ^ b))
            == 0;
    if same {
        Ok(())
    } else {
        Err(Reject(
            401,
            "a missing or wrong API key (Authorization: Bearer KEY)".into(),
        ))
    }
}

fn body_json(req: &http::Request) -> Result<Value, Reject> {
    serde_json::from_slice(&req.body).map_err(|e| Reject(400, format!("the body is not JSON: {e}")))
}

/// Queues a job for the model and waits for its answer.
fn ask(job: Job, shared: &Shared) -> Result<Answer, Reject> {
    let (tx, rx) = mpsc::channel();
    match shared.jobs.try_send((job, tx)) {
        Ok(()) => {}
        Err(TrySendError::Full(_)) => {
            return Err(Reject(
                503,
                format!(
                    "busy: {} requests are waiting for the model; retry later",
                    shared.options.queue
                ),
            ))
        }
        Err(TrySendError::Disconnected(_)) => {
            return Err(Reject(503, "the server is stopping".into()))
        }
    }
    rx.recv()
        .map_err(|_| Reject(500, "the model thread stopped".into()))
}

/// The model thread: answers jobs one at a time until every sender is gone.
fn work(
    rx: Receiver<(Job, mpsc::Sender<Answer>)>,
    mut model: Box<dyn ServedModel>,
    mut embedder: Option<Box<dyn Embedder + Send>>,
    max_prompt: usize,
) {
    for (job, reply) in rx {
        let outcome = catch_unwind(AssertUnwindSafe(|| match &job {
            Job::Chat(r) => chat(model.as_mut(), r, max_prompt),
            Job::Embed(texts) => embed(&mut embedder, texts),
        }));
        let answer = match outcome {
            Ok(Ok(v)) => (200, v),
            Ok(Err(Reject(s, m))) => (s, api::error_body(s, &m)),
            Err(_) => {
                model.reset();
                (
                    500,
                    api::error_body(
                        500,
                        "internal error: the model failed on this request and was reset",
                    ),
                )
            }
        };
        let _ = reply.send(answer);
    }
}

/// A model error as a short 500 (the whole error goes to stderr, never to the client).
fn internal(e: LlmError) -> Reject {
    eprintln!("cocotamp llm serve: {e}");
    let first = e.to_string();
    let first: String = first
        .lines()
        .next()
        .unwrap_or("")
        .chars()
        .take(200)
        .collect();
    Reject(500, format!("internal error: {first}"))
}

fn chat(model: &mut dyn ServedModel, r: &ChatRequest, max_prompt: usize) -> Result<Value, Reject> {
    let prompt = model.prompt_ids(&r.chat).map_err(internal)?.len();
    let context = model.context();
    if prompt > max_prompt {
        return Err(Reject(
            400,
            format!("the prompt is {prompt} tokens; this server takes at most {max_prompt} (--max-prompt-tokens)"),
        ));
    }
    if prompt + r.generation.max_tokens > context {
        return Err(Reject(
            400,
            format!(
                "the prompt's {prompt} tokens and max_tokens {} exceed the model's context of {context}",
                r.generation.max_tokens
            ),
        ));
    }
    let mut logprobs = Value::Null;
    let mut first = None;
    if r.logprobs {
        let mut lp = model.distribution(&r.chat).map_err(internal)?;
        api::apply_bias(&mut lp, &r.logit_bias)?;
        let mut order: Vec<usize> = (0..lp.len()).collect();
        order.sort_by(|&a, &b| lp[b].total_cmp(&lp[a]));
        let entry =
            |i: usize| json!({"token": model.token_text(i as u32), "logprob": api::logprob(lp[i])});
        let tops: Vec<Value> = order
            .iter()
            .take(r.top_logprobs)
            .map(|&i| entry(i))
            .collect();
        let best = order[0];
        logprobs = json!({"content": [{
            "token": model.token_text(best as u32),
            "logprob": api::logprob(lp[best]),
            "top_logprobs": tops,
        }]});
        if r.generation.max_tokens == 1 && r.generation.temperature == 0.0 {
            first = Some(Completion {
                text: model.token_text(best as u32),
                tokens: 1,
                stopped: false,
            });
        }
    }
    let done = match first {
        Some(c) => c,
        None => model.complete(&r.chat, &r.generation).map_err(internal)?,
    };
    Ok(json!({
        "id": "cocotamp-chat",
        "object": "chat.completion",
        "model": model.name(),
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": done.text},
            "logprobs": logprobs,
            "finish_reason": if done.stopped { "stop" } else { "length" },
        }],
        "usage": {
            "prompt_tokens": prompt,
            "completion_tokens": done.tokens,
            "total_tokens": prompt + done.tokens,
        },
    }))
}

fn embed(
    embedder: &mut Option<Box<dyn Embedder + Send>>,
    texts: &[String],
) -> Result<Value, Reject> {
    let Some(e) = embedder.as_mut() else {
        return Err(Reject(
            404,
            "this server has no embedding model (it was started with --no-embedder)".into(),
        ));
    };
    let vs = e.embed(texts).map_err(internal)?;
    let data: Vec<Value> = vs
        .iter()
        .enumerate()
        .map(|(i, v)| json!({"object": "embedding", "index": i, "embedding": v}))
        .collect();
    Ok(json!({"object": "list", "data": data, "model": e.model_id()}))
}

impl ServedModel for EmbeddedModel {
    fn name(&self) -> String {
        EmbeddedModel::name(self).to_string()
    }
    fn context(&self) -> usize {
        EmbeddedModel::context(self)
    }
    fn prompt_ids(&self, chat: &Chat) -> Result<Vec<u32>, LlmError> {
        self.chat_ids(chat)
    }
    fn distribution(&mut self, chat: &Chat) -> Result<Vec<f32>, LlmError> {
        self.next_token_distribution(chat)
    }
    fn token_text(&self, id: u32) -> String {
        EmbeddedModel::token_text(self, id)
    }
    fn complete(&mut self, chat: &Chat, generation: &Generation) -> Result<Completion, LlmError> {
        EmbeddedModel::complete(self, chat, generation)
    }
    fn reset(&mut self) {
        self.clear_cache();
    }
}

#[cfg(test)]
mod tests;
