//! `cocotamp llm`: priors, descriptions and the toggler from a language model, its
//! evaluation on Housekeep questions, and an OpenAI-compatible server.

use crate::exit;
use anyhow::Result;
use clap::{Args, Subcommand};
use llm::cache::AnswerCache;
use llm::prior::{PriorMethod, PriorParams};
use llm::{Embedder, LanguageModel};
use std::io::Write;
use std::path::PathBuf;
use world::Housekeep;

pub use cocotamp::{DEFAULT_GGUF, MINILM_DIR, SMALL_GGUF};

/// Which model answers, and through which cache.
#[derive(Args, Clone, Debug)]
pub struct BackendArgs {
    /// A GGUF file to run in-process (default: qwen2.5-coder-1.5b-instruct-q4_k_m.gguf in the models folder, `cocotamp llm where`;
    /// also spelled --llm).
    #[arg(long, visible_alias = "llm", conflicts_with = "server")]
    pub model: Option<PathBuf>,
    /// An OpenAI-compatible server's base URL, e.g. https://api.openai.com/v1 (env OPENAI_BASE_URL).
    #[arg(long, env = "OPENAI_BASE_URL")]
    pub server: Option<String>,
    /// The model name sent to the server.
    #[arg(long, default_value = "gpt-4o")]
    pub server_model: String,
    /// The embedding model name sent to the server.
    #[arg(long, default_value = "text-embedding-3-small")]
    pub server_embedding_model: String,
    /// Do not send the answer's beginning as a final assistant message (for APIs that
    /// do not continue one).
    #[arg(long)]
    pub no_prefill: bool,
    /// Request timeout, seconds.
    #[arg(long, default_value_t = 60)]
    pub timeout: u64,
    /// CPU threads of the embedded model.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// The answer cache (default: answers.sqlite in the models folder, which `cocotamp llm where` shows; env COCOTAMP_CACHE).
    #[arg(long, env = "COCOTAMP_CACHE")]
    pub cache: Option<PathBuf>,
    /// Only replay cached answers.
    #[arg(long)]
    pub offline: bool,
}

impl BackendArgs {
    /// The backend these flags name.
    pub fn spec(&self) -> cocotamp::BackendSpec {
        cocotamp::BackendSpec {
            model: self.model.clone(),
            server: self.server.clone(),
            server_model: self.server_model.clone(),
            server_embedding_model: self.server_embedding_model.clone(),
            no_prefill: self.no_prefill,
            timeout: self.timeout,
            threads: self.threads,
            cache: self.cache.clone(),
            offline: self.offline,
        }
    }

    /// The backend in one line, for study records.
    pub fn describe(&self) -> String {
        self.spec().describe()
    }

    /// The language model, behind the cache.
    pub fn language_model(&self) -> Result<Box<dyn LanguageModel + Send>> {
        Ok(self.spec().language_model()?)
    }

    /// The embedder, behind the cache.
    pub fn embedder(&self) -> Result<Box<dyn Embedder + Send>> {
        Ok(self.spec().embedder()?)
    }

    /// The prior method `m` stands for ([`cocotamp::BackendSpec::resolve`]).
    pub fn resolve(&self, m: Method) -> PriorMethod {
        self.spec().resolve(match m {
            Method::Auto => cocotamp::PriorReading::Auto,
            Method::Mcqa => cocotamp::PriorReading::Mcqa,
            Method::Cloze => cocotamp::PriorReading::Cloze,
        })
    }
}

/// How to read a prior.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// MCQA for servers and embedded models of 500 MB or more, cloze for smaller ones.
    Auto,
    /// Letter MCQA (the CoCo-TAMP paper's appendix B).
    Mcqa,
    /// Option likelihood in a cloze sentence.
    Cloze,
}

/// Arguments of `cocotamp llm`.
#[derive(Args)]
pub struct LlmArgs {
    #[command(subcommand)]
    command: LlmCommand,
}

