//! `cocotamp`: task and motion planning under partial observability.
//!
//! Exit codes (documented in the README):
//! 0 success; 1 internal error (a bug); 2 input error (bad file, bad flag, bad
//! value); 10 proven unsolvable; 11 budget exhausted (time, expansions or memory);
//! 12 a plan failed validation; 13 an episode ran and failed; 130 interrupted.

mod belief_plots;
mod ceiling;
mod example;
mod experiment;
mod household;
mod housekeep;
mod llm;
mod output;
mod plan;
mod render;
mod run;
mod say;
mod solve;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// The planner allocates many small sets and vectors per replan; with mimalloc an
/// 8/32 episode takes about a quarter less time than with the system allocator
/// (BENCHMARKS.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Turns transparent huge pages off for this process. mimalloc asks for them on its
/// arenas, and every fresh 2 MiB page touched is zeroed by the kernel: with them,
/// loading the embedded Qwen took 20 s of kernel time and an 8/32 episode spent an
/// eighth of its CPU there; without them 1 s and 2 % (BENCHMARKS.md, session 13).
fn no_transparent_huge_pages() {
    #[cfg(target_os = "linux")]
    if let Err(e) = nix::sys::prctl::set_thp_disable(true) {
        eprintln!("note: could not turn transparent huge pages off ({e}); planning is slower");
    }
}

/// Process exit codes.
pub mod exit {
    /// Success.
    pub const OK: u8 = 0;
    /// An unexpected internal error: a bug (a panic).
    pub const INTERNAL: u8 = 1;
    /// Bad input: unreadable or malformed files, bad arguments.
    pub const INPUT: u8 = 2;
    /// The task is proven unsolvable.
    pub const UNSOLVABLE: u8 = 10;
    /// A time, expansion or memory budget ran out.
    pub const BUDGET: u8 = 11;
    /// A plan failed validation.
    pub const INVALID_PLAN: u8 = 12;
    /// An episode ran and did not succeed (`run`).
    pub const EPISODE_FAILED: u8 = 13;
    /// Interrupted (Ctrl-C); the work done so far is kept.
    pub const INTERRUPTED: u8 = 130;
}

#[derive(Parser)]
#[command(
    name = "cocotamp",
    version = cocotamp::VERSION,
    about = "Task and motion planning under partial observability, guided by common sense from language models"
)]
struct Cli {
    /// Print only results, warnings and errors: no progress, no statistics, no notes
    /// of what was written.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Print more detail: for `run`, each step's pose, look, objects seen and the
    /// belief's likeliest surfaces; for `plan`, the search configuration; for `example`
    /// and `solve`, the searches and the sampling between them.
    #[arg(short, long, global = true, conflicts_with = "quiet")]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a PDDL problem with the classical planner.
    Plan(plan::PlanArgs),
    /// Check a plan against a domain and problem.
    Validate(plan::ValidateArgs),
    /// List the planner's search presets.
    Presets,
    /// Run an example of the stream planner (`cocotamp example list` lists them).
    Example(example::ExampleArgs),
    /// Solve a stream problem from files: domain, stream file, problem, and a program
    /// of yours (any language, e.g. Python) that implements the streams.
    Solve(Box<solve::SolveArgs>),
    /// Generate a household from (layout, seed) and print or save it.
    Household(household::HouseholdArgs),
    /// Draw a household top-down (PNG or SVG).
    Render(render::RenderArgs),
    /// Show the Housekeep placement values of an object (in a room).
    Housekeep(housekeep::HousekeepArgs),
    /// Run one episode of the agent in a generated household.
    Run(run::RunArgs),
    /// Run a study: layouts × methods × problems, resumable, shardable.
    Experiment(Box<experiment::ExperimentArgs>),
    /// Tables and plots of one or more results folders.
    Report(experiment::ReportArgs),
    /// Combine the shard folders of one study, checking duplicates and gaps.
    Merge(experiment::MergeArgs),
    /// Write a self-contained HTML replay of an episode record (or two, side by side).
    View(view::ViewArgs),
    /// Ask a language model: priors, descriptions, toggler, evaluation, serving.
    Llm(llm::LlmArgs),
    /// How much a prior could know: the true surface's rank under the generator's
    /// odds, the oracle prior and a uniform belief, per layout and placement values.
    Ceiling(ceiling::CeilingArgs),
    /// Draw the belief model's figures (co-location factors, particles after a failed detect).
    BeliefPlots(belief_plots::PlotArgs),
    /// Print a shell completion script, e.g. `cocotamp completions bash >
    /// ~/.local/share/bash-completion/completions/cocotamp`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// An image path whose extension names a format we write (`.png`, `.svg`, or none),
/// checked when the flag is parsed, before anything runs.
pub fn image_path(s: &str) -> Result<std::path::PathBuf, String> {
    let p = std::path::PathBuf::from(s);
    canvas::format_of(&p).map(|_| p)
}

/// A time limit in seconds: a positive, finite number of at most a million (a day is
/// 86 400).
pub fn seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v <= 1e6 {
        Ok(v)
    } else {
        Err(format!(
            "`{s}`: a time limit must be above 0 and at most 1000000 seconds"
        ))
    }
}

/// Ends quietly when standard output is closed early (`cocotamp ... | head`), as
/// command-line tools do, instead of reporting a panic.
fn exit_quietly_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied());
        if msg.is_some_and(|m| m.contains("Broken pipe")) {
            std::process::exit(0);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    no_transparent_huge_pages();
    exit_quietly_on_broken_pipe();
    let cli = Cli::parse();
    say::set_quiet(cli.quiet);
    say::set_verbose(cli.verbose);
    say::init_logging(cli.verbose);
    // A panic is a bug: it is printed by the hook and ends in the internal code.
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dispatch(cli))) {
        Ok(Ok(code)) => ExitCode::from(code),
        Ok(Err(e)) => {
            // Standard output closed early (`cocotamp plan … -o - | head`): quietly.
            let broken_pipe = e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if broken_pipe {
                return ExitCode::SUCCESS;
            }
            // Every error that reaches here is about what the user gave: a file, a
            // flag, a value, a model or server that cannot answer.
            eprintln!("error: {e:#}");
            ExitCode::from(exit::INPUT)
        }
        Err(_) => {
            eprintln!(
                "error: internal error (a bug in cocotamp; please report it with the command)"
            );
            ExitCode::from(exit::INTERNAL)
        }
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<u8> {
    match cli.command {
        Command::Plan(args) => plan::plan(args),
        Command::Validate(args) => plan::validate(args),
        Command::BeliefPlots(args) => belief_plots::run(args),
        Command::Ceiling(args) => ceiling::run(args),
        Command::Example(args) => example::run(args),
        Command::Solve(args) => solve::run(*args),
        Command::Housekeep(args) => housekeep::run(args),
        Command::Household(args) => household::run(args),
        Command::Render(args) => render::run(args),
        Command::Llm(args) => llm::run(args),
        Command::Run(args) => run::run(args),
        Command::Experiment(args) => experiment::run(*args),
        Command::Report(args) => experiment::report(args),
        Command::Merge(args) => experiment::merge(args),
        Command::View(args) => view::run(args),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            clap_complete::generate(shell, &mut cmd, "cocotamp", &mut std::io::stdout());
            Ok(exit::OK)
        }
        Command::Presets => {
            for (name, about) in planner::PRESETS {
                println!("{name:16} {about}");
            }
            Ok(exit::OK)
        }
    }
}

#[cfg(test)]
mod tests {
    /// Clap's own consistency checks (in release builds it does not run them): no two
    /// arguments of a command share a name or a short flag, the global `-q` included.
    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
