//! Running a study's jobs on worker threads. Records reach the results folder in the
//! order episodes finish; each episode depends only on its job, so the results do not
//! depend on the number of threads.

use crate::progress::Progress;
use crate::store::ResultsDir;
use crate::study::{Job, Shard};
use crate::Error;
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::{Duration, Instant};

/// Runs the jobs of `shard` not yet in `results` with `jobs` threads; `episode` turns
/// a job into its record (an object; `job` is added), or says why it could not run.
/// `stop` ends the study after the episodes in flight (for Ctrl-C). An episode that
/// panics or could not run is reported and not recorded (a later `--resume` tries it
/// again); the others go on. Returns the number of episodes recorded.
pub fn run(
    results: &mut ResultsDir,
    shard: Shard,
    jobs: usize,
    episode: &(dyn Fn(&Job) -> Result<Value, String> + Sync),
    stop: &AtomicBool,
    progress: &mut Progress,
) -> Result<usize, Error> {
    let todo = results.pending(shard);
    announce(progress, &todo, results.done().len());
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(Job, Outcome)>();
    let mut sink = Sink {
        results,
        progress,
        stop,
        written: 0,
        failure: None,
        not_run: Vec::new(),
    };
    let running: Mutex<BTreeMap<Job, Instant>> = Mutex::default();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            let tx = tx.clone();
            let (todo, next, running) = (&todo, &next, &running);
            scope.spawn(move || loop {
                if stop.load(Ordering::SeqCst) {
                    return;
                }
                let Some(job) = todo.get(next.fetch_add(1, Ordering::SeqCst)) else {
                    return;
                };
                lock(running).insert(job.clone(), Instant::now());
                if tx.send((job.clone(), attempt(episode, job))).is_err() {
                    return;
                }
            });
        }
        drop(tx);
        let quiet = HEARTBEAT;
        loop {
            match rx.recv_timeout(quiet) {
                Ok((job, outcome)) => {
                    lock(&running).remove(&job);
                    sink.take(job, outcome);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    let now = Instant::now();
                    let r: Vec<(Job, Duration)> = lock(&running)
                        .iter()
                        .map(|(j, t)| (j.clone(), now - *t))
                        .collect();
                    sink.progress.waiting(&r);
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
    });
    sink.finish()
}

/// How long the runner waits for an episode to finish before it says what is running
/// (a terminal's line then counts the seconds; a log gets a line every
/// [`crate::progress::PLAIN_EVERY`] seconds).
const HEARTBEAT: Duration = if cfg!(test) {
    Duration::from_millis(20)
} else {
    Duration::from_secs(1)
};

/// The map, even if a thread panicked while holding it (it holds only start times).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// An episode's record, or `Err((true, why))` if it panicked and `Err((false, why))`
/// if it could not run.
type Outcome = Result<Value, (bool, String)>;

/// Tells `progress` how many episodes there are to run, in all and per layout.
fn announce(progress: &mut Progress, todo: &[Job], done: usize) {
    progress.start(todo.len(), done);
    let mut per_layout: std::collections::BTreeMap<&str, usize> = Default::default();
    for j in todo {
        *per_layout.entry(&j.layout).or_default() += 1;
    }
    for (layout, n) in per_layout {
        progress.expect(layout, n);
    }
}

/// Where finished episodes go: records to the results folder, failures to a list.
struct Sink<'a> {
    results: &'a mut ResultsDir,
    progress: &'a mut Progress,
    stop: &'a AtomicBool,
    written: usize,
    /// The results folder's first write error; after it nothing more is written.
    failure: Option<Error>,
    /// Episodes that panicked or could not run, with why.
    not_run: Vec<String>,
}

impl Sink<'_> {
    /// Records `job`'s record, or notes why it has none.
    fn take(&mut self, job: Job, outcome: Outcome) {
        if self.failure.is_some() {
            return;
        }
        let mut record = match outcome {
            Ok(r) => r,
            // An episode the study's stop kept from starting (Ctrl-C while it waited
            // for its advice) is just not run yet: --resume runs it.
            Err((false, _)) if self.stop.load(Ordering::SeqCst) => return,
            Err((_, msg)) => {
                let why = format!("{} {} {}: {msg}", job.layout, job.problem, job.method);
                self.not_run.push(why);
                return;
            }
        };
        if let Value::Object(m) = &mut record {
            m.insert(
                "job".into(),
                serde_json::to_value(&job).expect("serialises"),
            );
        }
        let success = crate::Summary::of(&record).is_ok_and(|s| s.result.success);
        match self.results.append(record) {
            Ok(()) => {
                self.written += 1;
                self.progress.finished(&job, success);
            }
            Err(e) => {
                self.failure = Some(e);
                self.stop.store(true, Ordering::SeqCst);
            }
        }
    }

    /// The number of episodes recorded, or the first write error, or the list of
    /// episodes without a record.
    fn finish(self) -> Result<usize, Error> {
        self.progress.end();
        if let Some(e) = self.failure {
            return Err(e);
        }
        if !self.not_run.is_empty() {
            return Err(Error::Results(format!(
                "{} episode(s) panicked or could not run and were not recorded (run again with --resume to retry them):\n  {}",
                self.not_run.len(),
                self.not_run.join("\n  ")
            )));
        }
        Ok(self.written)
    }
}

