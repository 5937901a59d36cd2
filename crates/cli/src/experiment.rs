//! `cocotamp experiment`, `cocotamp report` and `cocotamp merge`: the paper's study
//! (or one's own) over the experiments crate. Episodes run on worker threads; the
//! language model is asked once per household, by the first episode that needs it
//! (answers are cached).

use crate::llm::BackendArgs;
use crate::run::{
    advise, episode, parse_method, Advice, Line, Method, PriorSource, Settings, SharedModel,
};
use anyhow::{bail, Context, Result};
use clap::Args;
use experiments::{Job, Progress, ResultsDir, Shard, Study};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use world::{GenerationParams, Household, Housekeep, Layout, Placement};

/// Arguments of `cocotamp experiment`.
#[derive(Args)]
pub struct ExperimentArgs {
    /// A study file (TOML: name, layouts, methods, problems, seed, randomized,
    /// max_replans, llm); flags below override its keys.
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
    /// mcqa+co-model, lgbu, mcqa+lgbu; also oracle, oracle+co-model).
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Problems (households) per layout.
    #[arg(long)]
    problems: Option<u64>,
    /// Households are seeds BASE, BASE+1, …
    #[arg(long)]
    seed: Option<u64>,
    /// Place objects uniformly at random.
    #[arg(long)]
    randomized: bool,
    /// Replan cap per episode.
    #[arg(long)]
    max_replans: Option<usize>,
    /// Results folder (default: results/STUDY-NAME).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes in parallel (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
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
    backend: BackendArgs,
}

/// The methods of these names.
fn built(names: &[String]) -> Result<Vec<Method>> {
    names
        .iter()
        .map(|n| parse_method(n).map_err(anyhow::Error::msg))
        .collect()
}

fn study(args: &ExperimentArgs) -> Result<Study> {
    let mut s = match (&args.study, &args.preset) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Study::from_toml(&text, &path.display().to_string())?
        }
        (None, Some(p)) => Study::preset(p)?,
        (None, None) => Study::paper(),
    };
    let flags = args.layouts.is_some()
        || args.methods.is_some()
        || args.problems.is_some()
        || args.seed.is_some()
        || args.randomized;
    if args.study.is_none() && args.preset.is_none() && flags {
        s.name = "custom".into();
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
    s.randomized |= args.randomized;
    if let Some(r) = args.max_replans {
        s.max_replans = r;
    }
    s.llm = args.backend.describe();
    for l in &s.layouts {
        Layout::parse(l).map_err(anyhow::Error::msg)?;
    }
    built(&s.methods)?;
    Ok(s)
}

fn household(study: &Study, layout: &str, problem: u64) -> Result<Household> {
    let params = GenerationParams {
        placement: if study.randomized {
            Placement::Randomized
        } else {
            Placement::Commonsense
        },
        ..GenerationParams::new(Layout::parse(layout).map_err(anyhow::Error::msg)?, problem)
    };
    Ok(Household::generate(&Housekeep::embedded(), &params)?)
}

/// The language model's advice per household, asked the first time an episode of
/// that household needs it (one household at a time; answers are cached), so that
/// episodes are recorded as the study goes instead of after every household's
/// questions.
struct Advisor<'a> {
    study: &'a Study,
    /// The study's methods that need advice (a prior or co-location strengths).
    needy: Vec<Method>,
    backend: &'a BackendArgs,
    model: Option<&'a SharedModel>,
    embedder: Mutex<Option<Box<dyn llm::Embedder + Send>>>,
    memo: Mutex<BTreeMap<(String, u64), Arc<Advice>>>,
    /// The first failure to get advice; it stops the study.
    failure: Mutex<Option<anyhow::Error>>,
}

impl Advisor<'_> {
    /// The advice for `job`'s household, empty when its method needs none.
    fn get(&self, job: &Job) -> Result<Arc<Advice>> {
        let none = Arc::new(Advice::default());
        let Some(model) = self.model else {
            return Ok(none);
        };
        if !self.needy.iter().any(|m| m.name == job.method) {
            return Ok(none);
        }
        let key = (job.layout.clone(), job.problem);
        if let Some(a) = self.memo.lock().expect("not poisoned").get(&key) {
            return Ok(a.clone());
        }
        let mut model = model.lock().expect("not poisoned");
        // Another worker may have asked while this one waited for the model.
        if let Some(a) = self.memo.lock().expect("not poisoned").get(&key) {
            return Ok(a.clone());
        }
        let mut embedder = self.embedder.lock().expect("not poisoned");
        if embedder.is_none() {
            *embedder = Some(self.backend.embedder()?);
        }
        let h = household(self.study, &job.layout, job.problem)?;
        let needy: Vec<&Method> = self.needy.iter().collect();
        let embedder = embedder.as_mut().expect("made above");
        let a = advise(&h, &needy, self.backend, model.as_mut(), embedder.as_mut())
            .with_context(|| format!("asking about {} seed {}", job.layout, job.problem))?;
        let a = Arc::new(a);
        self.memo
            .lock()
            .expect("not poisoned")
            .insert(key, a.clone());
        Ok(a)
    }
}

