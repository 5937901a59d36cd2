//! A study's episodes played: the language model's advice asked ahead, household by
//! household, by advice workers with their own copies of the model; LGBU's model
//! copies lent to the episodes that ask as they go; each job played into its record.
//! [`run_study`] is what `cocotamp experiment` runs between opening the results folder
//! and saying how it went.

use crate::{advise, base_params, episode, parse_method, Advice, Line, Loader, Method};
use crate::{BackendSpec, Error, ModelPool, PriorReading, Settings};
use experiments::{Job, Progress, ResultsDir, Shard, Study};
use llm::LanguageModel;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use world::{GenerationParams, Household, Housekeep, Layout, Placement};

/// How a study's work is spread over threads.
#[derive(Clone, Copy, Debug)]
pub struct Workers {
    /// Episodes at once.
    pub jobs: usize,
    /// Threads asking the model for advice ahead of the episodes, each with its own
    /// copy of the model.
    pub advisors: usize,
    /// Copies of the model LGBU's episodes share (none given: one per episode thread).
    pub lgbu_copies: Option<usize>,
}

/// The methods of these names.
pub fn methods_named(names: &[String]) -> Result<Vec<Method>, Error> {
    names
        .iter()
        .map(|n| parse_method(n).map_err(Error::Config))
        .collect()
}

/// Checks everything a study names before anything is written: its setup, layouts,
/// methods and episode parameters.
pub fn check_study(study: &Study) -> Result<(), Error> {
    let setup = setup_of(study)?;
    for l in &study.layouts {
        Layout::parse(l).map_err(Error::Config)?;
    }
    methods_named(&study.methods)?;
    crate::base_params(setup, &study.episode)?;
    Ok(())
}

/// The file name of a study's exported answers.
pub const ANSWERS: &str = "answers.tsv";

/// The answer files an offline study replays from, where they exist: `answers.tsv`
/// beside its study file and in its results folder `out` (so that a fresh clone
/// replays a committed study).
pub fn answer_files(
    study_file: Option<&std::path::Path>,
    out: &std::path::Path,
) -> Vec<std::path::PathBuf> {
    let beside = study_file.and_then(|s| s.parent()).map(|d| d.join(ANSWERS));
    beside
        .into_iter()
        .chain([out.join(ANSWERS)])
        .filter(|f| f.is_file())
        .collect()
}

/// Whether the study has no co-location calibration and one of its methods needs one.
pub fn needs_calibration(study: &Study) -> Result<bool, Error> {
    Ok(study.colocation.is_none() && methods_named(&study.methods)?.iter().any(|m| m.colocation))
}

