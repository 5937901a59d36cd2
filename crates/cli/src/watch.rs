//! Feedback while the language model works: a [`Watched`] model counts its answers
//! on standard error as they come, so that a minute of descriptions never looks like
//! a hang. On a terminal one line is redrawn every second with the time so far;
//! elsewhere (a log) a plain line follows each description, and a question when the
//! last line is two seconds old.

use llm::{Chat, Generation, LanguageModel, LlmError};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Default)]
struct Counts {
    /// The model is still being loaded.
    loading: AtomicBool,
    described: AtomicUsize,
    asked: AtomicUsize,
    done: AtomicBool,
}

/// The longest a log goes without a line while the model answers.
const QUIET_AT_MOST: Duration = Duration::from_secs(2);

impl Counts {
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
    /// When the last plain line was written.
    said: Instant,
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
        }
        w.inner = Some(m);
        Ok(w)
    }

    /// Starts watching before there is a model to watch (its load is watched too).
    fn start() -> Watched {
        let counts = Arc::new(Counts::default());
        let since = Instant::now();
        let terminal = std::io::stderr().is_terminal() && !crate::say::quiet();
        let ticker = terminal.then(|| {
            let counts = Arc::clone(&counts);
            std::thread::spawn(move || {
                while !counts.done.load(Ordering::Relaxed) {
                    eprint!("\r{}   ", counts.line(since));
                    let _ = std::io::stderr().flush();
                    std::thread::sleep(Duration::from_millis(1000));
                }
            })
        });
        Watched {
            inner: None,
            counts,
            since,
            terminal,
            ticker,
            said: since,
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
            eprintln!("\r{}   ", self.counts.line(self.since));
        }
    }

    fn answered(&mut self, described: bool) {
        let count = if described {
            &self.counts.described
        } else {
            &self.counts.asked
        };
        count.fetch_add(1, Ordering::Relaxed);
        if !self.terminal && (described || self.said.elapsed() >= QUIET_AT_MOST) {
            crate::note!("{}", self.counts.line(self.since));
            self.said = Instant::now();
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
