//! Feedback while the language model works: a [`Watched`] model counts its answers
//! on standard error as they come, so that a minute of descriptions never looks like
//! a hang. On a terminal one line is redrawn every second with the time so far;
//! elsewhere (a log) a plain line follows each description, and a question when the
//! last line is two seconds old, and while the model loads or thinks a line comes at
//! least every five seconds.

use llm::{Chat, Generation, LanguageModel, LlmError};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Default)]
struct Counts {
    /// The model is still being loaded.
    loading: AtomicBool,
    described: AtomicUsize,
    asked: AtomicUsize,
    done: AtomicBool,
    /// When a log last got a line, in milliseconds since the watch began.
    said_ms: AtomicU64,
}

/// The longest a log goes without a line while the model answers.
const QUIET_AT_MOST: Duration = Duration::from_secs(2);

/// The longest a log goes without a line while the model loads or thinks.
const HEARTBEAT: Duration = Duration::from_secs(5);

impl Counts {
    /// Notes in a log that it got a line now.
    fn said(&self, since: Instant) {
        let ms = u64::try_from(since.elapsed().as_millis()).unwrap_or(u64::MAX);
        self.said_ms.store(ms, Ordering::Relaxed);
    }

    /// How long a log has gone without a line.
    fn quiet_for(&self, since: Instant) -> Duration {
        since
            .elapsed()
            .saturating_sub(Duration::from_millis(self.said_ms.load(Ordering::Relaxed)))
    }

    fn line(&self, since: Instant) -> String {
        if self.loading.load(Ordering::Relaxed) {
            return format!(
                "  the model: loading, {:.0} s",
                since.elapsed().as_secs_f64()
            );
        }
        format!(
            "  the model: {} description(s), {} question(s), {:.0} s",
            self.described.load(Ordering::Relaxed),
            self.asked.load(Ordering::Relaxed),
            since.elapsed().as_secs_f64()
        )
    }
}

/// A language model whose answers are shown as they come (see the module).
pub struct Watched {
    inner: Option<cocotamp::Model>,
    counts: Arc<Counts>,
    since: Instant,
    terminal: bool,
    ticker: Option<std::thread::JoinHandle<()>>,
}

/// The ticker: on a terminal, redraws the line every second; in a log, writes it
/// (with `say`) when the log has been quiet for `heartbeat`.
fn tick(
    counts: &Counts,
    since: Instant,
    terminal: bool,
    heartbeat: Duration,
    say: &mut dyn FnMut(&str),
) {
    while !counts.done.load(Ordering::Relaxed) {
        if terminal {
            eprint!("\r{}   ", counts.line(since));
            let _ = std::io::stderr().flush();
            std::thread::sleep(Duration::from_millis(1000));
            continue;
        }
        if counts.quiet_for(since) >= heartbeat {
            say(&counts.line(since));
            counts.said(since);
        }
        std::thread::sleep(Duration::from_millis(20).min(heartbeat));
    }
}

impl Watched {
    /// Loads the model with `load` and watches it (the load too), saying how long the
    /// load took.
    pub fn load(load: impl FnOnce() -> anyhow::Result<cocotamp::Model>) -> anyhow::Result<Watched> {
        let mut w = Watched::start();
        w.counts.loading.store(true, Ordering::Relaxed);
        let m = match load() {
            Ok(m) => m,
            Err(e) => {
                w.stop();
                return Err(e);
            }
        };
        w.counts.loading.store(false, Ordering::Relaxed);
        if !w.terminal {
            crate::note!(
                "  the model: loaded in {:.1} s",
                w.since.elapsed().as_secs_f64()
            );
            w.counts.said(w.since);
        }
        w.inner = Some(m);
        Ok(w)
    }

    /// Starts watching before there is a model to watch (its load is watched too).
    fn start() -> Watched {
        let counts = Arc::new(Counts::default());
        let since = Instant::now();
        let terminal = std::io::stderr().is_terminal() && !crate::say::quiet();
        let ticker = (!crate::say::quiet()).then(|| {
            let counts = Arc::clone(&counts);
            std::thread::spawn(move || {
                let mut say = |line: &str| crate::note!("{line}");
                tick(&counts, since, terminal, HEARTBEAT, &mut say);
            })
        });
        Watched {
            inner: None,
            counts,
            since,
            terminal,
            ticker,
        }
    }

