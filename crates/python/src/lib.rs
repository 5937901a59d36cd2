//! Python bindings of the stream planner: the `_cocotamp` extension module under the
//! `cocotamp.pddlstream` package (python/cocotamp), which mirrors PDDLStream's API.
//!
//! Values are the user's own Python objects. Two values are the same object when
//! they are the same Python object, or when both are hashable, hash alike and compare
//! equal (PDDLStream's semantics; numpy arrays and other unhashable values are kept
//! by identity). Streams, cost functions and external predicates run under the GIL;
//! the search runs without it. An exception in a stream is reported, with its Python
//! traceback and the stream's inputs, as a failed call (the planner carries on).
//!
//! The agent is there too: households and episodes of any method and setup, as the
//! JSON the command line writes (`cocotamp.agent` reads it into Python objects).

mod agent;
mod convert;
mod value;

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::time::Duration;
use streams::{Options, Outcome, StreamMap, StreamProblem};

pub use value::PyValue;

/// A plan as Python sees it: `[(action, (value, …))]`.
pub type Steps = Vec<(String, Py<PyTuple>)>;

/// `solve`'s answer: the plan (none if not found), its cost, and the statistics.
pub type Answer = (Option<Steps>, f64, Py<PyDict>);

/// Solves a stream problem given as PDDLStream gives it (see the Python package's
/// `cocotamp.pddlstream.algorithms.meta.solve` for the arguments' meaning).
#[pyfunction]
#[pyo3(signature = (domain, stream, init, goal, constants, stream_map, algorithm="adaptive",
    max_time=60.0, success_cost=f64::INFINITY, max_complexity=20, initial_complexity=0,
    hierarchy=Vec::new(), eager=Vec::new(), verbose=false, unit_costs=false))]
#[allow(clippy::too_many_arguments)]
fn solve(
    py: Python<'_>,
    domain: &str,
    stream: &str,
    init: Vec<Bound<'_, PyTuple>>,
    goal: Bound<'_, PyAny>,
    constants: Bound<'_, PyDict>,
    stream_map: Bound<'_, PyDict>,
    algorithm: &str,
    max_time: f64,
    success_cost: f64,
    max_complexity: u32,
    initial_complexity: u32,
    hierarchy: Vec<Vec<String>>,
    eager: Vec<String>,
    verbose: bool,
    unit_costs: bool,
) -> PyResult<Answer> {
    let parse_err = |e: pddl::ParseError| PyValueError::new_err(e.to_string());
    // PDDLStream's own files rely on its reader's leniency (undeclared
    // predicates, an undeclared total-cost), so Python reads that dialect.
    let (mut d, s) = pddl::parse_pddlstream(
        &pddl::Source::new("domain.pddl", domain),
        &pddl::Source::new("stream.pddl", stream),
    )
    .map_err(parse_err)?;
    if unit_costs {
        d.strip_costs();
    }
    let map = convert::stream_map(&s, &stream_map, &eager)?;
    let mut problem = StreamProblem::new(d, s);
    convert::constants(&mut problem, &constants)?;
    convert::init(&mut problem, &init)?;
    let g = convert::formula(&mut problem, &goal)?;
    problem.goal(g);
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(PyValueError::new_err(format!(
            "max_time must be a positive number of seconds, got {max_time}"
        )));
    }
    let options = Options {
        time_limit: Duration::from_secs_f64(max_time.min(1e6)),
        success_cost,
        max_level: max_complexity,
        initial_level: initial_complexity,
        hierarchy: hierarchy
            .iter()
            .map(|l| {
                let names: Vec<&str> = l.iter().map(String::as_str).collect();
                planner::Layer::positive(&names)
            })
            .collect(),
        verbose,
        ..Options::default()
    };
    let report = run(py, algorithm, &mut problem, &map, &options)?;
    if let Some(e) = py.check_signals().err() {
        return Err(e);
    }
    let stats = convert::stats(py, &report.stats)?;
    match report.outcome {
        Outcome::Solved(plan) => {
            let steps = convert::plan(py, &problem, &plan)?;
            Ok((Some(steps), plan.cost, stats))
        }
        _ => Ok((None, f64::INFINITY, stats)),
    }
}

/// Runs `algorithm` without the GIL (streams take it back when they are called).
fn run(
    py: Python<'_>,
    algorithm: &str,
    problem: &mut StreamProblem,
    map: &StreamMap,
    options: &Options,
) -> PyResult<streams::Report> {
    let algorithm: streams::Algorithm = algorithm.parse().map_err(PyValueError::new_err)?;
    let result = py.allow_threads(|| algorithm.solve(problem, map, options));
    if value::interrupted() {
        return Err(PyKeyboardInterrupt::new_err("the solve was interrupted"));
    }
    result.map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The extension module.
#[pymodule]
fn _cocotamp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(agent::household_json, m)?)?;
    m.add_function(wrap_pyfunction!(agent::episode_json, m)?)?;
    m.add_function(wrap_pyfunction!(agent::methods, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
