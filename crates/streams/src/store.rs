//! Certified facts with their complexity, stream instances, and the joins that find
//! which instances (and function / predicate evaluations) a set of facts enables.

use crate::problem::Fact;
use crate::value::{ObjectId, ObjectTable};
use pddl::ast::{Atom, Term};
use rustc_hash::FxHashMap;

/// Facts reached so far: facts by predicate in insertion order, each with its
/// complexity, and the position of every fact.
#[derive(Default, Clone)]
pub struct FactStore {
    position: FxHashMap<Fact, usize>,
    by_pred: FxHashMap<String, Vec<(Vec<ObjectId>, u32)>>,
}

/// An atom of a join: its argument slots and the facts of its predicate.
type CompiledAtom<'a> = (Vec<Slot>, &'a [(Vec<ObjectId>, u32)]);

/// An atom's argument, resolved once per join.
#[derive(Clone, Copy)]
enum Slot {
    Var(usize),
    Const(Option<ObjectId>),
}

impl FactStore {
    /// Adds a fact; returns whether it was new. A known fact keeps its lower complexity.
    pub fn add(&mut self, fact: Fact, complexity: u32) -> bool {
        match self.position.get(&fact) {
            Some(&i) => {
                let c = &mut self.by_pred.get_mut(&fact.0).expect("indexed")[i].1;
                *c = (*c).min(complexity);
                false
            }
            None => {
                let facts = self.by_pred.entry(fact.0.clone()).or_default();
                facts.push((fact.1.clone(), complexity));
                self.position.insert(fact, facts.len() - 1);
                true
            }
        }
    }

    /// Every fact with its complexity.
    pub fn iter(&self) -> impl Iterator<Item = ((&str, &[ObjectId]), u32)> {
        self.by_pred.iter().flat_map(|(p, facts)| {
            facts
                .iter()
                .map(move |(args, c)| ((p.as_str(), args.as_slice()), *c))
        })
    }

    /// Whether `fact` is known.
    pub fn contains(&self, fact: &Fact) -> bool {
        self.position.contains_key(fact)
    }

    /// The facts of `predicate`, with their complexities.
    pub fn of(&self, predicate: &str) -> &[(Vec<ObjectId>, u32)] {
        self.by_pred.get(predicate).map_or(&[], Vec::as_slice)
    }

    /// Number of facts.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Every binding of `vars` under which all `atoms` are facts, with the largest
    /// complexity of the facts used. Variables no atom mentions range over all objects.
    pub fn bindings(
        &self,
        vars: &[String],
        atoms: &[Atom],
        objects: &ObjectTable,
    ) -> Vec<(Vec<ObjectId>, u32)> {
        let mut compiled = Vec::with_capacity(atoms.len());
        for atom in atoms {
            let Some(facts) = self.by_pred.get(&atom.predicate) else {
                return Vec::new();
            };
            let slots: Vec<Slot> = atom
                .args
                .iter()
                .map(|t| match t {
                    Term::Const(c) => Slot::Const(objects.by_name(c)),
                    Term::Var(v) => Slot::Var(
                        vars.iter()
                            .position(|x| x == v)
                            .expect("checked by the parser"),
                    ),
                })
                .collect();
            compiled.push((slots, facts.as_slice()));
        }
        let mut out = Vec::new();
        let mut b: Vec<Option<ObjectId>> = vec![None; vars.len()];
        Self::join(&compiled, 0, &mut b, &mut out, objects);
        out
    }

    fn join(
        atoms: &[CompiledAtom],
        cx: u32,
        b: &mut Vec<Option<ObjectId>>,
        out: &mut Vec<(Vec<ObjectId>, u32)>,
        objects: &ObjectTable,
    ) {
        let Some(((slots, facts), rest)) = atoms.split_first() else {
            return Self::free(0, cx, b, objects, out);
        };
        let mut newly = Vec::with_capacity(slots.len());
        for (args, c) in facts.iter() {
            newly.clear();
            let ok = slots.iter().zip(args).all(|(slot, &o)| match *slot {
                Slot::Const(c) => c == Some(o),
                Slot::Var(k) => match b[k] {
                    Some(x) => x == o,
                    None => {
                        b[k] = Some(o);
                        newly.push(k);
                        true
                    }
                },
            });
            if ok {
                Self::join(rest, cx.max(*c), b, out, objects);
            }
            for &k in &newly {
                b[k] = None;
            }
        }
    }