#[derive(Subcommand)]
enum LlmCommand {
    /// A prior over a room's surfaces (with --room) or over rooms.
    Mcqa(McqaArgs),
    /// Raw and debiased MCQA accuracy, cloze accuracy and letter bias on Housekeep questions.
    Eval(EvalArgs),
    /// The three-sentence description of an object class (the CoCo-TAMP paper's appendix E).
    Describe(ObjectArgs),
    /// Whether a class is spread throughout a house: p(True) (the CoCo-TAMP paper's appendix G).
    Toggler(ObjectArgs),
    /// Cosine similarity of two classes' description embeddings.
    Similarity(PairArgs),
    /// Serve the embedded model with an OpenAI-compatible API.
    Serve(ServeArgs),
    /// Precompute priors, descriptions, similarities and toggler answers for a
    /// vocabulary into a JSON table (resumable: answers go through the cache).
    Precompute(PrecomputeArgs),
    /// Add the answers of other caches (a cluster's per-task copies) to the answer cache.
    MergeCaches(MergeCachesArgs),
    /// Write the cache's answers without their prompts (key hash → answer; no
    /// embeddings, which the shipped embedder recomputes), to commit beside a study.
    ExportAnswers(ExportArgs),
    /// Add an export's answers to the answer cache (`experiment --offline` does it
    /// for the `answers.tsv` beside its study file and in its folder).
    ImportAnswers(ImportArgs),
    /// Where the models and the answer cache are, by which rule, and which models are
    /// installed.
    Where,
}

/// Arguments of `cocotamp llm export-answers`.
#[derive(Args)]
struct ExportArgs {
    /// Where to write the export (written whole, then renamed; `-`: standard output).
    #[arg(short, long)]
    output: PathBuf,
    /// The cache to export (default: answers.sqlite in the models folder, which `cocotamp llm where` shows; env COCOTAMP_CACHE).
    #[arg(long, env = "COCOTAMP_CACHE")]
    cache: Option<PathBuf>,
}

/// Arguments of `cocotamp llm import-answers`.
#[derive(Args)]
struct ImportArgs {
    /// Exports to import.
    #[arg(required = true)]
    from: Vec<PathBuf>,
    /// The cache they go into (default: answers.sqlite in the models folder, which `cocotamp llm where` shows; env COCOTAMP_CACHE).
    #[arg(long, env = "COCOTAMP_CACHE")]
    cache: Option<PathBuf>,
}

/// Arguments of `cocotamp llm merge-caches`.
#[derive(Args)]
struct MergeCachesArgs {
    /// The caches to take answers from.
    #[arg(required = true)]
    from: Vec<PathBuf>,
    /// The cache they go into (default: answers.sqlite in the models folder, which `cocotamp llm where` shows; env COCOTAMP_CACHE).
    #[arg(long, env = "COCOTAMP_CACHE")]
    cache: Option<PathBuf>,
}

/// Arguments of `cocotamp llm precompute`.
#[derive(Args)]
struct PrecomputeArgs {
    /// Output table (JSON), written atomically.
    #[arg(short, long)]
    output: PathBuf,
    /// Object classes (comma-separated); default: every Housekeep object.
    #[arg(long, value_delimiter = ',')]
    objects: Vec<String>,
    /// Room types (comma-separated); default: every Housekeep room.
    #[arg(long, value_delimiter = ',')]
    rooms: Vec<String>,
    #[command(flatten)]
    prior: PriorArgs,
    #[command(flatten)]
    backend: BackendArgs,
}

/// How a prior is read (`llm mcqa`, `llm precompute`).
#[derive(Args)]
struct PriorArgs {
    /// How to read the prior.
    #[arg(long, value_enum, default_value = "auto")]
    method: Method,
    /// Cyclic rotations averaged, spread evenly over the options (0 = all; each is
    /// one query).
    #[arg(long, default_value_t = 4)]
    rotations: usize,
}

impl PriorArgs {
    fn params(&self, backend: &BackendArgs) -> PriorParams {
        PriorParams {
            method: backend.resolve(self.method),
            rotations: self.rotations,
            ..PriorParams::default()
        }
    }
}

/// Arguments of `cocotamp llm mcqa`.
#[derive(Args)]
struct McqaArgs {
    /// Object class, e.g. toaster.
    #[arg(long)]
    object: String,
    /// Room type: ask over its surfaces; without it, ask over rooms.
    #[arg(long)]
    room: Option<String>,
    /// Options (comma-separated); default: the room's Housekeep receptacles, or every
    /// Housekeep room type.
    #[arg(long, value_delimiter = ',')]
    options: Vec<String>,
    #[command(flatten)]
    prior: PriorArgs,
    #[command(flatten)]
    backend: BackendArgs,
}

