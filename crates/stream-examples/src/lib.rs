//! Example stream problems, each a real `domain.pddl` and `stream.pddl` (in `pddl/`)
//! with Rust stream implementations, runnable as `cocotamp example NAME`.

mod blocks;
mod continuous_tamp;
mod discrete_tamp;
mod search;

use streams::{StreamMap, StreamProblem};

/// A built example: the problem and its stream bindings.
pub struct Example {
    /// The problem.
    pub problem: StreamProblem,
    /// The bindings.
    pub map: StreamMap,
}

/// An example's name, description and builder (from a seed).
pub struct Entry {
    /// Name on the command line.
    pub name: &'static str,
    /// One line about it.
    pub about: &'static str,
    /// Builds it.
    pub build: fn(u64) -> Example,
    /// Whether it has a plan (one variant is unsolvable on purpose).
    pub solvable: bool,
}

/// Every example.
pub const EXAMPLES: &[Entry] = &[
    Entry { name: "blocks", about: "blocksworld whose stacking relation is certified by a trivial test stream", build: blocks::build, solvable: true },
    Entry { name: "discrete-tamp", about: "discrete TAMP on a 6 × 3 grid: reach configurations, motions and collision tests as streams; the block on the goal cell must be moved first", build: discrete_tamp::build, solvable: true },
    Entry { name: "continuous-tamp", about: "continuous 2-D TAMP: sampled placements, IK, straight and lifted motions, placement and swept-motion collision tests; the block in the goal region must be moved first", build: continuous_tamp::build, solvable: true },
    Entry { name: "continuous-tamp-narrow", about: "continuous-tamp with a red region too narrow for block a: unsolvable, to show the diagnostics", build: continuous_tamp::build_narrow, solvable: false },
    Entry { name: "search", about: "find an object in an uncertain room: detect costs 1/p, sampled viewpoints, move costs 1 + distance", build: search::build, solvable: true },
];

/// The example called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    EXAMPLES.iter().find(|e| e.name == name)
}

fn parse(domain: &str, streams: &str, name: &str) -> (pddl::Domain, pddl::StreamFile) {
    let d = pddl::parse_domain(&pddl::Source::new(format!("{name}/domain.pddl"), domain))
        .expect("shipped domain parses");
    let s = pddl::parse_streams(
        &pddl::Source::new(format!("{name}/stream.pddl"), streams),
        &d,
    )
    .expect("shipped streams parse");
    (d, s)
}