    fn free(
        k: usize,
        cx: u32,
        b: &mut Vec<Option<ObjectId>>,
        objects: &ObjectTable,
        out: &mut Vec<(Vec<ObjectId>, u32)>,
    ) {
        if k == b.len() {
            out.push((b.iter().map(|o| o.expect("bound")).collect(), cx));
            return;
        }
        if b[k].is_some() {
            return Self::free(k + 1, cx, b, objects, out);
        }
        for o in 0..objects.len() as ObjectId {
            b[k] = Some(o);
            Self::free(k + 1, cx, b, objects, out);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Value;

    fn objects(names: &[&str]) -> ObjectTable {
        let mut t = ObjectTable::default();
        for n in names {
            t.named(n, Value::new(n.to_string()));
        }
        t
    }

    /// `(p ?x c)` with `?`-terms as variables and the rest as constants.
    fn atom(text: &str) -> Atom {
        let mut words = text.split(' ');
        let predicate = words.next().unwrap().to_string();
        let args = words
            .map(|w| match w.starts_with('?') {
                true => Term::Var(w.to_string()),
                false => Term::Const(w.to_string()),
            })
            .collect();
        Atom {
            predicate,
            args,
            span: Default::default(),
        }
    }

    fn vars(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    fn edges(t: &ObjectTable) -> FactStore {
        let mut s = FactStore::default();
        let id = |n| t.by_name(n).unwrap();
        for (a, b, c) in [("a", "b", 0), ("b", "c", 2), ("b", "d", 1), ("c", "d", 5)] {
            s.add(("e".into(), vec![id(a), id(b)]), c);
        }
        s
    }

    fn named(t: &ObjectTable, found: Vec<(Vec<ObjectId>, u32)>) -> Vec<(String, u32)> {
        let mut out: Vec<(String, u32)> = found
            .into_iter()
            .map(|(b, c)| {
                let names: Vec<_> = b.iter().map(|&o| t.get(o).name.as_str()).collect();
                (names.join(" "), c)
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn a_known_fact_keeps_its_lowest_complexity() {
        let t = objects(&["a", "b"]);
        let mut s = FactStore::default();
        assert!(s.add(("p".into(), vec![0]), 3));
        assert!(!s.add(("p".into(), vec![0]), 1));
        assert!(!s.add(("p".into(), vec![0]), 2));
        assert!(s.add(("p".into(), vec![1]), 0));
        assert_eq!(s.of("p"), [(vec![0], 1), (vec![1], 0)]);
        assert_eq!(s.len(), 2);
        assert!(s.contains(&("p".into(), vec![1])) && !s.contains(&("q".into(), vec![1])));
        assert!(s.of("q").is_empty());
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn a_join_binds_shared_variables_and_takes_the_largest_complexity() {
        let t = objects(&["a", "b", "c", "d"]);
        let s = edges(&t);
        let paths = s.bindings(
            &vars(&["?x", "?y", "?z"]),
            &[atom("e ?x ?y"), atom("e ?y ?z")],
            &t,
        );
        assert_eq!(
            named(&t, paths),
            [
                ("a b c".into(), 2),
                ("a b d".into(), 1),
                ("b c d".into(), 5)
            ]
        );
        let from_b = s.bindings(&vars(&["?y"]), &[atom("e b ?y")], &t);
        assert_eq!(named(&t, from_b), [("c".into(), 2), ("d".into(), 1)]);
        let loops = s.bindings(&vars(&["?x"]), &[atom("e ?x ?x")], &t);
        assert!(loops.is_empty());
    }

    #[test]
    fn unmentioned_variables_range_over_all_objects_and_unknown_names_match_nothing() {
        let t = objects(&["a", "b", "c", "d"]);
        let s = edges(&t);
        let with_free = s.bindings(&vars(&["?x", "?w"]), &[atom("e c ?x")], &t);
        assert_eq!(
            named(&t, with_free),
            ["d a", "d b", "d c", "d d"].map(|b| (b.to_string(), 5))
        );
        assert!(s
            .bindings(&vars(&["?x"]), &[atom("e nowhere ?x")], &t)
            .is_empty());
        assert!(s.bindings(&vars(&["?x"]), &[atom("f ?x")], &t).is_empty());
        assert_eq!(s.bindings(&[], &[], &t), [(vec![], 0)]);
    }

    #[test]
    fn grounding_substitutes_variables_and_constants() {
        let t = objects(&["a", "b"]);
        let fact = ground(&atom("e ?x a"), &vars(&["?y", "?x"]), &[0, 1], &t);
        assert_eq!(fact, ("e".to_string(), vec![1, 0]));
    }
}
