//! `cocotamp experiment`, `cocotamp report` and `cocotamp merge`: the paper's study
//! (or one's own) over the experiments crate. Episodes run on worker threads; the
//! language model is asked once per household, ahead of its episodes, by one or more
//! advice workers (answers are cached).

use anyhow::{bail, Result};
use clap::Args;
use cocotamp::{base_params, methods_named, run_study, setup_of, BackendSpec, Workers};
use experiments::{Progress, ResultsDir, Shard, Study};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use world::Layout;

/// Arguments of `cocotamp experiment`.
#[derive(Args)]
pub struct ExperimentArgs {
    /// A study file (TOML: name, layouts, methods, problems, seed, randomized,
    /// max_replans, llm, and an [episode] table of episode parameters); flags below
    /// override its keys.
    #[arg(long, conflicts_with = "preset")]
    study: Option<PathBuf>,
    /// A preset: paper (6 layouts × the methods × 50 problems), randomized (figure 10),
    /// llm-comparison (figure 9: MCQA on 6/12; run once per --model).
    #[arg(long)]
    preset: Option<String>,
    /// Layouts, comma-separated (default: all six).
    #[arg(long, value_delimiter = ',')]
    layouts: Option<Vec<String>>,
    /// Methods, comma-separated (default: the paper's six: baseline, co-model, mcqa,
    /// mcqa+co-model, lgbu, mcqa+lgbu; also cloze, cloze+co-model, cloze+lgbu (the
    /// prior read by cloze) and oracle, oracle+co-model, oracle-posterior).
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Problems (households) per layout.
    #[arg(long)]
    problems: Option<u64>,
    /// Households are seeds BASE, BASE+1, …
    #[arg(long)]
    seed: Option<u64>,
    /// Added to each household's seed for its episodes' seed (default 0).
    #[arg(long)]
    episode_seed: Option<u64>,
    /// Place objects uniformly at random.
    #[arg(long)]
    randomized: bool,
    /// Replan cap per episode.
    #[arg(long)]
    max_replans: Option<usize>,
    /// The setup, instead of the study file's (`setup`; the paper preset: paper):
    /// realistic or paper (README, "Two setups").
    #[arg(long, value_parser = agent::Setup::parse)]
    setup: Option<agent::Setup>,
    /// Change an episode parameter for every episode, by its name in the records
    /// (repeatable; the study file's `[episode]` table), e.g.
    /// `--set belief.detect_cost_base=10`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// The study's name (its rows' label when reports combine folders; default: the
    /// study file's or preset's name, or `custom` for flags).
    #[arg(long)]
    name: Option<String>,
    /// Results folder (default: results/STUDY-NAME).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes in parallel (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Copies of the language model for the LGBU episodes, which ask as they go
    /// (default: one per job; loaded as they are needed, about 1.2 GB each for the
    /// embedded Qwen, on --threads threads). Fewer copies save memory; the episodes
    /// then wait for a free one. Answers do not depend on it.
    #[arg(long)]
    lgbu_copies: Option<usize>,
    /// Copies of the language model asking ahead for the households to come, each on
    /// --threads threads (the embedded Qwen takes about 1.2 GB per copy). Answers do
    /// not depend on it. On a 2-core machine two copies of one thread were 8 %
    /// faster than one copy of two (BENCHMARKS.md).
    #[arg(long, default_value_t = 1)]
    llm_workers: usize,
    /// Continue an interrupted study in --out, running only its missing episodes.
    #[arg(long)]
    resume: bool,
    /// Run only shard K of N (jobs i with i mod N = K), e.g. from a SLURM array.
    #[arg(long, value_parser = |s: &str| Shard::parse(s).map_err(|e| e.to_string()))]
    shard: Option<Shard>,
    /// Write the report into OUT/report when the study is complete.
    #[arg(long)]
    report: bool,
    #[command(flatten)]
    backend: crate::llm::BackendArgs,
}