    /// The model, no longer watched; the last count stays on its own line.
    pub fn into_inner(mut self) -> cocotamp::Model {
        self.stop();
        self.inner
            .take()
            .expect("taken once: into_inner consumes the watcher")
    }

    fn model(&mut self) -> Result<&mut cocotamp::Model, LlmError> {
        self.inner.as_mut().ok_or_else(|| LlmError::Unsupported {
            backend: "a watched model".into(),
            what: "answer once its model was taken back".into(),
        })
    }

    fn stop(&mut self) {
        self.counts.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
            if self.terminal {
                eprintln!("\r{}   ", self.counts.line(self.since));
            }
        }
    }

    fn answered(&mut self, described: bool) {
        let count = if described {
            &self.counts.described
        } else {
            &self.counts.asked
        };
        count.fetch_add(1, Ordering::Relaxed);
        let quiet = self.counts.quiet_for(self.since);
        if !self.terminal && (described || quiet >= QUIET_AT_MOST) {
            crate::note!("{}", self.counts.line(self.since));
            self.counts.said(self.since);
        }
    }
}

impl Drop for Watched {
    fn drop(&mut self) {
        self.stop();
    }
}

impl LanguageModel for Watched {
    fn model_id(&self) -> String {
        self.inner
            .as_ref()
            .map(|m| m.model_id())
            .unwrap_or_default()
    }

    fn next_token_logprobs(&mut self, chat: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
        let r = self.model()?.next_token_logprobs(chat, c);
        self.answered(false);
        r
    }

    fn continuation_logprobs(&mut self, chat: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
        let r = self.model()?.continuation_logprobs(chat, c);
        self.answered(false);
        r
    }

    fn generate(&mut self, chat: &Chat, params: &Generation) -> Result<String, LlmError> {
        let r = self.model()?.generate(chat, params);
        self.answered(true);
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Echo;

    impl LanguageModel for Echo {
        fn model_id(&self) -> String {
            "echo".into()
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![-1.0; c.len()])
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![-2.0; c.len()])
        }
        fn generate(&mut self, chat: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(chat.user.clone())
        }
    }

    #[test]
    fn a_log_hears_from_a_loading_model_every_heartbeat() {
        let counts = Arc::new(Counts::default());
        counts.loading.store(true, Ordering::Relaxed);
        let since = Instant::now();
        let ticker = {
            let counts = Arc::clone(&counts);
            std::thread::spawn(move || {
                let mut lines = Vec::new();
                let mut say = |l: &str| lines.push(l.to_string());
                tick(&counts, since, false, Duration::from_millis(40), &mut say);
                lines
            })
        };
        std::thread::sleep(Duration::from_millis(300));
        counts.done.store(true, Ordering::Relaxed);
        let lines = ticker.join().unwrap();
        assert!((3..=9).contains(&lines.len()), "{lines:?}");
        assert!(lines.iter().all(|l| l.contains("loading")), "{lines:?}");
    }

    #[test]
    fn a_watched_model_answers_as_its_model_and_counts_each_answer() {
        let mut w = Watched::load(|| Ok(Box::new(Echo))).unwrap();
        let chat = Chat {
            system: None,
            user: "hello".into(),
            assistant_prefix: String::new(),
        };
        let two = ["a".to_string(), "b".to_string()];
        assert_eq!(
            w.next_token_logprobs(&chat, &two).unwrap(),
            vec![-1.0, -1.0]
        );
        assert_eq!(
            w.continuation_logprobs(&chat, &two).unwrap(),
            vec![-2.0, -2.0]
        );
        assert_eq!(w.generate(&chat, &Generation::default()).unwrap(), "hello");
        assert_eq!(w.counts.asked.load(Ordering::Relaxed), 2);
        assert_eq!(w.counts.described.load(Ordering::Relaxed), 1);
        assert_eq!(w.model_id(), "echo");
        assert_eq!(w.into_inner().model_id(), "echo");
    }
}