/// Fills in the study's co-location calibration for `backend`'s embedder when one
/// of its methods needs it and the study gives none (`progress` hears of the
/// descriptions, which are cached: quick again); whether it did.
pub fn calibrate_study(
    study: &mut Study,
    backend: &BackendSpec,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<bool, Error> {
    if !needs_calibration(study)? {
        return Ok(false);
    }
    let mut model = backend.language_model()?;
    let mut embedder = backend.embedder()?;
    study.colocation = Some(crate::calibrate(
        model.as_mut(),
        embedder.as_mut(),
        progress,
    )?);
    Ok(true)
}

/// The study's setup.
pub fn setup_of(study: &Study) -> Result<agent::Setup, Error> {
    agent::Setup::parse(&study.setup).map_err(Error::Config)
}

/// The household of a study's `layout` and `problem`.
pub fn study_household(study: &Study, layout: &str, problem: u64) -> Result<Household, Error> {
    let placement = if study.randomized {
        Placement::Randomized
    } else {
        Placement::Commonsense
    };
    let layout = Layout::parse(layout).map_err(Error::Config)?;
    crate::play::generate(setup_of(study)?, layout, problem, placement)
}

/// Plays the jobs of `shard` that `results` lacks, recording each as it ends; the
/// number played. `stop` (Ctrl-C) ends it after the episodes in flight; the first
/// failure to get advice ends it with that error.
pub fn run_study(
    results: &mut ResultsDir,
    shard: Shard,
    backend: &BackendSpec,
    workers: Workers,
    stop: &Arc<AtomicBool>,
    progress: &mut Progress,
) -> Result<usize, Error> {
    let study = results.study().clone();
    let base = base_params(setup_of(&study)?, &study.episode)?;
    let methods = methods_named(&study.methods)?;
    let todo = results.pending(shard);
    let model = lgbu_pool(backend, &methods, &todo, workers)?;
    let advisor = Arc::new(Advisor::new(&study, &methods, backend, &todo));
    // The first advice worker's model is loaded here, so that a missing model or an
    // unreachable server fails before any episode starts.
    let first = if advisor.queue.is_empty() {
        None
    } else {
        Some(backend.language_model()?)
    };
    let player = Player {
        study: &study,
        methods: &methods,
        base,
        advisor: &advisor,
        model: model.as_ref(),
        stop,
    };
    start_advisors(&advisor, first, workers.advisors, stop);
    let ran = experiments::run(
        results,
        shard,
        workers.jobs,
        &|job| player.play(job),
        stop,
        progress,
    );
    advisor.done.store(true, Ordering::SeqCst);
    if let Some(e) = advisor
        .failure
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take()
    {
        return Err(e);
    }
    Ok(ran?)
}

/// LGBU asks the model during its episodes: up to one copy per episode worker, loaded
/// as they are needed (the first now, so that a missing model fails here). `None`
/// when no job to run is an LGBU method's.
fn lgbu_pool(
    backend: &BackendSpec,
    methods: &[Method],
    todo: &[Job],
    workers: Workers,
) -> Result<Option<ModelPool>, Error> {
    let lgbu = todo
        .iter()
        .any(|j| methods.iter().any(|m| m.name == j.method && m.lgbu));
    if !lgbu {
        return Ok(None);
    }
    let loader = backend.clone();
    let load: Loader = Box::new(move || loader.language_model());
    let copies = workers.lgbu_copies.unwrap_or(workers.jobs);
    Ok(Some(ModelPool::new(
        backend.language_model()?,
        copies,
        load,
    )))
}

/// The language model's advice per household, asked ahead of the episodes by advice
/// workers, each with its own copy of the model, household by household in the order
/// the episodes come (answers are cached): episodes are recorded as the study goes,
/// and the model does not wait for the planner between households.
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
    failure: Mutex<Option<Error>>,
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

    fn lock(&self) -> std::sync::MutexGuard<'_, AdviceState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// One advice worker: asks `model` about the next household in the queue until
    /// none is left, the study stops, or an answer fails (which stops the study).
    fn work(&self, model: Result<Box<dyn LanguageModel + Send>, Error>, stop: &AtomicBool) {
        if let Err(e) = self.ask_all(model, stop) {
            self.fail(e, stop);
        }
        self.lock().running -= 1;
        self.ready.notify_all();
    }

    fn ask_all(
        &self,
        model: Result<Box<dyn LanguageModel + Send>, Error>,
        stop: &AtomicBool,
    ) -> Result<(), Error> {
        let mut model = model?;
        let mut embedder = self.backend.embedder()?;
        let needy: Vec<&Method> = self.needy.iter().collect();
        while !stop.load(Ordering::SeqCst) && !self.done.load(Ordering::SeqCst) {
            let i = self.next.fetch_add(1, Ordering::SeqCst);
            let Some((layout, problem)) = self.queue.get(i) else {
                break;
            };
            let asked = study_household(&self.study, layout, *problem).and_then(|h| {
                let c = self.study.colocation.as_ref();
                let reading = self.backend.resolve(PriorReading::Auto);
                advise(&h, &needy, reading, model.as_mut(), embedder.as_mut(), c).map_err(|e| {
                    Error::Advice {
                        household: format!("{layout} seed {problem}"),
                        source: Box::new(e),
                    }
                })
            });
            // A failure is recorded before the episodes waiting for it hear of it,
            // so that the study reports this error rather than an interruption.
            let failed = asked.is_err();
            let entry = asked.map(Arc::new).map_err(|e| {
                let msg = e.to_string();
                self.fail(e, stop);
                msg
            });
            self.lock().advice.insert((layout.clone(), *problem), entry);
            self.ready.notify_all();
            if failed {
                break;
            }
        }
        Ok(())
    }

    /// Records the study's first advice failure and stops the study.
    fn fail(&self, e: Error, stop: &AtomicBool) {
        self.failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_or_insert(e);
        stop.store(true, Ordering::SeqCst);
    }

    /// The advice for `job`'s household (empty when its method needs none), waiting
    /// for a worker to give it, or until the study is stopped.
    fn get(&self, job: &Job, stop: &AtomicBool) -> Result<Arc<Advice>, String> {
        if !self.needy.iter().any(|m| m.name == job.method) {
            return Ok(Arc::new(Advice::default()));
        }
        let key = (job.layout.clone(), job.problem);
        let mut state = self.lock();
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
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }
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
    // Registered before they start, so that no episode gives up waiting for one that
    // has not begun.
    advisor.lock().running = workers;
    for _ in 0..workers {
        let (advisor, stop, model) = (advisor.clone(), stop.clone(), first.take());
        std::thread::spawn(move || {
            let m = model.map_or_else(|| advisor.backend.language_model(), Ok);
            advisor.work(m, &stop);
        });
    }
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
        let Some(method) = self.methods.iter().find(|m| m.name == job.method) else {
            return Err(format!("{} is not a method of the study", job.method));
        };
        let h = match study_household(self.study, &job.layout, job.problem) {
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
        let setup = setup_of(self.study).map_err(|e| e.to_string())?;
        let line = Line::new(&h, setup, None, method, a, &played);
        serde_json::to_value(&line).map_err(|e| format!("the record does not serialise: {e}"))
    }
}

