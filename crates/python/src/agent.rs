//! The CoCo-TAMP agent from Python: households and episodes as Python objects (the
//! JSON of `cocotamp household` and of a study's records, read by `json.loads`).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::BTreeMap;

fn err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn setup_and_layout(setup: &str, layout: &str) -> PyResult<(agent::Setup, world::Layout)> {
    Ok((
        agent::Setup::parse(setup).map_err(err)?,
        world::Layout::parse(layout).map_err(err)?,
    ))
}

/// The household of `layout` and `seed` in `setup`, as JSON text.
#[pyfunction]
#[pyo3(signature = (layout="6/12", seed=0, setup="paper"))]
pub fn household_json(layout: &str, seed: u64, setup: &str) -> PyResult<String> {
    let (s, l) = setup_and_layout(setup, layout)?;
    Ok(cocotamp::household(s, l, seed).map_err(err)?.to_json())
}

/// One episode, as JSON text of its record.
#[pyfunction]
#[pyo3(signature = (layout="6/12", seed=0, method="baseline", setup="paper", episode_seed=None,
    max_replans=None, overrides=BTreeMap::new(), model=None, server=None, offline=false))]
#[allow(clippy::too_many_arguments)]
pub fn episode_json(
    py: Python<'_>,
    layout: &str,
    seed: u64,
    method: &str,
    setup: &str,
    episode_seed: Option<u64>,
    max_replans: Option<usize>,
    overrides: BTreeMap<String, String>,
    model: Option<String>,
    server: Option<String>,
    offline: bool,
) -> PyResult<String> {
    let (s, l) = setup_and_layout(setup, layout)?;
    let mut o = experiments::Overrides::default();
    for (k, v) in &overrides {
        o.set(&format!("{k}={v}")).map_err(err)?;
    }
    let request = cocotamp::Request {
        setup: s,
        layout: l,
        seed,
        episode_seed: episode_seed.unwrap_or(seed),
        method: cocotamp::parse_method(method).map_err(err)?,
        max_replans,
        overrides: o,
        backend: cocotamp::BackendSpec {
            model: model.map(Into::into),
            server,
            offline,
            ..cocotamp::BackendSpec::default()
        },
    };
    let record = py.allow_threads(|| cocotamp::play(&request)).map_err(err)?;
    Ok(record.to_string())
}

/// The method names `episode` accepts.
#[pyfunction]
pub fn methods() -> Vec<String> {
    cocotamp::methods().into_iter().map(|m| m.name).collect()
}
