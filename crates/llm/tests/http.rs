//! The OpenAI-compatible client against real HTTP servers on loopback: the embedded
//! backend served by `llm::server` (when the models are installed), and small raw
//! servers that misbehave.

use llm::http::{HttpConfig, OpenAiClient};
use llm::{Chat, Embedder, Generation, LanguageModel, LlmError};
use std::io::{Read, Write};
use std::net::TcpListener;
use std::time::Duration;

fn quick(url: &str) -> HttpConfig {
    HttpConfig {
        retries: 2,
        backoff: Duration::from_millis(10),
        timeout: Duration::from_secs(20),
        ..HttpConfig::new(url, "test")
    }
}

/// Answers each connection with the next canned HTTP response.
fn canned(responses: Vec<String>) -> String {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", l.local_addr().unwrap());
    std::thread::spawn(move || {
        for r in responses {
            let (mut s, _) = l.accept().unwrap();
            let mut buf = [0u8; 65536];
            let _ = s.read(&mut buf);
            let _ = s.write_all(r.as_bytes());
        }
    });
    url
}

fn http(status: &str, body: &str) -> String {
    format!(
        "HTTP/1.1 {status}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
}

fn question() -> Chat {
    Chat::user("Which letter?").with_prefix("The answer is (")
}

fn letters() -> Vec<String> {
    vec!["A".into(), "B".into()]
}

#[test]
fn unreachable_server_is_an_error_naming_the_prompt() {
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut c = OpenAiClient::new(quick(&format!("http://127.0.0.1:{port}/v1")));
    match c.next_token_logprobs(&question(), &letters()) {
        Err(LlmError::Server {
            message, prompt_id, ..
        }) => {
            assert!(
                message.contains("cannot reach") && message.contains("3 attempts"),
                "{message}"
            );
            assert_eq!(prompt_id.len(), 16);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn garbage_and_answers_without_logprobs_are_errors() {
    let url = canned(vec![http("200 OK", "hello")]);
    let e = OpenAiClient::new(quick(&url)).next_token_logprobs(&question(), &letters());
    assert!(
        matches!(e, Err(LlmError::BadAnswer { ref message, .. }) if message.contains("not JSON")),
        "{e:?}"
    );
    let no_lp = r#"{"choices":[{"message":{"content":"A"}}]}"#;
    let url = canned(vec![http("200 OK", no_lp)]);
    let e = OpenAiClient::new(quick(&url)).next_token_logprobs(&question(), &letters());
    assert!(
        matches!(e, Err(LlmError::BadAnswer { ref message, .. }) if message.contains("top_logprobs")),
        "{e:?}"
    );
    let other = r#"{"choices":[{"logprobs":{"content":[{"top_logprobs":[{"token":"Z","logprob":-0.1}]}]}}]}"#;
    let url = canned(vec![http("200 OK", other)]);
    let e = OpenAiClient::new(quick(&url)).next_token_logprobs(&question(), &letters());
    assert!(
        matches!(e, Err(LlmError::BadAnswer { ref message, .. }) if message.contains("none of")),
        "{e:?}"
    );
    let url = canned(vec![http("401 Unauthorized", r#"{"error":"bad key"}"#)]);
    let e = OpenAiClient::new(quick(&url)).generate(&question(), &Generation::default());
    assert!(
        matches!(e, Err(LlmError::Server { ref message, .. }) if message.contains("401")),
        "{e:?}"
    );
}

#[test]
fn server_errors_are_retried_and_spellings_of_a_letter_add_up() {
    let ok = r#"{"choices":[{"logprobs":{"content":[{"top_logprobs":[
        {"token":"B","logprob":-0.5},{"token":" B","logprob":-2.0},{"token":"A","logprob":-1.5}]}]}}]}"#;
    let url = canned(vec![
        http("503 Busy", "{}"),
        http("429 Slow down", "{}"),
        http("200 OK", ok),
    ]);
    let lp = OpenAiClient::new(quick(&url))
        .next_token_logprobs(&question(), &letters())
        .unwrap();
    assert!((lp[0] + 1.5).abs() < 1e-12);
    let b = ((-0.5f64).exp() + (-2.0f64).exp()).ln();
    assert!((lp[1] - b).abs() < 1e-12);
}

#[test]
fn the_loopback_server_answers_as_the_embedded_model_does() {
    let dir = llm::models_dir();
    let gguf = dir.join("SmolLM2-135M-Instruct.Q4_1.gguf");
    let minilm = dir.join("all-MiniLM-L6-v2");
    if !gguf.exists() || !minilm.join("model.safetensors").exists() {
        eprintln!("skipping: models absent (scripts/fetch-models)");
        return;
    }
    let opts = llm::embedded::LoadOptions::default();
    let served = llm::embedded::EmbeddedModel::load(&gguf, &opts).unwrap();
    let mut direct = llm::embedded::EmbeddedModel::load(&gguf, &opts).unwrap();
    let embedder = llm::minilm::MiniLm::load(&minilm).unwrap();
    let mut direct_embedder = llm::minilm::MiniLm::load(&minilm).unwrap();
    let server =
        llm::server::Server::bind("127.0.0.1:0", served, Some(Box::new(embedder))).unwrap();
    let url = format!("http://{}/v1", server.addr());
    let stop = llm::server::Server::stop_handle();
    let handle = {
        let stop = stop.clone();
        std::thread::spawn(move || server.run(stop))
    };
    let mut client = OpenAiClient::new(quick(&url));
    let chat = Chat::user("Is a toaster found in a kitchen? Answer A for yes or B for no.")
        .with_prefix("The answer is (");
    let via_http = client.next_token_logprobs(&chat, &letters()).unwrap();
    let local = direct.next_token_logprobs(&chat, &letters()).unwrap();
    for (a, b) in via_http.iter().zip(&local) {
        assert!((a - b).abs() < 1e-4, "{via_http:?} vs {local:?}");
    }
    let g = Generation {
        max_tokens: 12,
        ..Generation::default()
    };
    assert_eq!(
        client.generate(&Chat::user("Name a fruit."), &g).unwrap(),
        direct.generate(&Chat::user("Name a fruit."), &g).unwrap()
    );
    let texts = vec!["a toaster".to_string(), "a bathtub".to_string()];
    let e1 = client.embed(&texts).unwrap();
    let e2 = direct_embedder.embed(&texts).unwrap();
    assert!(llm::cosine(&e1[1], &e2[1]) > 0.99999);
    stop.stop();
    handle.join().unwrap();
}
