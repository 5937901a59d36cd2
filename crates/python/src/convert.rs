//! Python's side of a problem into the planner's, and the plan back: stream maps,
//! constants, initial facts, goal formulas, plans and statistics.

use crate::value::{describe, to_python, PyStream, PyValue};
use pddl::ast::{Atom, Formula, Term};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use streams::{ObjectId, Plan, StreamMap, StreamProblem, Value};

/// The entry of `map` for `name`, compared without case (PDDL names are).
fn entry<'py>(map: &Bound<'py, PyDict>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    for (k, v) in map.iter() {
        if k.extract::<String>()
            .is_ok_and(|k| k.eq_ignore_ascii_case(name))
        {
            return Ok(Some(v));
        }
    }
    Ok(None)
}

fn missing(kind: &str, name: &str) -> PyErr {
    PyValueError::new_err(format!(
        "the stream file's {kind} `{name}` has no entry in stream_map"
    ))
}

/// Calls a Python cost function or predicate with `args`; an exception is printed
/// with its traceback, and the call counts as `failed`.
fn call<T>(f: &Py<PyAny>, args: &[Value], what: &str, failed: T) -> T
where
    T: for<'py> FromPyObject<'py>,
{
    Python::with_gil(|py| {
        let values: Vec<Py<PyAny>> = args.iter().map(|v| to_python(py, v)).collect();
        let result = PyTuple::new(py, values)
            .and_then(|t| f.call1(py, t))
            .and_then(|r| r.extract::<T>(py));
        result.unwrap_or_else(|e| {
            eprintln!("{what} raised: {}", describe(py, &e));
            failed
        })
    })
}

/// The stream map: every stream, function and predicate of the stream file bound to
/// its entry.
pub fn stream_map(
    file: &pddl::StreamFile,
    map: &Bound<'_, PyDict>,
    eager: &[String],
) -> PyResult<StreamMap> {
    let mut m = StreamMap::new();
    for s in &file.streams {
        let f = match &s.optimizer {
            None => entry(map, &s.name)?.ok_or_else(|| missing("stream", &s.name))?,
            Some(o) => component(s, entry(map, o)?.ok_or_else(|| missing("optimizer", o))?)?,
        };
        let imp = PyStream {
            f: f.unbind(),
            arity: (s.inputs.len(), s.outputs.len()),
            fluent: !s.fluents.is_empty(),
        };
        m = m.stream(&s.name, Box::new(imp));
    }
    for d in &file.functions {
        let f = entry(map, &d.name)?.ok_or_else(|| missing("function", &d.name))?;
        let (f, what) = (f.unbind(), format!("function {}", d.name));
        m = m.function(&d.name, move |args| call(&f, args, &what, f64::INFINITY));
    }
    for d in &file.predicates {
        let f = entry(map, &d.name)?.ok_or_else(|| missing("predicate", &d.name))?;
        let (f, what) = (f.unbind(), format!("predicate {}", d.name));
        m = m.predicate(&d.name, move |args| call(&f, args, &what, false));
    }
    for e in eager {
        m = m.eager(e);
    }
    Ok(m)
}

/// The list generator function of optimizer component `s` over its optimizer's
/// `procedure` (`cocotamp.pddlstream.language.optimizer.component`).
fn component<'py>(
    s: &pddl::StreamDecl,
    procedure: Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = procedure.py();
    let term = |t: &Term| match t {
        Term::Var(v) | Term::Const(v) => v.clone(),
    };
    let facts: Vec<Bound<'py, PyTuple>> = s
        .certified
        .iter()
        .map(|a| {
            let items: Vec<String> = std::iter::once(a.predicate.clone())
                .chain(a.args.iter().map(term))
                .collect();
            PyTuple::new(py, items)
        })
        .collect::<PyResult<_>>()?;
    py.import("cocotamp.pddlstream.language.optimizer")?
        .getattr("component")?
        .call1((procedure, s.inputs.clone(), s.outputs.clone(), facts))
}

/// Gives the domain's constants their values (`constant_map`: name → value).
pub fn constants(p: &mut StreamProblem, constants: &Bound<'_, PyDict>) -> PyResult<()> {
    for (k, v) in constants.iter() {
        let name: String = k.extract()?;
        p.constant(&name, PyValue::wrap(&v));
    }
    Ok(())
}

/// The object holding `v`: an existing one, or a new one named after `v` when it
/// is a string that makes a PDDL name, else `o<N>`.
fn object(p: &mut StreamProblem, v: &Bound<'_, PyAny>) -> ObjectId {
    let name = v
        .downcast::<PyString>()
        .ok()
        .map(|s| s.to_string().to_lowercase())
        .filter(|s| {
            s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
                && p.objects.by_name(s).is_none()
        })
        .unwrap_or_else(|| format!("o{}", p.objects.len()));
    p.object(&name, PyValue::wrap(v))
}

