//! Copies of a language model shared by the episodes of a study (LGBU asks during its
//! episodes): a question takes a free copy, loads another while there are fewer than
//! the limit, or waits for one. Answers do not depend on which copy gives them (the
//! embedded model's answers do not depend on what it was asked before, and they go
//! through the answer cache), so any number of copies gives the same episodes.

pub use crate::backend::Model;
use crate::Error;
use llm::LanguageModel;
use std::sync::{Condvar, Mutex};

/// Loads one more copy.
pub type Loader = Box<dyn Fn() -> Result<Model, Error> + Send + Sync>;

/// Up to `limit` copies of one model.
pub struct ModelPool {
    state: Mutex<State>,
    freed: Condvar,
    limit: usize,
    load: Loader,
}

struct State {
    free: Vec<Model>,
    made: usize,
}

/// A copy lent to one question; given back when dropped, or thrown away if the
/// question panicked (its state may be half-updated).
struct Lent<'a> {
    pool: &'a ModelPool,
    model: Option<Model>,
}

impl Drop for Lent<'_> {
    fn drop(&mut self) {
        let mut s = self.pool.state.lock().unwrap_or_else(|e| e.into_inner());
        match self.model.take() {
            Some(m) if !std::thread::panicking() => s.free.push(m),
            _ => s.made -= 1,
        }
        self.pool.freed.notify_one();
    }
}

impl ModelPool {
    /// A pool holding `first`, growing by `load` to at most `limit` copies (at least 1).
    pub fn new(first: Model, limit: usize, load: Loader) -> Self {
        ModelPool {
            state: Mutex::new(State {
                free: vec![first],
                made: 1,
            }),
            freed: Condvar::new(),
            limit: limit.max(1),
            load,
        }
    }

    /// A pool of just `only`: its questions take turns.
    pub fn one(only: Model) -> Self {
        let none: Loader = Box::new(|| {
            Err(crate::Error::Pool(
                "a pool of one copy loads no other".into(),
            ))
        });
        ModelPool::new(only, 1, none)
    }

    /// Runs `f` with a copy of the model; an error if no copy could be loaded.
    pub fn with<R>(&self, f: impl FnOnce(&mut dyn LanguageModel) -> R) -> Result<R, crate::Error> {
        let mut lent = self.take()?;
        let model = lent.model.as_mut().expect("lent until dropped");
        Ok(f(model.as_mut()))
    }

    /// Copies loaded so far.
    #[cfg(test)]
    fn copies(&self) -> usize {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).made
    }

    fn take(&self) -> Result<Lent<'_>, crate::Error> {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(m) = s.free.pop() {
                return Ok(self.lend(m));
            }
            if s.made < self.limit {
                s.made += 1;
                drop(s);
                return match (self.load)() {
                    Ok(m) => Ok(self.lend(m)),
                    Err(e) => {
                        self.state.lock().unwrap_or_else(|e| e.into_inner()).made -= 1;
                        self.freed.notify_one();
                        Err(crate::Error::Pool(format!(
                            "loading another copy of the language model: {e:#}"
                        )))
                    }
                };
            }
            s = self.freed.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn lend(&self, m: Model) -> Lent<'_> {
        Lent {
            pool: self,
            model: Some(m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use llm::{Chat, Generation, LlmError};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{Arc, Barrier};

    /// Answers with its own number: a fake model inside a unit test of the pool.
    struct Numbered(usize);

    impl LanguageModel for Numbered {
        fn model_id(&self) -> String {
            format!("numbered:{}", self.0)
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![self.0 as f64; c.len()])
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![0.0; c.len()])
        }
        fn generate(&mut self, _: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(String::new())
        }
    }

    fn pool(limit: usize) -> (ModelPool, Arc<AtomicUsize>) {
        let loads = Arc::new(AtomicUsize::new(0));
        let n = loads.clone();
        let load: Loader = Box::new(move || {
            let k = n.fetch_add(1, Ordering::SeqCst) + 1;
            Ok(Box::new(Numbered(k)) as Model)
        });
        (ModelPool::new(Box::new(Numbered(0)), limit, load), loads)
    }

    #[test]
    fn questions_asked_together_get_their_own_copies_up_to_the_limit() {
        let (p, loads) = pool(2);
        let both = Barrier::new(2);
        let ids: Vec<String> = std::thread::scope(|s| {
            let asks: Vec<_> = (0..2)
                .map(|_| {
                    s.spawn(|| {
                        p.with(|m| {
                            both.wait();
                            m.model_id()
                        })
                        .unwrap()
                    })
                })
                .collect();
            asks.into_iter().map(|a| a.join().unwrap()).collect()
        });
        assert_ne!(ids[0], ids[1]);
        assert_eq!((loads.load(Ordering::SeqCst), p.copies()), (1, 2));
        // One at a time reuses a free copy.
        for _ in 0..3 {
            p.with(|m| m.model_id()).unwrap();
        }
        assert_eq!(p.copies(), 2);
    }

    #[test]
    fn at_the_limit_a_question_waits_for_a_copy() {
        let (p, loads) = pool(1);
        let order = Mutex::new(Vec::new());
        std::thread::scope(|s| {
            for i in 0..4 {
                let (p, order) = (&p, &order);
                s.spawn(move || {
                    p.with(|_| order.lock().unwrap().push(i)).unwrap();
                });
            }
        });
        assert_eq!(order.into_inner().unwrap().len(), 4);
        assert_eq!((loads.load(Ordering::SeqCst), p.copies()), (0, 1));
    }

    #[test]
    fn a_copy_whose_question_panicked_is_replaced_and_a_failed_load_is_an_error() {
        let (p, loads) = pool(1);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            p.with(|_| panic!("inside the model")).unwrap();
        }));
        assert!(r.is_err());
        assert_eq!(p.copies(), 0);
        assert_eq!(p.with(|m| m.model_id()).unwrap(), "numbered:1");
        assert_eq!(loads.load(Ordering::SeqCst), 1);
        let failing = ModelPool::new(
            Box::new(Numbered(0)),
            2,
            Box::new(|| Err(crate::Error::Pool("no memory".into()))),
        );
        // The first copy is busy, so the question inside needs a second one.
        let inner = failing.with(|_| failing.with(|_| ()).unwrap_err()).unwrap();
        assert!(inner.to_string().contains("no memory"), "{inner}");
        assert_eq!(failing.copies(), 1);
    }
}