/// Arguments of `cocotamp llm eval`.
#[derive(Args)]
struct EvalArgs {
    /// Questions of each kind (surfaces, rooms).
    #[arg(long, default_value_t = 15)]
    questions: usize,
    /// Seed of the question set.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Rotations for debiasing (0 = all four).
    #[arg(long, default_value_t = 0)]
    rotations: usize,
    /// Evaluate these GGUF files; default: every installed one.
    #[arg(long = "gguf")]
    ggufs: Vec<PathBuf>,
    /// Skip cloze scoring.
    #[arg(long)]
    no_cloze: bool,
    #[command(flatten)]
    backend: BackendArgs,
}

#[derive(Args)]
struct ObjectArgs {
    /// Object class.
    object: String,
    #[command(flatten)]
    backend: BackendArgs,
}

#[derive(Args)]
struct PairArgs {
    /// First class.
    a: String,
    /// Second class.
    b: String,
    #[command(flatten)]
    backend: BackendArgs,
}

#[derive(Args)]
struct ServeArgs {
    /// Address to listen on (an address beyond loopback without --api-key is warned of).
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: String,
    /// A GGUF file to serve (default: qwen2.5-coder-1.5b-instruct-q4_k_m.gguf in the models folder, `cocotamp llm where`).
    #[arg(long, visible_alias = "llm")]
    model: Option<PathBuf>,
    /// CPU threads of the model.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Do not load the embedding model.
    #[arg(long)]
    no_embedder: bool,
    /// Require `Authorization: Bearer KEY` on every route but /health (env COCOTAMP_API_KEY).
    #[arg(long, env = "COCOTAMP_API_KEY", hide_env_values = true)]
    api_key: Option<String>,
    /// The most prompt tokens a request may send (memory grows with their square).
    #[arg(long, default_value_t = 4096, value_parser = positive)]
    max_prompt_tokens: usize,
    /// The most bytes a request body may have.
    #[arg(long, default_value_t = 1 << 20, value_parser = positive)]
    max_body_bytes: usize,
    /// Requests waiting for the model beyond this many are answered 503.
    #[arg(long, default_value_t = 16, value_parser = positive)]
    queue: usize,
}

/// Runs `cocotamp llm`.
pub fn run(args: LlmArgs) -> Result<u8> {
    match args.command {
        LlmCommand::Mcqa(a) => mcqa(a),
        LlmCommand::Eval(a) => eval(a),
        LlmCommand::Describe(a) => {
            let mut m = a.backend.language_model()?;
            println!("{}", describe(m.as_mut(), &a.object)?);
            Ok(exit::OK)
        }
        LlmCommand::Toggler(a) => {
            let mut m = a.backend.language_model()?;
            let p = llm::prior::spread_probability(m.as_mut(), &a.object)?;
            println!(
                "p(True: {} is spread throughout a house) = {p:.3}",
                a.object
            );
            Ok(exit::OK)
        }
        LlmCommand::Similarity(a) => similarity(a),
        LlmCommand::Where => {
            where_are_models();
            Ok(exit::OK)
        }
        LlmCommand::Serve(a) => serve(a),
        LlmCommand::Precompute(a) => precompute(a),
        LlmCommand::MergeCaches(a) => merge_caches(a),
        LlmCommand::ExportAnswers(a) => export_answers(a),
        LlmCommand::ImportAnswers(a) => {
            let cache = a
                .cache
                .unwrap_or_else(|| llm::models_dir().join("answers.sqlite"));
            for f in &a.from {
                import_answers(&cache, f)?;
            }
            Ok(exit::OK)
        }
    }
}

fn export_answers(a: ExportArgs) -> Result<u8> {
    let path = a
        .cache
        .unwrap_or_else(|| llm::models_dir().join("answers.sqlite"));
    let cache = AnswerCache::open(&path)?;
    let mut text = Vec::new();
    let n = cache.export(&mut text, &["embed"])?;
    crate::output::write(&a.output, &text)?;
    crate::note!(
        "{}: {n} answer(s) from {}",
        a.output.display(),
        path.display()
    );
    Ok(exit::OK)
}

/// Adds the answers exported in `from` to the cache at `cache`, saying how many.
pub fn import_answers(cache: &std::path::Path, from: &std::path::Path) -> Result<()> {
    let text = crate::output::read(from)?;
    let seen = AnswerCache::open(cache)?.import(&text, &from.display().to_string())?;
    crate::note!(
        "{}: {} answer(s) added to {}, {} known already{}",
        from.display(),
        seen.added,
        cache.display(),
        seen.known,
        if seen.differing > 0 {
            format!(" ({} answered differently there; kept)", seen.differing)
        } else {
            String::new()
        }
    );
    Ok(())
}