/// Adds the initial facts: tuples `(predicate, value, …)`.
pub fn init(p: &mut StreamProblem, init: &[Bound<'_, PyTuple>]) -> PyResult<()> {
    for (i, fact) in init.iter().enumerate() {
        let items: Vec<Bound<'_, PyAny>> = fact.iter().collect();
        let Some((head, args)) = items.split_first() else {
            return Err(PyValueError::new_err(format!(
                "init[{i}] is an empty tuple"
            )));
        };
        let pred: String = head.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "init[{i}]: the first item must be the predicate's name"
            ))
        })?;
        if pred == "=" {
            // Function values (`Equal((TOTAL_COST,), 0)`): total-cost starts at 0.
            continue;
        }
        let ids: Vec<ObjectId> = args.iter().map(|a| object(p, a)).collect();
        p.init(&pred, &ids)
            .map_err(|e| PyValueError::new_err(format!("init[{i}] {pred}: {e}")))?;
    }
    Ok(())
}

/// A goal formula: `(predicate, value, …)` atoms under `and`, `or`, `not`, `imply`,
/// `exists` and `forall` (`Exists(["?b"], ("On", "?b", region))`: inside, the strings
/// that name a quantified variable are that variable).
pub fn formula(p: &mut StreamProblem, f: &Bound<'_, PyAny>) -> PyResult<Formula> {
    formula_in(p, f, &mut Vec::new())
}

fn formula_in(
    p: &mut StreamProblem,
    f: &Bound<'_, PyAny>,
    scope: &mut Vec<String>,
) -> PyResult<Formula> {
    let t = f
        .downcast::<PyTuple>()
        .map_err(|_| PyValueError::new_err(format!("a goal formula must be a tuple, got {f}")))?;
    let items: Vec<Bound<'_, PyAny>> = t.iter().collect();
    let Some((head, rest)) = items.split_first() else {
        return Ok(Formula::True);
    };
    let head: String = head.extract()?;
    let sub = |p: &mut StreamProblem, scope: &mut Vec<String>| -> PyResult<Vec<Formula>> {
        rest.iter().map(|x| formula_in(p, x, scope)).collect()
    };
    Ok(match head.to_lowercase().as_str() {
        "and" => Formula::And(sub(p, scope)?),
        "or" => Formula::Or(sub(p, scope)?),
        "not" if rest.len() == 1 => Formula::Not(Box::new(formula_in(p, &rest[0], scope)?)),
        "imply" if rest.len() == 2 => {
            let mut v = sub(p, scope)?;
            let b = v.pop().expect("two");
            Formula::Imply(Box::new(v.pop().expect("two")), Box::new(b))
        }
        q @ ("exists" | "forall") if rest.len() == 2 => {
            let vars = variables(&rest[0], q)?;
            let depth = scope.len();
            scope.extend(vars.iter().map(|v| v.name.clone()));
            let body = formula_in(p, &rest[1], scope);
            scope.truncate(depth);
            let body = Box::new(body?);
            if q == "exists" {
                Formula::Exists(vars, body)
            } else {
                Formula::Forall(vars, body)
            }
        }
        _ => {
            let args = rest
                .iter()
                .map(|a| match a.extract::<String>() {
                    Ok(v) if scope.iter().any(|s| s.eq_ignore_ascii_case(&v)) => {
                        Term::Var(v.to_lowercase())
                    }
                    _ => {
                        let id = object(p, a);
                        Term::Const(p.objects.get(id).name.clone())
                    }
                })
                .collect();
            Formula::Atom(Atom {
                predicate: head.to_lowercase(),
                args,
                span: pddl::Span::default(),
            })
        }
    })
}

/// The variables of a quantifier: `["?b", "?p"]`, each `?name`, untyped (`object`).
fn variables(v: &Bound<'_, PyAny>, q: &str) -> PyResult<Vec<pddl::ast::Typed>> {
    let names: Vec<String> = v.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "`{q}` takes a list of variable names such as [\"?b\"], got {v}"
        ))
    })?;
    names
        .into_iter()
        .map(|n| {
            if n.starts_with('?') && n.len() > 1 {
                Ok(pddl::ast::Typed {
                    name: n.to_lowercase(),
                    types: vec!["object".into()],
                    span: pddl::Span::default(),
                })
            } else {
                Err(PyValueError::new_err(format!(
                    "`{q}`: a variable is written `?name`, got {n:?}"
                )))
            }
        })
        .collect()
}

/// The plan as `[(action, (value, …))]` of the user's objects.
pub fn plan(py: Python<'_>, p: &StreamProblem, plan: &Plan) -> PyResult<crate::Steps> {
    plan.steps
        .iter()
        .map(|s| {
            let args: Vec<Py<PyAny>> = s
                .args
                .iter()
                .map(|&o| to_python(py, &p.objects.get(o).value))
                .collect();
            Ok((s.action.clone(), PyTuple::new(py, args)?.unbind()))
        })
        .collect()
}

/// The solve's counters, for `evaluations`' place in PDDLStream's answer.
pub fn stats(py: Python<'_>, s: &streams::Stats) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    d.set_item("levels", s.levels)?;
    d.set_item("searches", s.searches)?;
    d.set_item("search_time", s.search_time.as_secs_f64())?;
    let calls = PyDict::new(py);
    for (name, (n, failed)) in &s.calls {
        calls.set_item(name, (n, failed))?;
    }
    d.set_item("calls", calls)?;
    d.set_item("errors", s.errors.clone())?;
    d.set_item("blocked_by", s.blocked_by.clone())?;
    d.set_item("unreachable_goals", s.unreachable_goals.clone())?;
    d.set_item("summary", s.to_string())?;
    Ok(d.unbind())
}
