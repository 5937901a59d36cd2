//! A progress line on standard error: episodes done of the total, rate, time left,
//! failures so far; and a summary line as each layout finishes.
//!
//! On a terminal the line is redrawn in place; otherwise (a log file, a pipe) a plain
//! line is written at most every [`PLAIN_EVERY`] seconds, without escape codes. The
//! rate and time left come from the last [`WINDOW`] episodes, so that a slow start
//! (the language model answering the first households) fades out of the estimate.

use crate::study::Job;
use std::collections::{BTreeMap, VecDeque};
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Episodes the rate is measured over.
pub const WINDOW: usize = 50;

/// Seconds between plain progress lines when standard error is not a terminal.
pub const PLAIN_EVERY: u64 = 30;

/// Progress of a study.
pub struct Progress {
    enabled: bool,
    terminal: bool,
    start: Instant,
    /// When the last `WINDOW` episodes finished.
    recent: VecDeque<Instant>,
    /// When the last plain line was written.
    last_line: Option<Instant>,
    total: usize,
    earlier: usize,
    done: usize,
    failures: usize,
    /// Per layout: (episodes left in this run, successes, episodes).
    layouts: BTreeMap<String, (usize, usize, usize)>,
    /// Times [`Progress::waiting`] was told that nothing had finished.
    waits: usize,
}

impl Progress {
    /// A progress line on standard error.
    pub fn stderr() -> Self {
        Progress {
            enabled: true,
            terminal: std::io::stderr().is_terminal(),
            ..Self::quiet()
        }
    }

    /// No output.
    pub fn quiet() -> Self {
        Progress {
            enabled: false,
            terminal: false,
            start: Instant::now(),
            recent: VecDeque::new(),
            last_line: None,
            total: 0,
            earlier: 0,
            done: 0,
            failures: 0,
            layouts: BTreeMap::new(),
            waits: 0,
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
        let now = Instant::now();
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(now);
        let rate = self.rate(now);
        let line = format!(
            "[{}/{}] {rate:.2} episodes/s, ETA {}, {} failed",
            self.done,
            self.total,
            clock((self.total - self.done) as f64 / rate.max(1e-9)),
            self.failures
        );
        if self.terminal {
            let mut err = std::io::stderr();
            if let Some(s) = summary {
                let _ = write!(err, "\r\x1b[K{s}\n");
            }
            let _ = write!(err, "\r\x1b[K{line}");
            let _ = err.flush();
            return;
        }
        if let Some(s) = summary {
            eprintln!("{s}");
        }
        let due = self
            .last_line
            .is_none_or(|t| now - t >= Duration::from_secs(PLAIN_EVERY));
        if due || self.done == self.total {
            eprintln!("{line}");
            self.last_line = Some(now);
        }
    }

    /// Nothing finished for a while: says what is still running, `running` being each
    /// episode in flight with how long it has run, so that a long episode (one whose
    /// method asks the language model at every look) is not silence.
    pub fn waiting(&mut self, running: &[(Job, Duration)]) {
        self.waits += 1;
        if !self.enabled || running.is_empty() {
            return;
        }
        let quiet_enough = self
            .last_line
            .is_none_or(|t| t.elapsed() >= Duration::from_secs(PLAIN_EVERY));
        if !self.terminal && !quiet_enough {
            return;
        }
        let (job, longest) = running.iter().max_by_key(|(_, d)| *d).expect("not empty");
        let line = format!(
            "[{}/{}] {} episode(s) running; the longest, {} {} {}, for {}",
            self.done,
            self.total,
            running.len(),
            job.layout,
            job.problem,
            job.method,
            clock(longest.as_secs_f64())
        );
        if self.terminal {
            let _ = write!(std::io::stderr(), "\r\x1b[K{line}");
            let _ = std::io::stderr().flush();
        } else {
            eprintln!("{line}");
        }
        self.last_line = Some(Instant::now());
    }

    /// How many times nothing had finished for a while.
    pub fn waits(&self) -> usize {
        self.waits
    }

    /// Episodes per second over the recent window (over the whole run until the
    /// window holds two episodes).
    fn rate(&self, now: Instant) -> f64 {
        match (self.recent.front(), self.recent.len()) {
            (Some(first), n) if n >= 2 && now > *first => {
                (n - 1) as f64 / (now - *first).as_secs_f64()
            }
            _ => self.done as f64 / self.start.elapsed().as_secs_f64().max(1e-9),
        }
    }

    /// The run ended.
    pub fn end(&mut self) {
        if self.enabled && self.terminal && self.total > 0 {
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
