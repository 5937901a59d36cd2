//! A stream problem: a domain, a stream file, objects with values, initial facts and a
//! goal, given programmatically as in PDDLStream, or read from a PDDL problem file.

use crate::value::{ObjectId, ObjectTable, Value};
use pddl::ast::{Atom, Formula, Term};

/// A fact over objects: predicate name and arguments.
pub type Fact = (String, Vec<ObjectId>);

/// Errors in building a problem.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ProblemError {
    /// A predicate the domain does not declare, or the wrong number of arguments.
    #[error("fact ({0} ...): {1}")]
    BadFact(String, String),
    /// A domain constant without a value.
    #[error("domain constant `{0}` has no value: give one with `constant`")]
    MissingConstant(String),
    /// A problem file object with a type: stream problems are untyped (PDDLStream's
    /// convention: types are predicates).
    #[error(
        "object `{0}` has type `{1}`: stream problems are untyped; declare the type as a predicate"
    )]
    Typed(String, String),
    /// A name the problem file uses that is not one of its objects or the domain's
    /// constants.
    #[error("unknown object `{0}` in the problem file")]
    UnknownObject(String),
}

/// A PDDLStream problem.
pub struct StreamProblem {
    /// The domain.
    pub domain: pddl::Domain,
    /// The stream file.
    pub streams: pddl::StreamFile,
    /// Objects and their values.
    pub objects: ObjectTable,
    pub(crate) init: Vec<Fact>,
    /// Initial values of cost functions the streams do not compute.
    pub(crate) values: Vec<(String, Vec<ObjectId>, f64)>,
    pub(crate) goal: Formula,
}

impl StreamProblem {
    /// A problem over `domain` and `streams` with no facts and an empty goal.
    pub fn new(domain: pddl::Domain, streams: pddl::StreamFile) -> Self {
        StreamProblem {
            domain,
            streams,
            objects: ObjectTable::default(),
            init: Vec::new(),
            values: Vec::new(),
            goal: Formula::True,
        }
    }

    /// A problem read from a PDDL problem file (for pure PDDL use): its objects and
    /// the domain's constants get their names as values (strings), its initial atoms
    /// and function values and its goal are taken as they are.
    pub fn from_pddl(
        domain: pddl::Domain,
        streams: pddl::StreamFile,
        problem: &pddl::Problem,
    ) -> Result<Self, ProblemError> {
        let mut p = StreamProblem::new(domain, streams);
        let constants: Vec<String> = p.domain.constants.iter().map(|c| c.name.clone()).collect();
        for name in constants {
            p.constant(&name, Value::new(name.clone()));
        }
        for o in &problem.objects {
            if let Some(t) = o.types.iter().find(|t| t.as_str() != "object") {
                return Err(ProblemError::Typed(o.name.clone(), t.clone()));
            }
            p.object(&o.name, Value::new(o.name.clone()));
        }
        let ids = |p: &StreamProblem, terms: &[Term]| -> Result<Vec<ObjectId>, ProblemError> {
            terms
                .iter()
                .map(|t| match t {
                    Term::Const(c) => p
                        .objects
                        .by_name(c)
                        .ok_or_else(|| ProblemError::UnknownObject(c.clone())),
                    Term::Var(v) => Err(ProblemError::UnknownObject(v.clone())),
                })
                .collect()
        };
        for f in &problem.init {
            match f {
                pddl::ast::InitFact::Atom(a) => {
                    let args = ids(&p, &a.args)?;
                    p.init(&a.predicate, &args)?;
                }
                pddl::ast::InitFact::Function(term, v) => {
                    let args = ids(&p, &term.args)?;
                    p.values.push((term.name.clone(), args, *v));
                }
            }
        }
        p.goal = problem.goal.clone();
        Ok(p)
    }

    /// Gives domain constant `name` its value.
    pub fn constant(&mut self, name: &str, value: Value) -> ObjectId {
        self.objects.named(name, value)
    }

    /// An object for `value`, named `name` in plans.
    pub fn object(&mut self, name: &str, value: Value) -> ObjectId {
        self.objects.named(name, value)
    }

    /// Adds an initial fact.
    pub fn init(&mut self, predicate: &str, args: &[ObjectId]) -> Result<(), ProblemError> {
        let p = predicate.to_lowercase();
        match self.domain.predicate(&p) {
            None => {
                return Err(ProblemError::BadFact(
                    p,
                    "no such predicate in the domain".into(),
                ))
            }
            Some(sig) if sig.params.len() != args.len() => {
                return Err(ProblemError::BadFact(
                    p,
                    format!("takes {} argument(s), got {}", sig.params.len(), args.len()),
                ))
            }
            _ => {}
        }
        self.init.push((p, args.to_vec()));
        Ok(())
    }

    /// Sets the goal to a formula over object names.
    pub fn goal(&mut self, goal: Formula) {
        self.goal = goal;
    }

    /// Sets the goal to a conjunction of facts.
    pub fn goal_facts(&mut self, facts: &[(&str, &[ObjectId])]) -> Result<(), ProblemError> {
        let mut atoms = Vec::new();
        for (p, args) in facts {
            let p = p.to_lowercase();
            if self
                .domain
                .predicate(&p)
                .is_none_or(|s| s.params.len() != args.len())
            {
                return Err(ProblemError::BadFact(
                    p,
                    "not a declared predicate of that arity".into(),
                ));
            }
            atoms.push(Formula::Atom(Atom {
                predicate: p,
                args: args
                    .iter()
                    .map(|&o| Term::Const(self.objects.get(o).name.clone()))
                    .collect(),
                span: pddl::Span::default(),
            }));
        }
        self.goal = Formula::And(atoms);
        Ok(())
    }

    /// Checks that every domain constant has a value.
    pub(crate) fn check_constants(&self) -> Result<(), ProblemError> {
        for c in &self.domain.constants {
            if self.objects.by_name(&c.name).is_none() {
                return Err(ProblemError::MissingConstant(c.name.clone()));
            }
        }
        Ok(())
    }
}