fn merge_caches(a: MergeCachesArgs) -> Result<u8> {
    let path = a
        .cache
        .unwrap_or_else(|| llm::models_dir().join("answers.sqlite"));
    let cache = AnswerCache::open(&path)?;
    for from in &a.from {
        let seen = cache.absorb(from)?;
        crate::note!(
            "{}: {} answer(s) added, {} known already",
            from.display(),
            seen.added,
            seen.known
        );
        if seen.differing > 0 {
            eprintln!(
                "warning: {} of them answered differently there (kept as in {}): the two caches' models or versions differ",
                seen.differing,
                path.display()
            );
        }
    }
    crate::note!("{}: {} answer(s)", path.display(), cache.len()?);
    Ok(exit::OK)
}

/// The description of a class (greedy, 96 tokens).
pub fn describe(m: &mut dyn LanguageModel, object: &str) -> Result<String> {
    Ok(cocotamp::describe(m, object)?)
}

fn mcqa(a: McqaArgs) -> Result<u8> {
    let h = Housekeep::embedded();
    let options = cocotamp::prior_options(&h, a.room.as_deref(), &a.options)?;
    let params = a.prior.params(&a.backend);
    crate::note!(
        "asking {} about {} ({} options, each rotation of them)",
        a.backend.describe(),
        a.object,
        options.len()
    );
    let mut m = crate::say::watched_model(|| a.backend.language_model())?;
    let prior = match &a.room {
        Some(room) => llm::prior::surface_prior(&mut m, &a.object, room, &options, &params)?,
        None => llm::prior::room_prior(&mut m, &a.object, &options, &params)?,
    };
    drop(m);
    let place = a
        .room
        .as_deref()
        .map_or("a house".to_string(), |r| format!("the {r}"));
    println!(
        "p(location | {} in {place}) by {:?}, {} rotation(s), floor {}:",
        a.object,
        params.method,
        prior.argmax_positions.len(),
        params.floor
    );
    let mut order: Vec<usize> = (0..options.len()).collect();
    order.sort_by(|&x, &y| prior.probs[y].total_cmp(&prior.probs[x]));
    for i in order {
        println!(
            "  {:18} {:.3}  {}   (one pass {:.3})",
            options[i],
            prior.probs[i],
            bar(prior.probs[i]),
            prior.raw[i]
        );
    }
    Ok(exit::OK)
}

fn bar(p: f64) -> String {
    "#".repeat((p * 40.0).round() as usize)
}

fn eval(a: EvalArgs) -> Result<u8> {
    let h = Housekeep::embedded();
    let (surfaces, rooms) = cocotamp::eval_questions(&h, a.questions, a.seed);
    let backends = a.backend.spec().eval_targets(&a.ggufs)?;
    println!(
        "{} surface and {} room questions (seed {}), 4 options each; chance 25 %",
        surfaces.len(),
        rooms.len(),
        a.seed
    );
    for (name, backend) in backends {
        let mut m = backend.language_model()?;
        let cloze = !a.no_cloze && !backend.is_http();
        for (kind, qs) in [("surfaces", &surfaces), ("rooms", &rooms)] {
            let mut progress = |i: usize| {
                crate::note_inline!("\r{name} {kind}: {i}/{}", qs.len());
                let _ = std::io::stderr().flush();
            };
            let r = llm::eval::evaluate(m.as_mut(), qs, a.rotations, cloze, &mut progress)?;
            crate::note!();
            println!("{name:40} {kind:8}  {r}");
        }
    }
    Ok(exit::OK)
}

fn similarity(a: PairArgs) -> Result<u8> {
    let mut m = a.backend.language_model()?;
    let (da, db) = (describe(m.as_mut(), &a.a)?, describe(m.as_mut(), &a.b)?);
    let mut e = a.backend.embedder()?;
    let v = e.embed(&[da.clone(), db.clone()])?;
    println!("{}: {da}\n{}: {db}", a.a, a.b);
    println!(
        "cosine similarity of the descriptions: {:.3}",
        llm::cosine(&v[0], &v[1])
    );
    Ok(exit::OK)
}

/// A count of at least 1.
fn positive(s: &str) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| format!("`{s}`: a whole number of at least 1"))
}

