//! The map from the stream file's names to code, checked as a whole before any search.

use crate::sampler::{CostFn, PredicateFn, StreamImpl};
use pddl::StreamFile;
use std::collections::BTreeMap;
use std::fmt;

/// Stream, function and predicate implementations by name.
#[derive(Default)]
pub struct StreamMap {
    pub(crate) streams: BTreeMap<String, Box<dyn StreamImpl>>,
    pub(crate) functions: BTreeMap<String, CostFn>,
    pub(crate) predicates: BTreeMap<String, PredicateFn>,
    pub(crate) eager: std::collections::BTreeSet<String>,
    pub(crate) shared: std::collections::BTreeSet<String>,
    pub(crate) optimistic_costs: BTreeMap<String, f64>,
}

/// Everything wrong with a binding, found at once.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct BindingError {
    /// One line per problem.
    pub problems: Vec<String>,
}

impl fmt::Display for BindingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "the stream bindings do not match the stream file:")?;
        for p in &self.problems {
            writeln!(f, "  - {p}")?;
        }
        Ok(())
    }
}

impl StreamMap {
    /// An empty map.
    pub fn new() -> Self {
        Self::default()
    }

    /// Binds stream `name`.
    pub fn stream(mut self, name: &str, imp: Box<dyn StreamImpl>) -> Self {
        self.streams.insert(name.to_lowercase(), imp);
        self
    }

    /// Marks stream `name` eager (PDDLStream's `StreamInfo(eager=True)`): the focused
    /// algorithm calls each of its instances once as soon as its domain holds on real
    /// facts, instead of planning with optimistic outputs for it. Meant for cheap
    /// samplers, so that only the expensive streams stay optimistic.
    pub fn eager(mut self, name: &str) -> Self {
        self.eager.insert(name.to_lowercase());
        self
    }

    /// The cost the optimistic search assumes for cost function `name` where it is
    /// not evaluated yet (PDDLStream's `FunctionInfo(opt_fn=...)`; default 0). A
    /// lower bound of the real values keeps the searches admissible and makes the
    /// optimistic plans more realistic.
    pub fn optimistic_cost(mut self, name: &str, value: f64) -> Self {
        self.optimistic_costs.insert(name.to_lowercase(), value);
        self
    }

    /// Gives stream `name` shared optimistic outputs (PDDLStream's `unique=False`):
    /// one optimistic object per output for all its instances, instead of one per
    /// instance. The optimistic task gets smaller; the plans found with it may need
    /// more iterations to bind.
    pub fn shared(mut self, name: &str) -> Self {
        self.shared.insert(name.to_lowercase());
        self
    }

    /// Binds cost function `name`.
    pub fn function(
        mut self,
        name: &str,
        f: impl Fn(&[crate::Value]) -> f64 + Send + Sync + 'static,
    ) -> Self {
        self.functions.insert(name.to_lowercase(), Box::new(f));
        self
    }

    /// Binds external predicate `name`.
    pub fn predicate(
        mut self,
        name: &str,
        f: impl Fn(&[crate::Value]) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.predicates.insert(name.to_lowercase(), Box::new(f));
        self
    }

    /// Checks the map against a stream file: every declared name bound, no extra
    /// names, arities equal.
    pub fn check(&self, file: &StreamFile) -> Result<(), BindingError> {
        let mut problems = Vec::new();
        for s in &file.streams {
            match self.streams.get(&s.name) {
                None => problems.push(format!("stream `{}` has no implementation", s.name)),
                Some(imp) => {
                    let (i, o) = imp.arity();
                    if (i, o) != (s.inputs.len(), s.outputs.len()) {
                        problems.push(format!(
                            "stream `{}` takes {} input(s) and produces {} output(s), but its implementation takes {i} and produces {o}",
                            s.name,
                            s.inputs.len(),
                            s.outputs.len()
                        ));
                    }
                }
            }
        }
        for (what, names) in [("eager", &self.eager), ("shared", &self.shared)] {
            for name in names {
                if !file.streams.iter().any(|s| &s.name == name) {
                    problems.push(format!(
                        "{what} stream `{name}` matches no stream of the file"
                    ));
                }
            }
        }
        for (name, &v) in &self.optimistic_costs {
            if !file.functions.iter().any(|f| &f.name == name) {
                problems.push(format!(
                    "optimistic cost for `{name}`, which is no function of the file"
                ));
            }
            if !(v.is_finite() && v >= 0.0) {
                problems.push(format!(
                    "optimistic cost {v} for `{name}`: costs are finite and non-negative"
                ));
            }
        }
        for name in self.streams.keys() {
            if !file.streams.iter().any(|s| &s.name == name) {
                problems.push(format!(
                    "implementation `{name}` matches no stream of the file"
                ));
            }
        }
        let declared_fns: Vec<&str> = file.functions.iter().map(|f| f.name.as_str()).collect();
        missing_and_extra(
            &mut problems,
            "function",
            &declared_fns,
            self.functions.keys(),
        );
        let declared_preds: Vec<&str> = file.predicates.iter().map(|p| p.name.as_str()).collect();
        missing_and_extra(
            &mut problems,
            "predicate",
            &declared_preds,
            self.predicates.keys(),
        );
        if problems.is_empty() {
            Ok(())
        } else {
            Err(BindingError { problems })
        }
    }
}

fn missing_and_extra<'a>(
    problems: &mut Vec<String>,
    what: &str,
    declared: &[&str],
    bound: impl Iterator<Item = &'a String>,
) {
    let bound: Vec<&String> = bound.collect();
    for d in declared {
        if !bound.iter().any(|b| b == d) {
            problems.push(format!("{what} `{d}` has no implementation"));
        }
    }
    for b in bound {
        if !declared.contains(&b.as_str()) {
            problems.push(format!(
                "implementation `{b}` matches no {what} of the file"
            ));
        }
    }
}
