//! Feedback while a language model works: a [`Watched`] model counts its answers and
//! reports them as they come, so that a minute of descriptions never looks like a
//! hang. Where it reports is the caller's: a terminal gets one line redrawn every
//! second with the time so far ([`Notice::Redraw`], then [`Notice::Last`]); a log
//! gets a plain line after each description, after a question when the last line is
//! two seconds old, and at least every five seconds while the model loads or thinks
//! ([`Notice::Line`]).

use crate::Model;
use llm::{Chat, Generation, LanguageModel, LlmError};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One report of a [`Watched`] model's progress.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Notice {
    /// The line that replaces the terminal's current line.
    Redraw(String),
    /// The terminal's last line, to be left standing.
    Last(String),
    /// A line of a log.
    Line(String),
}

/// Where a [`Watched`] model's reports go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Audience {
    /// Nobody: no reports, no ticker thread.
    Nobody,
    /// A terminal: one line, redrawn.
    Terminal,
    /// A log: plain lines, not too many and never too few.
    Log,
}

/// What receives the reports.
pub type Say = Arc<dyn Fn(Notice) + Send + Sync>;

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

/// A language model whose answers are reported as they come (see the module).
pub struct Watched {
    inner: Option<Model>,
    counts: Arc<Counts>,
    since: Instant,
    audience: Audience,
    say: Say,
    ticker: Option<std::thread::JoinHandle<()>>,
}

/// The ticker: for a terminal, redraws the line every second; for a log, says it when
/// the log has been quiet for `heartbeat`.
fn tick(counts: &Counts, since: Instant, audience: Audience, heartbeat: Duration, say: &Say) {
    while !counts.done.load(Ordering::Relaxed) {
        if audience == Audience::Terminal {
            say(Notice::Redraw(counts.line(since)));
            std::thread::sleep(Duration::from_millis(1000));
            continue;
        }
        if counts.quiet_for(since) >= heartbeat {
            say(Notice::Line(counts.line(since)));
            counts.said(since);
        }
        std::thread::sleep(Duration::from_millis(20).min(heartbeat));
    }
}

impl Watched {
    /// Loads the model with `load` and watches it (the load too), reporting to `say`
    /// for `audience`; a log is told how long the load took.
    pub fn load<E>(
        load: impl FnOnce() -> Result<Model, E>,
        audience: Audience,
        say: Say,
    ) -> Result<Watched, E> {
        let mut w = Watched::start(audience, say, HEARTBEAT);
        w.counts.loading.store(true, Ordering::Relaxed);
        let m = match load() {
            Ok(m) => m,
            Err(e) => {
                w.stop();
                return Err(e);
            }
        };
        w.counts.loading.store(false, Ordering::Relaxed);
        if audience == Audience::Log {
            let secs = w.since.elapsed().as_secs_f64();
            (w.say)(Notice::Line(format!("  the model: loaded in {secs:.1} s")));
            w.counts.said(w.since);
        }
        w.inner = Some(m);
        Ok(w)
    }

    /// Starts watching before there is a model to watch (its load is watched too).
    fn start(audience: Audience, say: Say, heartbeat: Duration) -> Watched {
        let counts = Arc::new(Counts::default());
        let since = Instant::now();
        let ticker = (audience != Audience::Nobody).then(|| {
            let (counts, say) = (Arc::clone(&counts), Arc::clone(&say));
            std::thread::spawn(move || tick(&counts, since, audience, heartbeat, &say))
        });
        Watched {
            inner: None,
            counts,
            since,
            audience,
            say,
            ticker,
        }
    }

    /// The model, no longer watched; a terminal's last count stays on its line.
    pub fn into_inner(mut self) -> Model {
        self.stop();
        self.inner
            .take()
            .expect("taken once: into_inner consumes the watcher")
    }

    fn model(&mut self) -> Result<&mut Model, LlmError> {
        self.inner.as_mut().ok_or_else(|| LlmError::Unsupported {
            backend: "a watched model".into(),
            what: "answer once its model was taken back".into(),
        })
    }

    fn stop(&mut self) {
        self.counts.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
            if self.audience == Audience::Terminal {
                (self.say)(Notice::Last(self.counts.line(self.since)));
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
        if self.audience == Audience::Log && (described || quiet >= QUIET_AT_MOST) {
            (self.say)(Notice::Line(self.counts.line(self.since)));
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
    use std::sync::Mutex;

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

    /// A `Say` that keeps what it is told.
    fn recorder() -> (Say, Arc<Mutex<Vec<Notice>>>) {
        let heard = Arc::new(Mutex::new(Vec::new()));
        let keep = Arc::clone(&heard);
        (Arc::new(move |n| keep.lock().unwrap().push(n)), heard)
    }

    #[test]
    fn a_log_hears_from_a_loading_model_every_heartbeat() {
        let (say, heard) = recorder();
        let w = Watched::start(Audience::Log, say, Duration::from_millis(40));
        w.counts.loading.store(true, Ordering::Relaxed);
        std::thread::sleep(Duration::from_millis(300));
        drop(w);
        let lines = heard.lock().unwrap().clone();
        assert!((3..=9).contains(&lines.len()), "{lines:?}");
        assert!(
            lines
                .iter()
                .all(|n| matches!(n, Notice::Line(l) if l.contains("loading"))),
            "{lines:?}"
        );
    }

    #[test]
    fn a_watched_model_answers_as_its_model_and_counts_each_answer() {
        let (say, heard) = recorder();
        let load = || Ok::<Model, LlmError>(Box::new(Echo));
        let mut w = Watched::load(load, Audience::Log, say).unwrap();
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
        let lines = heard.lock().unwrap().clone();
        assert!(
            matches!(&lines[0], Notice::Line(l) if l.contains("loaded in")),
            "{lines:?}"
        );
        let last = lines.iter().rev().find_map(|n| match n {
            Notice::Line(l) if l.contains("description") => Some(l.clone()),
            _ => None,
        });
        assert!(last.unwrap().contains("1 description(s)"), "{lines:?}");
    }

    #[test]
    fn a_terminal_gets_a_redrawn_line_and_a_last_one_and_nobody_gets_nothing() {
        let (say, heard) = recorder();
        let load = || Ok::<Model, LlmError>(Box::new(Echo));
        let w = Watched::load(load, Audience::Terminal, say).unwrap();
        drop(w.into_inner());
        let lines = heard.lock().unwrap().clone();
        let (last, before) = lines.split_last().expect("a last line");
        assert!(
            matches!(last, Notice::Last(l) if l.contains("0 description(s)")),
            "{lines:?}"
        );
        assert!(
            before.iter().all(|n| matches!(n, Notice::Redraw(_))),
            "{lines:?}"
        );
        let (say, heard) = recorder();
        let w = Watched::load(load, Audience::Nobody, say).unwrap();
        drop(w);
        assert!(heard.lock().unwrap().is_empty());
    }
}