fn where_are_models() {
    let (dir, why) = llm::models_location();
    println!("models: {} ({why})", dir.display());
    let cache = std::env::var_os("COCOTAMP_CACHE").map_or_else(
        || (dir.join("answers.sqlite"), "in the models folder"),
        |c| (PathBuf::from(c), "from $COCOTAMP_CACHE"),
    );
    println!("answer cache: {} ({})", cache.0.display(), cache.1);
    for (what, name) in [
        ("default model", DEFAULT_GGUF),
        ("small model", SMALL_GGUF),
        ("embedder", MINILM_DIR),
    ] {
        let p = dir.join(name);
        let state = if p.exists() {
            "installed"
        } else {
            "missing: scripts/fetch-models"
        };
        println!("{what}: {} ({state})", p.display());
    }
}

fn serve(a: ServeArgs) -> Result<u8> {
    let spec = cocotamp::BackendSpec {
        model: a.model.clone(),
        threads: a.threads,
        ..cocotamp::BackendSpec::default()
    };
    let options = llm::server::ServerOptions {
        api_key: a.api_key.clone().filter(|k| !k.is_empty()),
        max_body: a.max_body_bytes,
        max_prompt_tokens: a.max_prompt_tokens,
        queue: a.queue,
        // A line per request, unless the global -q.
        log: !crate::say::quiet(),
        ..llm::server::ServerOptions::default()
    };
    let keyed = options.api_key.is_some();
    let server = spec.serve(&a.addr, !a.no_embedder, options)?;
    if server.is_public() && !keyed {
        eprintln!(
            "warning: serving on {} without --api-key: anyone who can reach this address can use the model",
            server.addr()
        );
    }
    println!(
        "serving {} at http://{}/v1 (Ctrl-C stops)",
        spec.gguf().display(),
        server.addr()
    );
    server.run(llm::server::Server::stop_handle());
    Ok(exit::OK)
}

/// Progress of a long loop on standard error, with the time left at the rate so far:
/// redrawn in place on a terminal; elsewhere (a log) a plain line at every tenth.
fn progress(what: &str, done: usize, total: usize, started: std::time::Instant) {
    use std::io::IsTerminal;
    let secs = started.elapsed().as_secs_f64();
    let left = (secs / done.max(1) as f64 * total.saturating_sub(done) as f64).round() as u64;
    let eta = format!("about {} min {:02} s left", left / 60, left % 60);
    if !std::io::stderr().is_terminal() {
        let tenth = |k: usize| (k * 10).checked_div(total).unwrap_or(10);
        if done == total || (done > 0 && tenth(done) > tenth(done - 1)) {
            crate::note!("{done}/{total} {what}, {eta}");
        }
        return;
    }
    let width = 30;
    let filled = (done * width).checked_div(total).unwrap_or(width);
    crate::note_inline!(
        "\r[{}{}] {done}/{total} {what}, {eta}   ",
        "#".repeat(filled),
        " ".repeat(width - filled)
    );
    let _ = std::io::stderr().flush();
    if done == total {
        crate::note!();
    }
}

fn precompute(a: PrecomputeArgs) -> Result<u8> {
    let h = Housekeep::embedded();
    let objects: Vec<String> = if a.objects.is_empty() {
        h.objects().into_iter().map(String::from).collect()
    } else {
        a.objects.clone()
    };
    let rooms: Vec<String> = if a.rooms.is_empty() {
        h.rooms().map(String::from).collect()
    } else {
        a.rooms.clone()
    };
    let params = a.prior.params(&a.backend);
    let mut m = a.backend.language_model()?;
    let mut e = a.backend.embedder()?;
    // Each part's progress, timed from its first answer.
    let mut part = (String::new(), std::time::Instant::now());
    let mut shown = |what: &str, done: usize, total: usize| {
        if part.0 != what {
            part = (what.to_string(), std::time::Instant::now());
        }
        progress(what, done, total, part.1);
    };
    let table = cocotamp::precompute(
        m.as_mut(),
        e.as_mut(),
        &h,
        &objects,
        &rooms,
        &params,
        &mut shown,
    )?;
    crate::output::write(&a.output, serde_json::to_string_pretty(&table)?.as_bytes())?;
    println!(
        "wrote {} ({} objects, {} rooms)",
        a.output.display(),
        objects.len(),
        rooms.len()
    );
    Ok(exit::OK)
}
