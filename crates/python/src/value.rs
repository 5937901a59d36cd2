//! Python objects as stream values, and Python callables as streams.

use pyo3::prelude::*;
use pyo3::types::{PyIterator, PyTuple};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicBool, Ordering};
use streams::{Fluents, Generator, Outputs, StreamImpl, Value};

/// Set when Ctrl-C arrived during a stream call: the solve stops with
/// `KeyboardInterrupt` once the planner returns.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether a stream call saw Ctrl-C since the last solve began (and clears it).
pub fn interrupted() -> bool {
    INTERRUPTED.swap(false, Ordering::SeqCst)
}

/// A Python object held as a stream value.
pub struct PyValue {
    obj: Py<PyAny>,
    hash: u64,
    by_identity: bool,
    repr: String,
}

impl PyValue {
    /// Wraps `obj`: by its hash and equality when hashable, else by identity.
    pub fn wrap(obj: &Bound<'_, PyAny>) -> Value {
        let (hash, by_identity) = match obj.hash() {
            Ok(h) => (h as u64, false),
            Err(_) => (obj.as_ptr() as u64, true),
        };
        let mut repr = obj
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "<object>".into());
        if repr.len() > 80 {
            let cut = (0..=77)
                .rev()
                .find(|&i| repr.is_char_boundary(i))
                .unwrap_or(0);
            repr.truncate(cut);
            repr.push_str("...");
        }
        Value::new(PyValue {
            obj: obj.clone().unbind(),
            hash,
            by_identity,
            repr,
        })
    }

    /// The Python object.
    pub fn object(&self, py: Python<'_>) -> Py<PyAny> {
        self.obj.clone_ref(py)
    }
}

impl PartialEq for PyValue {
    fn eq(&self, other: &Self) -> bool {
        if self.obj.as_ptr() == other.obj.as_ptr() {
            return true;
        }
        if self.by_identity || other.by_identity || self.hash != other.hash {
            return false;
        }
        Python::with_gil(|py| self.obj.bind(py).eq(other.obj.bind(py)).unwrap_or(false))
    }
}

impl Eq for PyValue {}

impl Hash for PyValue {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash);
    }
}

impl std::fmt::Debug for PyValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.repr)
    }
}

/// The Python object behind a value (values the planner made from other sources
/// are given to Python as their debug text).
pub fn to_python(py: Python<'_>, v: &Value) -> Py<PyAny> {
    match v.get::<PyValue>() {
        Some(p) => p.object(py),
        None => format!("{v:?}")
            .into_pyobject(py)
            .expect("strings convert")
            .into_any()
            .unbind(),
    }
}

/// A Python error as text, with its traceback.
pub fn describe(py: Python<'_>, e: &PyErr) -> String {
    if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
        INTERRUPTED.store(true, Ordering::SeqCst);
    }
    let trace = e
        .traceback(py)
        .and_then(|t| t.format().ok())
        .unwrap_or_default();
    format!("{trace}{e}")
}

/// A stream whose calls go to a Python "list generator function": called with the
/// input values, it returns an iterator whose items are lists of output tuples (the
/// Python package turns `from_gen_fn`, `from_fn`, `from_test`, … into this form).
pub struct PyStream {
    /// The callable.
    pub f: Py<PyAny>,
    /// (inputs, outputs), from the stream file.
    pub arity: (usize, usize),
    /// Whether the stream declares `:fluents`: then, as in PDDLStream, it is called
    /// with `fluents=[(predicate, value, …), …]`, the fluent facts of the plan step
    /// it serves.
    pub fluent: bool,
}

impl StreamImpl for PyStream {
    fn arity(&self) -> (usize, usize) {
        self.arity
    }

    fn start(&self, inputs: &[Value], fluents: &Fluents) -> Box<dyn Generator> {
        Box::new(PyGenerator {
            f: Python::with_gil(|py| self.f.clone_ref(py)),
            inputs: inputs.to_vec(),
            fluents: self.fluent.then(|| fluents.to_vec()),
            outputs: self.arity.1,
            it: None,
            done: false,
        })
    }
}

struct PyGenerator {
    f: Py<PyAny>,
    inputs: Vec<Value>,
    fluents: Option<Vec<(String, Vec<Value>)>>,
    outputs: usize,
    it: Option<Py<PyIterator>>,
    done: bool,
}

impl PyGenerator {
    fn step(&mut self, py: Python<'_>) -> PyResult<Outputs> {
        if self.it.is_none() {
            let args: Vec<Py<PyAny>> = self.inputs.iter().map(|v| to_python(py, v)).collect();
            let args = PyTuple::new(py, args)?;
            let r = match &self.fluents {
                None => self.f.call1(py, args)?,
                Some(facts) => {
                    let kwargs = pyo3::types::PyDict::new(py);
                    kwargs.set_item("fluents", fluent_list(py, facts)?)?;
                    self.f.call(py, args, Some(&kwargs))?
                }
            };
            self.it = Some(r.bind(py).try_iter()?.unbind());
        }
        let it = self.it.as_ref().expect("started").bind(py).clone();
        let Some(batch) = it.into_iter().next() else {
            self.done = true;
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        for tuple in batch?.try_iter()? {
            let tuple = tuple?;
            let values: Vec<Value> = tuple
                .try_iter()?
                .map(|v| v.map(|v| PyValue::wrap(&v)))
                .collect::<PyResult<_>>()?;
            if values.len() != self.outputs {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "an output tuple of {} value(s); the stream declares {}",
                    values.len(),
                    self.outputs
                )));
            }
            out.push(values);
        }
        Ok(out)
    }
}

/// Fluent facts as PDDLStream gives them: a list of `(predicate, value, …)` tuples.
fn fluent_list<'py>(
    py: Python<'py>,
    facts: &[(String, Vec<Value>)],
) -> PyResult<Bound<'py, pyo3::types::PyList>> {
    let tuples = facts
        .iter()
        .map(|(name, args)| {
            let mut items: Vec<Py<PyAny>> =
                vec![name.clone().into_pyobject(py)?.into_any().unbind()];
            items.extend(args.iter().map(|v| to_python(py, v)));
            PyTuple::new(py, items)
        })
        .collect::<PyResult<Vec<_>>>()?;
    pyo3::types::PyList::new(py, tuples)
}

impl Generator for PyGenerator {
    fn next(&mut self) -> Result<Outputs, streams::StreamError> {
        Python::with_gil(|py| {
            self.step(py).map_err(|e| {
                self.done = true;
                describe(py, &e).into()
            })
        })
    }

    fn exhausted(&self) -> bool {
        self.done
    }
}
