//! Binding stream names to code. A [`StreamImpl`] starts one [`Generator`] per input
//! tuple; the adapters give every kind of sampler that shape, with the semantics of
//! PDDLStream's `from_fn`, `from_gen_fn`, `from_test` and `from_sampler`. Arities are
//! part of the adapters' types (`from_fn::<2, 1>`), so they are checked when the
//! problem is built.

use crate::value::Value;

/// The output tuples of one call; none is a failed call.
pub type Outputs = Vec<Vec<Value>>;

/// The running instance of a stream for one input tuple.
pub trait Generator: Send {
    /// The next batch of output tuples. `Err` reports a failure (the call counts as
    /// failed, its message goes to the statistics' errors; the planner carries on).
    fn next(&mut self) -> Result<Outputs, StreamError>;
    /// Whether further calls can produce anything.
    fn exhausted(&self) -> bool;
}

/// Why a stream call failed: the sampler's own error (a `String` converts with `?` or
/// `.into()`).
pub type StreamError = Box<dyn std::error::Error + Send + Sync>;

/// The facts of the `:fluents` predicates in the state the stream is evaluated for.
pub type Fluents = [(String, Vec<Value>)];

/// A stream implementation.
pub trait StreamImpl: Send + Sync {
    /// (inputs, outputs) it takes and produces.
    fn arity(&self) -> (usize, usize);
    /// Starts a generator for `inputs`.
    fn start(&self, inputs: &[Value], fluents: &Fluents) -> Box<dyn Generator>;
}

struct Once(Option<Result<Outputs, StreamError>>);

impl Generator for Once {
    fn next(&mut self) -> Result<Outputs, StreamError> {
        self.0.take().unwrap_or(Ok(Vec::new()))
    }

    fn exhausted(&self) -> bool {
        self.0.is_none()
    }
}

struct FromFn<const I: usize, const O: usize, F>(F);

impl<const I: usize, const O: usize, F> StreamImpl for FromFn<I, O, F>
where
    F: Fn(&[Value; I], &Fluents) -> Option<[Value; O]> + Send + Sync,
{
    fn arity(&self) -> (usize, usize) {
        (I, O)
    }

    fn start(&self, inputs: &[Value], fluents: &Fluents) -> Box<dyn Generator> {
        let result = match <&[Value; I]>::try_from(inputs) {
            Ok(args) => Ok((self.0)(args, fluents)
                .map(|o| vec![o.to_vec()])
                .unwrap_or_default()),
            Err(_) => Err(format!("expected {I} inputs, got {}", inputs.len()).into()),
        };
        Box::new(Once(Some(result)))
    }
}

/// One output tuple or none, then exhausted (PDDLStream's `from_fn`).
pub fn from_fn<const I: usize, const O: usize>(
    f: impl Fn(&[Value; I]) -> Option<[Value; O]> + Send + Sync + 'static,
) -> Box<dyn StreamImpl> {
    Box::new(FromFn::<I, O, _>(move |args: &[Value; I], _: &Fluents| {
        f(args)
    }))
}

/// [`from_fn`] for a stream with `:fluents`: the closure also receives the facts of
/// those predicates in the state of the plan step it is evaluated for (PDDLStream's
/// `fluents=` argument). Only the focused and adaptive algorithms evaluate such
/// streams.
pub fn from_fluent_fn<const I: usize, const O: usize>(
    f: impl Fn(&[Value; I], &Fluents) -> Option<[Value; O]> + Send + Sync + 'static,
) -> Box<dyn StreamImpl> {
    Box::new(FromFn::<I, O, _>(f))
}

/// A boolean test (PDDLStream's `from_test`): success certifies the facts.
pub fn from_test<const I: usize>(
    f: impl Fn(&[Value; I]) -> bool + Send + Sync + 'static,
) -> Box<dyn StreamImpl> {
    from_fn::<I, 0>(move |args| f(args).then_some([]))
}

struct IterGen<It>(It, bool);

impl<It: Iterator<Item = Outputs> + Send> Generator for IterGen<It> {
    fn next(&mut self) -> Result<Outputs, StreamError> {
        match self.0.next() {
            Some(batch) => Ok(batch),
            None => {
                self.1 = true;
                Ok(Vec::new())
            }
        }
    }

    fn exhausted(&self) -> bool {
        self.1
    }
}

struct FromGenFn<const I: usize, const O: usize, F>(F);

