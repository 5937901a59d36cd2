//! A time limit that the planner's set-up phases (grounding, the delete relaxation,
//! landmark generation) check often and cheaply, so that a `--time-limit` holds over
//! a whole run and not only over the search's expansions.

use std::cell::Cell;
use std::time::Instant;

/// A time limit that is cheap to check often: it reads the clock every 1024th check.
#[derive(Default)]
pub(crate) struct Deadline {
    /// When the limit passes; `None`: never.
    pub(crate) at: Option<Instant>,
    checks: Cell<u32>,
    passed: Cell<bool>,
}

impl Deadline {
    /// A deadline at `at` (none: never).
    pub(crate) fn new(at: Option<Instant>) -> Self {
        Deadline {
            at,
            ..Deadline::default()
        }
    }

    /// Whether the limit has passed (as of the last look at the clock).
    pub(crate) fn passed(&self) -> bool {
        if self.passed.get() {
            return true;
        }
        let Some(at) = self.at else {
            return false;
        };
        let n = self.checks.get().wrapping_add(1);
        self.checks.set(n);
        if n.is_multiple_of(1024) && Instant::now() >= at {
            self.passed.set(true);
        }
        self.passed.get()
    }

    /// Whether the limit has passed, reading the clock now.
    pub(crate) fn passed_now(&self) -> bool {
        if self.at.is_some_and(|at| Instant::now() >= at) {
            self.passed.set(true);
        }
        self.passed.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_deadline_never_passes_and_a_past_one_passes_within_1024_checks() {
        let never = Deadline::new(None);
        assert!((0..5000).all(|_| !never.passed()));
        assert!(!never.passed_now());
        let past = Deadline::new(Some(Instant::now()));
        assert!((0..1024).any(|_| past.passed()));
        assert!(past.passed() && past.passed_now());
        let later = Deadline::new(Instant::now().checked_add(std::time::Duration::from_secs(3600)));
        assert!((0..5000).all(|_| !later.passed()) && !later.passed_now());
    }
}
