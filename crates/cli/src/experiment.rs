//! `cocotamp experiment`, `cocotamp report` and `cocotamp merge`: the paper's study
//! (or one's own) over the experiments crate. Episodes run on worker threads; the
//! language model is asked once per household, ahead of its episodes, by one or more
//! advice workers (answers are cached).

use anyhow::{bail, Result};
use clap::Args;
use cocotamp::{run_study, BackendSpec, Workers};
use experiments::{Progress, ResultsDir, Shard, Study, StudyChanges};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

/// The study the arguments name: the study file's, the preset's or the paper's,
/// with the flags given.
fn study(args: &ExperimentArgs) -> Result<Study> {
    let s = match (&args.study, &args.preset) {
        (Some(path), _) => {
            let text = crate::output::read(path)?;
            Study::from_toml(&text, &path.display().to_string())?
        }
        (None, Some(p)) => Study::preset(p)?,
        (None, None) => Study::paper(),
    };
    let chosen = args.backend.model.is_some() || args.backend.server.is_some();
    let mut changes = StudyChanges {
        name: args.name.clone(),
        layouts: args.layouts.clone(),
        methods: args.methods.clone(),
        problems: args.problems,
        seed: args.seed,
        episode_seed: args.episode_seed,
        randomized: args.randomized,
        max_replans: args.max_replans,
        setup: args.setup.map(|s| s.name().to_string()),
        set: args.set.clone(),
        llm: chosen.then(|| args.backend.describe()),
    };
    if args.study.is_none() && args.preset.is_none() && changes.change_the_jobs() {
        changes.name.get_or_insert_with(|| "custom".into());
    }
    let s = changes.apply(s, &args.backend.describe())?;
    cocotamp::check_study(&s)?;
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
/// are added to the cache first ([`cocotamp::answer_files`]).
fn import_exports(args: &ExperimentArgs, out: &std::path::Path) -> Result<()> {
    for f in cocotamp::answer_files(args.study.as_deref(), out) {
        crate::llm::import_answers(&args.backend.spec().cache_path(), &f)?;
    }
    Ok(())
}

/// Fills in the study's co-location calibration where it needs one, saying so.
fn calibrated(study: &mut Study, backend: &BackendSpec) -> Result<()> {
    if !cocotamp::needs_calibration(study)? {
        return Ok(());
    }
    crate::note!("calibrating the co-location model for the embedder (descriptions are cached)");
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
    cocotamp::calibrate_study(study, backend, &mut progress)?;
    if let Some(c) = &study.colocation {
        crate::note!("  offset {} for {}", c.offset, c.embedder);
    }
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