/// Runs one episode.
fn attempt(episode: &(dyn Fn(&Job) -> Result<Value, String> + Sync), job: &Job) -> Outcome {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| episode(job)))
        .map_err(|p| {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            (true, format!("panicked: {msg}"))
        })
        .and_then(|r| r.map_err(|e| (false, e)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::Study;
    use serde_json::json;

    fn study() -> Study {
        Study {
            layouts: vec!["4/8".into(), "6/12".into()],
            methods: vec!["baseline".into(), "co-model".into()],
            problems: 3,
            ..Study::paper()
        }
    }

    fn episode(j: &Job) -> Result<Value, String> {
        Ok(
            json!({"result": {"success": j.problem.is_multiple_of(2), "replans": j.problem * 10,
                          "planning_time": 1.0, "execution_time": 2.0}}),
        )
    }

    #[test]
    fn any_number_of_threads_records_the_same_episodes() {
        let mut sets = Vec::new();
        for threads in [1, 3] {
            let dir = tempfile::tempdir().unwrap();
            let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
            let n = run(
                &mut r,
                Shard::ALL,
                threads,
                &episode,
                &AtomicBool::new(false),
                &mut Progress::quiet(),
            )
            .unwrap();
            assert_eq!(n, 12);
            let mut lines: Vec<String> = r.records().iter().map(|v| v.to_string()).collect();
            lines.sort();
            sets.push(lines);
        }
        assert_eq!(sets[0], sets[1]);
    }

    #[test]
    fn slow_episodes_are_all_recorded_while_the_runner_says_what_runs() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
        let slow = |j: &Job| {
            std::thread::sleep(HEARTBEAT * 3);
            episode(j)
        };
        let mut progress = Progress::quiet();
        let n = run(
            &mut r,
            Shard::ALL,
            2,
            &slow,
            &AtomicBool::new(false),
            &mut progress,
        );
        assert_eq!(n.unwrap(), 12);
        assert!(progress.waits() >= 6, "{} heartbeats", progress.waits());
    }

    #[test]
    fn panicking_or_failing_episodes_are_reported_not_recorded_and_the_rest_run() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
        let flaky = |j: &Job| {
            assert!(j.problem != 1 || j.method != "co-model", "a bug");
            if j.problem == 2 && j.method == "co-model" {
                return Err("no advice".to_string());
            }
            episode(j)
        };
        let err = run(
            &mut r,
            Shard::ALL,
            2,
            &flaky,
            &AtomicBool::new(false),
            &mut Progress::quiet(),
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("co-model: panicked: a bug"),
            "{err}"
        );
        assert!(err.to_string().contains("2 co-model: no advice"), "{err}");
        assert_eq!(r.done().len(), 8, "the other episodes are recorded");
    }

    #[test]
    fn an_episode_that_could_not_start_because_the_study_stopped_is_not_an_error() {
        // As after Ctrl-C while an episode waits for its advice: not run, not failed.
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
        let stop = AtomicBool::new(false);
        let stopping = |j: &Job| {
            if j.problem == 1 {
                stop.store(true, Ordering::SeqCst);
                return Err("stopped before its advice".to_string());
            }
            episode(j)
        };
        let n = run(
            &mut r,
            Shard::ALL,
            1,
            &stopping,
            &stop,
            &mut Progress::quiet(),
        )
        .unwrap();
        assert_eq!(n, 2, "problem 0's two episodes, then the stop");
        assert_eq!(r.done().len(), 2);
    }

    #[test]
    fn resuming_runs_only_the_missing_jobs() {
        let dir = tempfile::tempdir().unwrap();
        let stop = AtomicBool::new(false);
        let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
        let half = Shard { index: 0, count: 2 };
        assert_eq!(
            run(&mut r, half, 2, &episode, &stop, &mut Progress::quiet()).unwrap(),
            6
        );
        drop(r);
        let mut r = ResultsDir::open(dir.path(), &study(), true).unwrap();
        let count = AtomicUsize::new(0);
        let counting = |j: &Job| {
            count.fetch_add(1, Ordering::SeqCst);
            episode(j)
        };
        let n = run(
            &mut r,
            Shard::ALL,
            2,
            &counting,
            &stop,
            &mut Progress::quiet(),
        )
        .unwrap();
        assert_eq!((n, count.load(Ordering::SeqCst)), (6, 6));
        assert_eq!(r.done().len(), 12);
    }
}