fn study(args: &ExperimentArgs) -> Result<Study> {
    let mut s = match (&args.study, &args.preset) {
        (Some(path), _) => {
            let text = crate::output::read(path)?;
            Study::from_toml(&text, &path.display().to_string())?
        }
        (None, Some(p)) => Study::preset(p)?,
        (None, None) => Study::paper(),
    };
    let flags = args.layouts.is_some()
        || args.methods.is_some()
        || args.problems.is_some()
        || args.seed.is_some()
        || args.episode_seed.is_some()
        || args.randomized
        || args.setup.is_some()
        || !args.set.is_empty();
    if args.study.is_none() && args.preset.is_none() && flags {
        s.name = "custom".into();
    }
    if let Some(n) = &args.name {
        s.name = n.clone();
    }
    for a in &args.set {
        s.episode.set(a)?;
    }
    if let Some(l) = &args.layouts {
        s.layouts = l.clone();
    }
    if let Some(m) = &args.methods {
        s.methods = m.clone();
    }
    if let Some(n) = args.problems {
        s.problems = n;
    }
    if let Some(b) = args.seed {
        s.seed = b;
    }
    if let Some(e) = args.episode_seed {
        s.episode_seed = e;
    }
    s.randomized |= args.randomized;
    if let Some(r) = args.max_replans {
        s.max_replans = r;
    }
    if let Some(setup) = args.setup {
        s.setup = setup.name().into();
    }
    setup_of(&s)?;
    // The flags choose the model only when given; otherwise the study file's `llm`.
    if args.backend.model.is_some() || args.backend.server.is_some() || s.llm.is_empty() {
        s.llm = args.backend.describe();
    }
    for l in &s.layouts {
        Layout::parse(l).map_err(anyhow::Error::msg)?;
    }
    methods_named(&s.methods)?;
    Ok(s)
}

/// The study's first line: what it runs and where.
fn announce(study: &Study, out: &std::path::Path, shard: Shard) {
    let part = if shard.count > 1 {
        format!(" (shard {}/{})", shard.index, shard.count)
    } else {
        String::new()
    };
    crate::note!(
        "study `{}`: {} layout(s) × {} method(s) × {} problem(s) → {}{part}",
        study.name,
        study.layouts.len(),
        study.methods.len(),
        study.problems,
        out.display(),
    );
}

/// Runs `cocotamp experiment`.
pub fn run(args: ExperimentArgs) -> Result<u8> {
    let mut study = study(&args)?;
    // Overrides are checked before anything is written.
    base_params(setup_of(&study)?, &study.episode)?;
    let out = match &args.out {
        Some(o) => o.clone(),
        None => PathBuf::from("results").join(folder_name(&study.name)?),
    };
    let backend = args.backend.spec().with_llm(&study.llm);
    if backend.offline {
        import_exports(&args, &out)?;
    }
    calibrated(&mut study, &backend)?;
    let mut results = ResultsDir::open(&out, &study, args.resume)?;
    let shard = args.shard.unwrap_or(Shard::ALL);
    results.claim(shard)?;
    announce(&study, &out, shard);
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        eprintln!("\ninterrupted: finishing the episodes in flight (run again with --resume)");
        flag.store(true, Ordering::SeqCst);
    });
    let workers = Workers {
        jobs,
        advisors: args.llm_workers,
        lgbu_copies: args.lgbu_copies,
    };
    let mut progress = if crate::say::quiet() {
        Progress::quiet()
    } else {
        Progress::stderr()
    };
    let ran = run_study(&mut results, shard, &backend, workers, &stop, &mut progress)?;
    conclude(&args, &results, ran, stop.load(Ordering::SeqCst))
}

/// A study's name as the folder under `results/` that holds it: one plain path
/// component, so that no name writes elsewhere.
fn folder_name(name: &str) -> Result<&str> {
    let mut parts = std::path::Path::new(name).components();
    match (parts.next(), parts.next()) {
        (Some(std::path::Component::Normal(_)), None) => Ok(name),
        _ => bail!(
            "the study name `{name}` is not a plain folder name (it names the folder results/NAME); rename it or give --out"
        ),
    }
}

