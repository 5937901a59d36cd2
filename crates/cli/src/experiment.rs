//! `cocotamp experiment`, `cocotamp report` and `cocotamp merge`: the paper's study
//! (or one's own) over the experiments crate. Episodes run on worker threads; the
//! language model is asked once per household, ahead of its episodes, by one or more
//! advice workers (answers are cached).

use anyhow::{bail, Context, Result};
use clap::Args;
use cocotamp::{
    advise, base_params, episode, parse_method, Advice, Line, Loader, Method, ModelPool, Settings,
};
use cocotamp::{BackendSpec, PriorReading};
use experiments::{Job, Progress, ResultsDir, Shard, Study};
use llm::LanguageModel;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use world::{GenerationParams, Household, Housekeep, Layout, Placement};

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
    built(&s.methods)?;
    Ok(s)
}

/// The study's setup.
fn setup_of(study: &Study) -> Result<agent::Setup> {
    agent::Setup::parse(&study.setup).map_err(anyhow::Error::msg)
}

fn household(study: &Study, layout: &str, problem: u64) -> Result<Household> {
    let placement = if study.randomized {
        Placement::Randomized
    } else {
        Placement::Commonsense
    };
    let layout = Layout::parse(layout).map_err(anyhow::Error::msg)?;
    let params = setup_of(study)?.generation(layout, problem, placement);
    Ok(Household::generate(&Housekeep::embedded(), &params)?)
}

/// The language model's advice per household, asked ahead of the episodes by
/// `--llm-workers` threads, each with its own copy of the model, household by household
/// in the order the episodes come (answers are cached): episodes are recorded as the
/// study goes, and the model does not wait for the planner between households.
struct Advisor {
    study: Study,
    /// The study's methods that need advice (a prior or co-location strengths).
    needy: Vec<Method>,
    backend: BackendSpec,
    /// The households to ask about, in the order of their first episode.
    queue: Vec<(String, u64)>,
    /// The next entry of `queue` to take.
    next: AtomicUsize,
    state: Mutex<AdviceState>,
    ready: Condvar,
    /// Set when the episodes are over, so that workers stop asking ahead.
    done: AtomicBool,
    /// The first failure to get advice; it stops the study.
    failure: Mutex<Option<anyhow::Error>>,
}

#[derive(Default)]
struct AdviceState {
    advice: BTreeMap<(String, u64), Result<Arc<Advice>, String>>,
    /// Advice workers still running.
    running: usize,
}

impl Advisor {
    fn new(study: &Study, methods: &[Method], backend: &BackendSpec, todo: &[Job]) -> Self {
        let needy: Vec<Method> = methods
            .iter()
            .filter(|m| m.llm_prior() || m.colocation)
            .cloned()
            .collect();
        let mut queue: Vec<(String, u64)> = Vec::new();
        for j in todo
            .iter()
            .filter(|j| needy.iter().any(|m| m.name == j.method))
        {
            let key = (j.layout.clone(), j.problem);
            if !queue.contains(&key) {
                queue.push(key);
            }
        }
        Advisor {
            study: study.clone(),
            needy,
            backend: backend.clone(),
            queue,
            next: AtomicUsize::new(0),
            state: Mutex::new(AdviceState::default()),
            ready: Condvar::new(),
            done: AtomicBool::new(false),
            failure: Mutex::new(None),
        }
    }

    /// Registers `n` workers before they start, so that no episode gives up waiting
    /// for one that has not begun.
    fn expect_workers(&self, n: usize) {
        self.state.lock().expect("not poisoned").running = n;
    }

    /// One advice worker: asks `model` about the next household in the queue until
    /// none is left, the study stops, or an answer fails (which stops the study).
    fn work(&self, model: Result<Box<dyn LanguageModel + Send>>, stop: &AtomicBool) {
        if let Err(e) = self.ask_all(model, stop) {
            self.fail(e, stop);
        }
        self.state.lock().expect("not poisoned").running -= 1;
        self.ready.notify_all();
    }

