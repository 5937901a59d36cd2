//! Informational lines on standard error, which `-q` / `--quiet` silences (errors and
//! warnings are always printed), and detail lines that `-v` / `--verbose` adds.

use std::sync::atomic::{AtomicBool, Ordering};

static QUIET: AtomicBool = AtomicBool::new(false);
static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Whether human-readable results go to standard error (a command whose standard
/// output carries JSON: `run --json`).
static HUMAN_TO_STDERR: AtomicBool = AtomicBool::new(false);

/// Sends [`human!`](crate::human)(crate::human) lines to standard error from now on.
pub fn human_to_stderr() {
    HUMAN_TO_STDERR.store(true, Ordering::Relaxed);
}

/// Whether [`human!`](crate::human)(crate::human) lines go to standard error.
pub fn human_on_stderr() -> bool {
    HUMAN_TO_STDERR.load(Ordering::Relaxed)
}

/// A human-readable result line: `println!`, or `eprintln!` when standard output
/// carries JSON.
#[macro_export]
macro_rules! human {
    ($($t:tt)*) => {
        if $crate::say::human_on_stderr() {
            eprintln!($($t)*);
        } else {
            println!($($t)*);
        }
    };
}

/// Silences [`note!`](crate::note) lines (and progress) from now on.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Turns on [`detail!`](crate::detail) lines (`-v`).
pub fn set_verbose(verbose: bool) {
    VERBOSE.store(verbose, Ordering::Relaxed);
}

/// Whether `-v` was given.
pub fn verbose() -> bool {
    VERBOSE.load(Ordering::Relaxed)
}

/// `eprintln!` when `-v` was given.
#[macro_export]
macro_rules! detail {
    ($($t:tt)*) => {
        if $crate::say::verbose() {
            eprintln!($($t)*);
        }
    };
}

/// Sends the libraries' `tracing` events to standard error: those `RUST_LOG` selects
/// (`RUST_LOG=planner=debug,streams=debug`, as `env_logger` and `tracing` users
/// write it), else with `-v` the informational ones (`info`), else none.
pub fn init_logging(verbose: bool) {
    use tracing_subscriber::EnvFilter;
    let filter = match std::env::var("RUST_LOG") {
        Ok(spec) if !spec.trim().is_empty() => match EnvFilter::try_new(&spec) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("warning: RUST_LOG={spec:?} is not a filter ({e}); logging off");
                return;
            }
        },
        _ if verbose => EnvFilter::new("info"),
        _ => return,
    };
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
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

/// A language model loaded with `load` whose progress is shown on standard error
/// (a redrawn line on a terminal, plain lines in a log, nothing with `-q`).
pub fn watched_model(
    load: impl FnOnce() -> anyhow::Result<cocotamp::Model>,
) -> anyhow::Result<cocotamp::Watched> {
    use cocotamp::{Audience, Notice};
    use std::io::IsTerminal;
    let audience = match (quiet(), std::io::stderr().is_terminal()) {
        (true, _) => Audience::Nobody,
        (false, true) => Audience::Terminal,
        (false, false) => Audience::Log,
    };
    let say = |n: Notice| match n {
        Notice::Redraw(line) => {
            eprint!("\r{line}   ");
            let _ = std::io::Write::flush(&mut std::io::stderr());
        }
        Notice::Last(line) => eprintln!("\r{line}   "),
        Notice::Line(line) => eprintln!("{line}"),
    };
    cocotamp::Watched::load(load, audience, std::sync::Arc::new(say))
}