/// Offline, the answers exported beside the study file and in the results folder
/// (`answers.tsv`) are added to the cache first, so that a fresh clone replays a
/// committed study.
fn import_exports(args: &ExperimentArgs, out: &std::path::Path) -> Result<()> {
    let beside = args
        .study
        .as_ref()
        .and_then(|s| s.parent())
        .map(|d| d.join(ANSWERS));
    for f in beside.into_iter().chain([out.join(ANSWERS)]) {
        if f.is_file() {
            crate::llm::import_answers(&args.backend.spec().cache_path(), &f)?;
        }
    }
    Ok(())
}

/// The file name of a study's exported answers.
const ANSWERS: &str = "answers.tsv";

/// Fills in the study's co-location calibration for the embedder when a method
/// needs it and the study file gives none (descriptions are cached: quick again).
fn calibrated(study: &mut Study, backend: &BackendSpec) -> Result<()> {
    if study.colocation.is_some() || !methods_named(&study.methods)?.iter().any(|m| m.colocation) {
        return Ok(());
    }
    crate::note!("calibrating the co-location model for the embedder (descriptions are cached)");
    let mut model = backend.language_model()?;
    let mut embedder = backend.embedder()?;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut progress = |done: usize, of: usize| {
        if terminal {
            crate::note_inline!("\r  described {done}/{of} object types");
        }
        if done == of {
            crate::note!(
                "{}  described {of} object types",
                if terminal { "\r" } else { "" }
            );
        }
    };
    let c = cocotamp::calibrate(model.as_mut(), embedder.as_mut(), &mut progress)?;
    crate::note!("  offset {} for {}", c.offset, c.embedder);
    study.colocation = Some(c);
    Ok(())
}

/// Says how many episodes ran, and reports a complete study if asked to; the exit
/// code.
fn conclude(args: &ExperimentArgs, results: &ResultsDir, ran: usize, stopped: bool) -> Result<u8> {
    let total = results.done().len();
    let out = results.path();
    crate::note!(
        "{ran} episode(s) run; {total} of {} recorded in {}",
        results.study().jobs().len(),
        out.display()
    );
    if stopped {
        return Ok(crate::exit::INTERRUPTED);
    }
    if args.report && total == results.study().jobs().len() {
        let (md, files) = experiments::report(
            &[out.to_path_buf()],
            &out.join("report"),
            Some(&mut cocotamp::true_places()),
        )?;
        println!("{md}");
        crate::note!("report: {}", files.markdown.display());
    }
    Ok(crate::exit::OK)
}

/// Arguments of `cocotamp report`.
#[derive(Args)]
pub struct ReportArgs {
    /// Results folders (several: one row per method and folder, e.g. per model).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where the tables and plots go (default: the first folder's report/).
    #[arg(short, long)]
    out: Option<PathBuf>,
}

/// Runs `cocotamp report`.
pub fn report(args: ReportArgs) -> Result<u8> {
    let out = args.out.unwrap_or_else(|| args.dirs[0].join("report"));
    let (md, files) = experiments::report(&args.dirs, &out, Some(&mut cocotamp::true_places()))?;
    println!("{md}");
    crate::note!(
        "wrote {}, {} and {} plots",
        files.markdown.display(),
        files.csv.display(),
        files.plots.len()
    );
    Ok(crate::exit::OK)
}

/// Arguments of `cocotamp merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// The merged results folder (new).
    #[arg(short, long)]
    out: PathBuf,
    /// Shard folders of one study.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
}

/// Runs `cocotamp merge`.
pub fn merge(args: MergeArgs) -> Result<u8> {
    let s = experiments::merge(&args.out, &args.shards)?;
    crate::note!("{} record(s) merged into {}", s.records, args.out.display());
    if !s.missing.is_empty() {
        let first: Vec<String> = s
            .missing
            .iter()
            .take(10)
            .map(|j| format!("{} {} {}", j.layout, j.problem, j.method))
            .collect();
        crate::note!(
            "{} job(s) missing (run their shards again with --resume): {}{}",
            s.missing.len(),
            first.join(", "),
            if s.missing.len() > 10 { ", …" } else { "" }
        );
        bail!("the merged study has gaps");
    }
    Ok(crate::exit::OK)
}
