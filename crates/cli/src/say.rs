//! Informational lines on standard error, which `-q` / `--quiet` silences (errors and
//! warnings are always printed).

use std::sync::atomic::{AtomicBool, Ordering};

static QUIET: AtomicBool = AtomicBool::new(false);

/// Silences [`note!`] lines (and progress) from now on.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether `-q` was given.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// `eprintln!` unless `-q` was given.
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {
        if !$crate::say::quiet() {
            eprintln!($($t)*);
        }
    };
}

/// `eprint!` unless `-q` was given.
#[macro_export]
macro_rules! note_inline {
    ($($t:tt)*) => {
        if !$crate::say::quiet() {
            eprint!($($t)*);
        }
    };
}
