//! Certified facts with their complexity, stream instances, and the joins that find
//! which instances (and function / predicate evaluations) a set of facts enables.

use crate::problem::Fact;
use crate::value::{ObjectId, ObjectTable};
use pddl::ast::{Atom, Term};
use rustc_hash::FxHashMap;

/// Facts reached so far: complexity per fact, facts by predicate in insertion order.
#[derive(Default, Clone)]
pub struct FactStore {
    complexity: FxHashMap<Fact, u32>,
    by_pred: FxHashMap<String, Vec<Vec<ObjectId>>>,
}

impl FactStore {
    /// Adds a fact; returns whether it was new. A known fact keeps its lower complexity.
    pub fn add(&mut self, fact: Fact, complexity: u32) -> bool {
        match self.complexity.get_mut(&fact) {
            Some(c) => {
                *c = (*c).min(complexity);
                false
            }
            None => {
                self.by_pred
                    .entry(fact.0.clone())
                    .or_default()
                    .push(fact.1.clone());
                self.complexity.insert(fact, complexity);
                true
            }
        }
    }

    /// Every fact with its complexity.
    pub fn iter(&self) -> impl Iterator<Item = (&Fact, u32)> {
        self.complexity.iter().map(|(f, &c)| (f, c))
    }

    /// Number of facts.
    pub fn len(&self) -> usize {
        self.complexity.len()
    }

    /// Every binding of `vars` under which all `atoms` are facts, with the largest
    /// complexity of the facts used. Variables no atom mentions range over all objects.
    pub fn bindings(
        &self,
        vars: &[String],
        atoms: &[Atom],
        objects: &ObjectTable,
    ) -> Vec<(Vec<ObjectId>, u32)> {
        let mut out = Vec::new();
        let mut b: Vec<Option<ObjectId>> = vec![None; vars.len()];
        self.join(vars, atoms, 0, 0, &mut b, objects, &mut out);
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn join(
        &self,
        vars: &[String],
        atoms: &[Atom],
        i: usize,
        cx: u32,
        b: &mut Vec<Option<ObjectId>>,
        objects: &ObjectTable,
        out: &mut Vec<(Vec<ObjectId>, u32)>,
    ) {
        let Some(atom) = atoms.get(i) else {
            return self.free(vars, 0, cx, b, objects, out);
        };
        let Some(facts) = self.by_pred.get(&atom.predicate) else {
            return;
        };
        for args in facts {
            let mut newly = Vec::new();
            let ok = atom.args.iter().zip(args).all(|(t, &o)| match t {
                Term::Const(c) => objects.by_name(c) == Some(o),
                Term::Var(v) => {
                    let k = vars
                        .iter()
                        .position(|x| x == v)
                        .expect("checked by the parser");
                    match b[k] {
                        Some(x) => x == o,
                        None => {
                            b[k] = Some(o);
                            newly.push(k);
                            true
                        }
                    }
                }
            });
            if ok {
                let c = self.complexity[&(atom.predicate.clone(), args.clone())];
                self.join(vars, atoms, i + 1, cx.max(c), b, objects, out);
            }
            for k in newly {
                b[k] = None;
            }
        }
    }

    fn free(
        &self,
        vars: &[String],
        k: usize,
        cx: u32,
        b: &mut Vec<Option<ObjectId>>,
        objects: &ObjectTable,
        out: &mut Vec<(Vec<ObjectId>, u32)>,
    ) {
        if k == vars.len() {
            out.push((b.iter().map(|o| o.expect("bound")).collect(), cx));
            return;
        }
        if b[k].is_some() {
            return self.free(vars, k + 1, cx, b, objects, out);
        }
        for o in 0..objects.len() as ObjectId {
            b[k] = Some(o);
            self.free(vars, k + 1, cx, b, objects, out);
        }
        b[k] = None;
    }
}

/// Substitutes a binding into an atom.
pub fn ground(atom: &Atom, vars: &[String], values: &[ObjectId], objects: &ObjectTable) -> Fact {
    let args = atom
        .args
        .iter()
        .map(|t| match t {
            Term::Var(v) => {
                values[vars
                    .iter()
                    .position(|x| x == v)
                    .expect("checked by the parser")]
            }
            Term::Const(c) => objects.by_name(c).expect("constants have values"),
        })
        .collect();
    (atom.predicate.clone(), args)
}
