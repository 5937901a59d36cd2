//! Embedded backend benchmark: load time, one MCQA question (about 95 prompt tokens:
//! wall and CPU time, from an empty cache), the same question over its 4 rotations
//! (the later ones reuse the stem), generation tokens per second, MiniLM latency (one
//! sentence, a batch of 100), peak memory. `cargo bench -p llm --bench llm -- [GGUF] [THREADS]`
//! (default: models/qwen2.5-coder-1.5b-instruct-q4_k_m.gguf, 1 thread). Prints one
//! JSON line for scripts/bench-llm.

use llm::embedded::{EmbeddedModel, LoadOptions};
use llm::{Embedder, Generation, LanguageModel};
use std::time::Instant;

fn cpu_seconds() -> f64 {
    // utime + stime of this process, from /proc (clock ticks of 1/100 s).
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map(|(_, r)| r.split_whitespace().collect())
        .unwrap_or_default();
    let tick = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (tick(11) + tick(12)) / 100.0
}

fn peak_rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let path = args
        .first()
        .map(Into::into)
        .unwrap_or_else(|| llm::models_dir().join("qwen2.5-coder-1.5b-instruct-q4_k_m.gguf"));
    let threads: usize = args.get(1).and_then(|t| t.parse().ok()).unwrap_or(1);
    let t = Instant::now();
    let mut m = EmbeddedModel::load(&path, &LoadOptions { threads }).expect("model loads");
    let load = t.elapsed().as_secs_f64();
    let surfaces: Vec<String> = ["counter", "sink", "bottom cabinet", "table"]
        .map(String::from)
        .to_vec();
    let chat = llm::prompts::surface_question("toaster", "kitchen", &surfaces);
    let prompt_ids = m.chat_ids(&chat).expect("prompt");
    let gen_prompt_ids = m
        .chat_ids(&llm::prompts::description("toaster"))
        .expect("prompt");
    let (wall, cpu) = mcqa_from_scratch(&mut m, &chat);
    let (rotated, rotation_ids) = rotations(&mut m, &surfaces);
    let (lgbu, lgbu_ids) = lgbu_update(&mut m);
    let (gen_tokens, gen_s) = generation(&mut m);
    println!(
        "{}",
        serde_json::json!({
            "backend": "candle", "model": path.display().to_string(), "threads": threads,
            "load_s": load, "prompt_tokens": prompt_ids.len(), "prompt_ids": prompt_ids, "gen_prompt_ids": gen_prompt_ids,
            "mcqa_wall_s": wall, "mcqa_cpu_s": cpu, "mcqa_4_rotations_wall_s": rotated, "rotation_prompt_ids": rotation_ids,
            "lgbu_wall_s": lgbu, "lgbu_prompt_ids": lgbu_ids,
            "gen_tokens": gen_tokens, "gen_tokens_per_s": gen_tokens as f64 / gen_s,
            "embedding": minilm(), "peak_rss_mb": peak_rss_mb(),
        })
    );
}

/// One MCQA question from an empty cache, after a warm-up: the median wall and CPU
/// seconds of 5.
fn mcqa_from_scratch(m: &mut EmbeddedModel, chat: &llm::Chat) -> (f64, f64) {
    let letters: Vec<String> = ["A", "B", "C", "D"].map(String::from).to_vec();
    m.next_token_logprobs(chat, &letters).expect("query");
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..5 {
        // From scratch: the same prompt again would reuse all but its last tokens.
        m.clear_cache();
        let (t, c) = (Instant::now(), cpu_seconds());
        m.next_token_logprobs(chat, &letters).expect("query");
        wall.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[2], cpu[2])
}

/// A debiased prior: the question over all four rotations of its options, the later
/// ones starting from the stem the first one left in the cache. Its seconds, and
/// each rotation's prompt.
fn rotations(m: &mut EmbeddedModel, surfaces: &[String]) -> (f64, Vec<Vec<u32>>) {
    m.clear_cache();
    let t = Instant::now();
    let params = llm::prior::PriorParams::default();
    llm::prior::surface_prior(m, "toaster", "kitchen", surfaces, &params).expect("prior");
    let rotated = t.elapsed().as_secs_f64();
    let ids = (0..surfaces.len())
        .map(|r| {
            let shown: Vec<String> = (0..surfaces.len())
                .map(|k| surfaces[(k + r) % surfaces.len()].clone())
                .collect();
            let chat = llm::prompts::surface_question("toaster", "kitchen", &shown);
            m.chat_ids(&chat).expect("prompt")
        })
        .collect();
    (rotated, ids)
}

/// One appendix-J belief update (what LGBU asks after every look that finds
/// nothing), from scratch: the median seconds of 3, and its prompt.
fn lgbu_update(m: &mut EmbeddedModel) -> (f64, Vec<u32>) {
    let rooms: Vec<(String, f64)> = ["kitchen", "bathroom", "bedroom", "living_room"]
        .iter()
        .zip([0.4, 0.3, 0.2, 0.1])
        .map(|(r, p)| (r.to_string(), p))
        .collect();
    let update = llm::prompts::LgbuObservation {
        object: "toaster".into(),
        belief: rooms.clone(),
        location: "counter in the kitchen".into(),
        visibility: 0.85,
        found: false,
        co_detected: vec!["bread".into(), "kettle".into()],
        options: rooms.iter().map(|(r, _)| r.clone()).collect(),
    };
    let mut secs = Vec::new();
    for _ in 0..3 {
        m.clear_cache();
        let t = Instant::now();
        llm::prior::lgbu(m, &update, 0.01).expect("belief update");
        secs.push(t.elapsed().as_secs_f64());
    }
    secs.sort_by(f64::total_cmp);
    let ids = m.chat_ids(&llm::prompts::lgbu(&update)).expect("prompt");
    (secs[1], ids)
}

/// A description of up to 64 tokens: the tokens generated and the seconds taken.
fn generation(m: &mut EmbeddedModel) -> (usize, f64) {
    let g = Generation {
        max_tokens: 64,
        ..Generation::default()
    };
    let t = Instant::now();
    let text = m
        .generate(&llm::prompts::description("toaster"), &g)
        .expect("generate");
    let secs = t.elapsed().as_secs_f64();
    (m.encode(&text).map(|v| v.len()).unwrap_or(0), secs)
}

/// MiniLM's milliseconds for one sentence (the mean of 10) and for a batch of 100,
/// when it is installed.
fn minilm() -> serde_json::Value {
    let dir = llm::models_dir().join("all-MiniLM-L6-v2");
    if !dir.join("model.safetensors").exists() {
        return serde_json::Value::Null;
    }
    let mut e = llm::minilm::MiniLm::load(&dir).expect("minilm");
    let one = vec!["A toaster is used to toast bread.".to_string()];
    e.embed(&one).expect("embed");
    let t = Instant::now();
    for _ in 0..10 {
        e.embed(&one).expect("embed");
    }
    let single = t.elapsed().as_secs_f64() / 10.0;
    let batch: Vec<String> = (0..100)
        .map(|i| format!("Object number {i} is commonly used in a kitchen to prepare food."))
        .collect();
    let t = Instant::now();
    e.embed(&batch).expect("embed");
    serde_json::json!({"one_ms": single * 1e3, "batch100_ms": t.elapsed().as_secs_f64() * 1e3})
}