/// Runs `cocotamp experiment`.
pub fn run(args: ExperimentArgs) -> Result<u8> {
    let study = study(&args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&study.name));
    let mut results = ResultsDir::open(&out, &study, args.resume)?;
    let shard = args.shard.unwrap_or(Shard::ALL);
    let done = results.done();
    let todo: Vec<Job> = shard
        .select(study.jobs())
        .into_iter()
        .filter(|j| !done.contains(j))
        .collect();
    eprintln!(
        "study `{}`: {} layout(s) × {} method(s) × {} problem(s) → {}{}",
        study.name,
        study.layouts.len(),
        study.methods.len(),
        study.problems,
        out.display(),
        if shard.count > 1 {
            format!(" (shard {}/{})", shard.index, shard.count)
        } else {
            String::new()
        }
    );
    let methods = built(&study.methods)?;
    let needs_llm = todo
        .iter()
        .any(|j| methods.iter().any(|m| m.name == j.method && m.needs_llm()));
    let model: Option<SharedModel> = if needs_llm {
        Some(std::sync::Mutex::new(args.backend.language_model()?))
    } else {
        None
    };
    let advisor = Advisor {
        study: &study,
        needy: methods
            .iter()
            .filter(|m| m.prior == PriorSource::Llm || m.colocation)
            .cloned()
            .collect(),
        backend: &args.backend,
        model: model.as_ref(),
        embedder: Mutex::new(None),
        memo: Mutex::new(BTreeMap::new()),
        failure: Mutex::new(None),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        eprintln!("\ninterrupted: finishing the episodes in flight (run again with --resume)");
        flag.store(true, Ordering::SeqCst);
    });
    let run_one = |job: &Job| -> Result<serde_json::Value, String> {
        let method = methods
            .iter()
            .find(|m| m.name == job.method)
            .expect("checked");
        let h = match household(&study, &job.layout, job.problem) {
            Ok(h) => h,
            Err(e) => {
                return Ok(
                    serde_json::json!({"result": {"success": false, "failure": e.to_string()}}),
                )
            }
        };
        let a = match advisor.get(job) {
            Ok(a) => a,
            Err(e) => {
                // Not an episode result: stop, and report the error once the workers end.
                let msg = format!("{e:#}");
                advisor
                    .failure
                    .lock()
                    .expect("not poisoned")
                    .get_or_insert(e);
                stop.store(true, Ordering::SeqCst);
                return Err(msg);
            }
        };
        let a = a.as_ref();
        let settings = Settings {
            seed: job.problem,
            max_replans: study.max_replans,
            snapshot_particles: 0,
        };
        let (params, r, _) = episode(&h, method, &settings, a, model.as_ref());
        let line = Line::new(&h, None, method, &params, a, &r);
        Ok(serde_json::to_value(&line).expect("records serialise"))
    };
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let ran = experiments::run(
        &mut results,
        shard,
        jobs,
        &run_one,
        &stop,
        &mut Progress::stderr(),
    );
    if let Some(e) = advisor.failure.lock().expect("not poisoned").take() {
        return Err(e);
    }
    let n = ran?;
    let total = results.done().len();
    eprintln!(
        "{n} episode(s) run; {total} of {} recorded in {}",
        study.jobs().len(),
        out.display()
    );
    if stop.load(Ordering::SeqCst) {
        return Ok(crate::exit::INTERRUPTED);
    }
    if args.report && total == study.jobs().len() {
        let (md, files) = experiments::report(std::slice::from_ref(&out), &out.join("report"))?;
        println!("{md}");
        eprintln!("report: {}", files.markdown.display());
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
    let (md, files) = experiments::report(&args.dirs, &out)?;
    println!("{md}");
    eprintln!(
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
    eprintln!("{} record(s) merged into {}", s.records, args.out.display());
    if !s.missing.is_empty() {
        let first: Vec<String> = s
            .missing
            .iter()
            .take(10)
            .map(|j| format!("{} {} {}", j.layout, j.problem, j.method))
            .collect();
        eprintln!(
            "{} job(s) missing (run their shards again with --resume): {}{}",
            s.missing.len(),
            first.join(", "),
            if s.missing.len() > 10 { ", …" } else { "" }
        );
        bail!("the merged study has gaps");
    }
    Ok(crate::exit::OK)
}