    fn ask_all(
        &self,
        model: Result<Box<dyn LanguageModel + Send>>,
        stop: &AtomicBool,
    ) -> Result<()> {
        let mut model = model?;
        let mut embedder = self.backend.embedder()?;
        let needy: Vec<&Method> = self.needy.iter().collect();
        while !stop.load(Ordering::SeqCst) && !self.done.load(Ordering::SeqCst) {
            let i = self.next.fetch_add(1, Ordering::SeqCst);
            let Some((layout, problem)) = self.queue.get(i) else {
                break;
            };
            let asked = household(&self.study, layout, *problem).and_then(|h| {
                let c = self.study.colocation.as_ref();
                let reading = self.backend.resolve(PriorReading::Auto);
                advise(&h, &needy, reading, model.as_mut(), embedder.as_mut(), c)
                    .with_context(|| format!("asking about {layout} seed {problem}"))
            });
            // A failure is recorded before the episodes waiting for it hear of it,
            // so that the study reports this error rather than an interruption.
            let failed = asked.is_err();
            let entry = asked.map(Arc::new).map_err(|e| {
                let msg = format!("{e:#}");
                self.fail(e, stop);
                msg
            });
            let key = (layout.clone(), *problem);
            self.state
                .lock()
                .expect("not poisoned")
                .advice
                .insert(key, entry);
            self.ready.notify_all();
            if failed {
                break;
            }
        }
        Ok(())
    }

    /// Records the study's first advice failure and stops the study.
    fn fail(&self, e: anyhow::Error, stop: &AtomicBool) {
        self.failure.lock().expect("not poisoned").get_or_insert(e);
        stop.store(true, Ordering::SeqCst);
    }