impl<const I: usize, const O: usize, F, It> StreamImpl for FromGenFn<I, O, F>
where
    F: Fn(&[Value; I], &Fluents) -> It + Send + Sync,
    It: Iterator<Item = Vec<[Value; O]>> + Send + 'static,
{
    fn arity(&self) -> (usize, usize) {
        (I, O)
    }

    fn start(&self, inputs: &[Value], fluents: &Fluents) -> Box<dyn Generator> {
        match <&[Value; I]>::try_from(inputs) {
            Ok(args) => {
                let it = (self.0)(args, fluents)
                    .map(|batch| batch.into_iter().map(|o| o.to_vec()).collect());
                Box::new(IterGen(it, false))
            }
            Err(_) => Box::new(Once(Some(Err(format!(
                "expected {I} inputs, got {}",
                inputs.len()
            )
            .into())))),
        }
    }
}

/// A generator of output tuples: each call yields the iterator's next batch (zero or
/// more tuples); exhausted when the iterator ends (PDDLStream's `from_gen_fn`).
pub fn from_gen_fn<const I: usize, const O: usize, It>(
    f: impl Fn(&[Value; I]) -> It + Send + Sync + 'static,
) -> Box<dyn StreamImpl>
where
    It: Iterator<Item = Vec<[Value; O]>> + Send + 'static,
{
    Box::new(FromGenFn::<I, O, _>(
        move |args: &[Value; I], _: &Fluents| f(args),
    ))
}

/// [`from_gen_fn`] for a stream with `:fluents` (see [`from_fluent_fn`]).
pub fn from_fluent_gen_fn<const I: usize, const O: usize, It>(
    f: impl Fn(&[Value; I], &Fluents) -> It + Send + Sync + 'static,
) -> Box<dyn StreamImpl>
where
    It: Iterator<Item = Vec<[Value; O]>> + Send + 'static,
{
    Box::new(FromGenFn::<I, O, _>(f))
}

/// A sampler retried up to `max_attempts` times per call, never exhausted
/// (PDDLStream's `from_sampler`). The closure receives the inputs and a running
/// attempt number, from which it derives its randomness deterministically.
pub fn from_sampler<const I: usize, const O: usize>(
    max_attempts: usize,
    f: impl Fn(&[Value; I], u64) -> Option<[Value; O]> + Send + Sync + 'static,
) -> Box<dyn StreamImpl> {
    let f = std::sync::Arc::new(f);
    from_gen_fn::<I, O, _>(move |args: &[Value; I]| {
        let (f, args) = (f.clone(), args.clone());
        let mut attempt = 0u64;
        std::iter::repeat_with(move || {
            for _ in 0..max_attempts.max(1) {
                attempt += 1;
                if let Some(o) = f(&args, attempt) {
                    return vec![o];
                }
            }
            Vec::new()
        })
    })
}

/// A cost function: a non-negative cost for inputs satisfying its domain.
pub type CostFn = Box<dyn Fn(&[Value]) -> f64 + Send + Sync>;

/// An external predicate, optimistically false until evaluated.
pub type PredicateFn = Box<dyn Fn(&[Value]) -> bool + Send + Sync>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_fn_yields_once_then_is_exhausted() {
        let s = from_fn::<1, 1>(|[x]| Some([Value::new(*x.get::<i64>()? + 1)]));
        let mut g = s.start(&[Value::new(1i64)], &[]);
        assert_eq!(g.next().unwrap(), vec![vec![Value::new(2i64)]]);
        assert!(g.exhausted());
        assert!(g.next().unwrap().is_empty());
        assert!(s.start(&[], &[]).next().is_err());
    }

    #[test]
    fn samplers_retry_and_never_exhaust() {
        let s = from_sampler::<0, 1>(3, |_, attempt| {
            (attempt % 3 == 0).then(|| [Value::new(attempt)])
        });
        let mut g = s.start(&[], &[]);
        assert_eq!(g.next().unwrap(), vec![vec![Value::new(3u64)]]);
        assert_eq!(g.next().unwrap(), vec![vec![Value::new(6u64)]]);
        assert!(!g.exhausted());
    }

    #[test]
    fn tests_certify_with_empty_outputs() {
        let t = from_test::<1>(|[x]| x.get::<i64>() == Some(&4));
        assert_eq!(t.arity(), (1, 0));
        assert_eq!(
            t.start(&[Value::new(4i64)], &[]).next().unwrap(),
            vec![Vec::<Value>::new()]
        );
        assert!(t.start(&[Value::new(5i64)], &[]).next().unwrap().is_empty());
    }
}
