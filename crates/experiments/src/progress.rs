//! A progress line on standard error: episodes done of the total, rate, time left,
//! failures so far; and a summary line as each layout finishes.

use crate::study::Job;
use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

/// Progress of a study.
pub struct Progress {
    enabled: bool,
    start: Instant,
    total: usize,
    earlier: usize,
    done: usize,
    failures: usize,
    /// Per layout: (episodes left in this run, successes, episodes).
    layouts: BTreeMap<String, (usize, usize, usize)>,
}

impl Progress {
    /// A progress line on standard error.
    pub fn stderr() -> Self {
        Progress {
            enabled: true,
            ..Self::quiet()
        }
    }

    /// No output.
    pub fn quiet() -> Self {
        Progress {
            enabled: false,
            start: Instant::now(),
            total: 0,
            earlier: 0,
            done: 0,
            failures: 0,
            layouts: BTreeMap::new(),
        }
    }

    /// Starts a run of `todo` episodes, `earlier` already recorded.
    pub fn start(&mut self, todo: usize, earlier: usize) {
        self.start = Instant::now();
        self.total = todo;
        self.earlier = earlier;
        if self.enabled && earlier > 0 {
            eprintln!("resuming: {earlier} episode(s) already recorded, {todo} to run");
        }
    }

    /// Declares how many of this run's episodes each layout has.
    pub fn expect(&mut self, layout: &str, episodes: usize) {
        self.layouts.insert(layout.to_string(), (episodes, 0, 0));
    }

    /// One episode finished.
    pub fn finished(&mut self, job: &Job, success: bool) {
        self.done += 1;
        self.failures += usize::from(!success);
        let mut summary = None;
        if let Some(l) = self.layouts.get_mut(&job.layout) {
            l.0 = l.0.saturating_sub(1);
            l.1 += usize::from(success);
            l.2 += 1;
            if l.0 == 0 {
                summary = Some(format!(
                    "layout {} done: {}/{} episodes succeeded",
                    job.layout, l.1, l.2
                ));
            }
        }
        if !self.enabled {
            return;
        }
        let secs = self.start.elapsed().as_secs_f64();
        let rate = self.done as f64 / secs.max(1e-9);
        let left = (self.total - self.done) as f64 / rate.max(1e-9);
        let mut err = std::io::stderr();
        if let Some(s) = summary {
            let _ = write!(err, "\r\x1b[K{s}\n");
        }
        let _ = write!(
            err,
            "\r\x1b[K[{}/{}] {:.2} episodes/s, ETA {}, {} failed",
            self.done,
            self.total,
            rate,
            clock(left),
            self.failures
        );
        let _ = err.flush();
    }

    /// The run ended.
    pub fn end(&mut self) {
        if self.enabled && self.total > 0 {
            eprintln!();
        }
    }
}

fn clock(secs: f64) -> String {
    let s = secs.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s % 3600 / 60)
    } else {
        format!("{}m{:02}s", s / 60, s % 60)
    }
}