    /// The advice for `job`'s household (empty when its method needs none), waiting
    /// for a worker to give it, or until the study is stopped.
    fn get(&self, job: &Job, stop: &AtomicBool) -> Result<Arc<Advice>, String> {
        if !self.needy.iter().any(|m| m.name == job.method) {
            return Ok(Arc::new(Advice::default()));
        }
        let key = (job.layout.clone(), job.problem);
        let mut state = self.state.lock().expect("not poisoned");
        loop {
            if let Some(a) = state.advice.get(&key) {
                return a.clone();
            }
            if state.running == 0 || stop.load(Ordering::SeqCst) {
                return Err(format!(
                    "the language model stopped before {} seed {}",
                    job.layout, job.problem
                ));
            }
            // Ctrl-C sets `stop` without a notification: look again now and then.
            let wait = std::time::Duration::from_millis(200);
            state = self
                .ready
                .wait_timeout(state, wait)
                .expect("not poisoned")
                .0;
        }
    }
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

/// LGBU asks the model during its episodes: up to one copy per episode worker, loaded
/// as they are needed (the first now, so that a missing model fails here). `None`
/// when no job to run is an LGBU method's.
fn lgbu_pool(
    args: &ExperimentArgs,
    backend: &BackendSpec,
    methods: &[Method],
    todo: &[Job],
    jobs: usize,
) -> Result<Option<ModelPool>> {
    let lgbu = todo
        .iter()
        .any(|j| methods.iter().any(|m| m.name == j.method && m.lgbu));
    if !lgbu {
        return Ok(None);
    }
    let loader = backend.clone();
    let load: Loader = Box::new(move || loader.language_model());
    let copies = args.lgbu_copies.unwrap_or(jobs);
    Ok(Some(ModelPool::new(
        backend.language_model()?,
        copies,
        load,
    )))
}

/// Starts up to `wanted` workers asking ahead for the households to come, the first
/// with the model already loaded (none when there is nothing to ask). Detached: once
/// the episodes are over (or interrupted) nothing waits for a worker's current
/// household; its answers so far are in the cache, each stored whole.
fn start_advisors(
    advisor: &Arc<Advisor>,
    mut first: Option<Box<dyn LanguageModel + Send>>,
    wanted: usize,
    stop: &Arc<AtomicBool>,
) {
    let workers = if first.is_some() {
        wanted.clamp(1, advisor.queue.len())
    } else {
        0
    };
    advisor.expect_workers(workers);
    for _ in 0..workers {
        let (advisor, stop, model) = (advisor.clone(), stop.clone(), first.take());
        std::thread::spawn(move || {
            let m = model.map_or_else(|| Ok(advisor.backend.language_model()?), Ok);
            advisor.work(m, &stop);
        });
    }
}

/// Runs `cocotamp experiment`.
pub fn run(args: ExperimentArgs) -> Result<u8> {
    let mut study = study(&args)?;
    // Overrides are checked before anything is written.
    let base = base_params(setup_of(&study)?, &study.episode)?;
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
    let todo = results.pending(shard);
    announce(&study, &out, shard);
    let methods = built(&study.methods)?;
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let model = lgbu_pool(&args, &backend, &methods, &todo, jobs)?;
    let advisor = Arc::new(Advisor::new(&study, &methods, &backend, &todo));
    // The first advice worker's model is loaded here, so that a missing model or an
    // unreachable server fails the command before any episode starts.
    let first = if advisor.queue.is_empty() {
        None
    } else {
        Some(backend.language_model()?)
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        eprintln!("\ninterrupted: finishing the episodes in flight (run again with --resume)");
        flag.store(true, Ordering::SeqCst);
    });
    let player = Player {
        study: &study,
        methods: &methods,
        base,
        advisor: &advisor,
        model: model.as_ref(),
        stop: &stop,
    };
    start_advisors(&advisor, first, args.llm_workers, &stop);
    let ran = experiments::run(
        &mut results,
        shard,
        jobs,
        &|job| player.play(job),
        &stop,
        &mut if crate::say::quiet() {
            Progress::quiet()
        } else {
            Progress::stderr()
        },
    );
    advisor.done.store(true, Ordering::SeqCst);
    if let Some(e) = advisor.failure.lock().expect("not poisoned").take() {
        return Err(e);
    }
    conclude(&args, &results, ran?, stop.load(Ordering::SeqCst))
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
    if study.colocation.is_some() || !built(&study.methods)?.iter().any(|m| m.colocation) {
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

/// What plays a study's episodes.
struct Player<'a> {
    study: &'a Study,
    methods: &'a [Method],
    /// The episode parameters every job starts from.
    base: agent::executive::EpisodeParams,
    advisor: &'a Advisor,
    model: Option<&'a ModelPool>,
    stop: &'a AtomicBool,
}

impl Player<'_> {
    /// Plays `job`: its record, or why it could not run (its advice failed).
    fn play(&self, job: &Job) -> Result<serde_json::Value, String> {
        let method = self
            .methods
            .iter()
            .find(|m| m.name == job.method)
            .expect("checked");
        let h = match household(self.study, &job.layout, job.problem) {
            Ok(h) => h,
            Err(e) => {
                return Ok(
                    serde_json::json!({"result": {"success": false, "failure": e.to_string()}}),
                )
            }
        };
        let a = match self.advisor.get(job, self.stop) {
            Ok(a) => a,
            Err(e) => {
                // Not an episode result: stop; the advice worker reports its error.
                self.stop.store(true, Ordering::SeqCst);
                return Err(e);
            }
        };
        let a = a.as_ref();
        let settings = Settings {
            seed: job.problem.wrapping_add(self.study.episode_seed),
            max_replans: self.study.max_replans,
            snapshot_particles: 0,
            base: self.base.clone(),
        };
        let played = episode(&h, method, &settings, a, self.model);
        let line = Line::new(
            &h,
            setup_of(self.study).map_err(|e| e.to_string())?,
            None,
            method,
            a,
            &played,
        );
        Ok(serde_json::to_value(&line).expect("records serialise"))
    }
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
            Some(&mut truth()),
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

/// Where each record's target was at the start, from its household regenerated from
/// the record's generation parameters (none for scripted scenarios).
fn truth() -> impl FnMut(&serde_json::Value) -> Option<(usize, usize)> {
    let mut seen: BTreeMap<String, Option<(usize, usize)>> = BTreeMap::new();
    move |r| {
        if r.get("scenario").is_some() {
            return None;
        }
        let params = r.get("household")?;
        *seen.entry(params.to_string()).or_insert_with(|| {
            let p: GenerationParams = serde_json::from_value(params.clone()).ok()?;
            let h = Household::generate(&Housekeep::embedded(), &p).ok()?;
            h.place_of(&h.target)
        })
    }
}

/// Runs `cocotamp report`.
pub fn report(args: ReportArgs) -> Result<u8> {
    let out = args.out.unwrap_or_else(|| args.dirs[0].join("report"));
    let (md, files) = experiments::report(&args.dirs, &out, Some(&mut truth()))?;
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