/// For a report: where each record's target was at the start (room, surface), from
/// its household regenerated from the record's generation parameters (none for
/// scripted scenarios); each household is generated once.
pub fn true_places() -> impl FnMut(&serde_json::Value) -> Option<(usize, usize)> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offline_answers_come_from_beside_the_study_file_and_the_results_folder() {
        let (files, out) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let study = files.path().join("study.toml");
        assert!(answer_files(Some(&study), out.path()).is_empty());
        std::fs::write(files.path().join(ANSWERS), "").unwrap();
        assert_eq!(
            answer_files(Some(&study), out.path()),
            [files.path().join(ANSWERS)]
        );
        std::fs::write(out.path().join(ANSWERS), "").unwrap();
        assert_eq!(answer_files(None, out.path()), [out.path().join(ANSWERS)]);
        assert_eq!(answer_files(Some(&study), out.path()).len(), 2);
    }

    #[test]
    fn only_a_co_location_method_without_a_calibration_needs_one() {
        let mut s = Study::paper();
        s.methods = vec!["baseline".into(), "mcqa".into()];
        assert!(!needs_calibration(&s).unwrap());
        s.methods.push("mcqa+co-model".into());
        assert!(needs_calibration(&s).unwrap());
        s.colocation = Some(experiments::Colocation {
            embedder: "e".into(),
            offset: 0.3,
        });
        assert!(!needs_calibration(&s).unwrap());
        s.colocation = None;
        s.methods = vec!["no-such-method".into()];
        assert!(needs_calibration(&s).is_err());
    }

    #[test]
    fn a_study_with_a_bad_layout_method_setup_or_parameter_is_refused() {
        assert!(check_study(&Study::paper()).is_ok());
        let bad = |f: &dyn Fn(&mut Study)| {
            let mut s = Study::paper();
            f(&mut s);
            check_study(&s).is_err()
        };
        assert!(bad(&|s| s.layouts = vec!["4x8".into()]));
        assert!(bad(&|s| s.methods = vec!["mcqa+oracle".into()]));
        assert!(bad(&|s| s.setup = "simulated".into()));
        assert!(bad(&|s| s
            .episode
            .set("belief.detect_cost_base=-1")
            .unwrap()));
    }

    fn played(dir: &std::path::Path, jobs: usize) -> Vec<serde_json::Value> {
        let study = Study::from_toml(
            "name = \"t\"\nlayouts = [\"2/4\"]\nmethods = [\"baseline\", \"oracle\"]\nproblems = 2\n",
            "t.toml",
        )
        .unwrap();
        let mut results = ResultsDir::open(dir, &study, false).unwrap();
        let workers = Workers {
            jobs,
            advisors: 1,
            lgbu_copies: None,
        };
        let stop = Arc::new(AtomicBool::new(false));
        let backend = BackendSpec::default();
        let n = run_study(
            &mut results,
            Shard::ALL,
            &backend,
            workers,
            &stop,
            &mut Progress::quiet(),
        )
        .unwrap();
        assert_eq!(n, 4);
        let mut records: Vec<serde_json::Value> = results.records().to_vec();
        for r in &mut records {
            for k in ["plan_times", "planning_time"] {
                r["result"].as_object_mut().unwrap().remove(k);
            }
        }
        records.sort_by_key(|r| r["job"].to_string());
        records
    }

    #[test]
    fn a_study_without_a_model_plays_every_job_the_same_on_any_number_of_threads() {
        let root = tempfile::tempdir().unwrap();
        let one = played(&root.path().join("one"), 1);
        let two = played(&root.path().join("two"), 2);
        assert_eq!(one, two);
        assert!(
            one.iter().all(|r| r["result"]["success"] == true),
            "{one:?}"
        );
        let place = true_places()(&one[0]);
        assert!(place.is_some(), "the household regenerates from its record");
    }
}
