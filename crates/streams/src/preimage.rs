//! The facts an optimistic plan relies on (PDDLStream's preimage): the plan is replayed
//! on the real-and-optimistic facts, and at each step the precondition says which facts
//! keep it true there. A condition that must hold needs its atoms, with the cheapest
//! witness of each existential (real facts before optimistic ones); a condition that
//! must stay false needs the facts that keep it false: for a negated derived predicate
//! such as `(not (Unsafe ?b ?p))`, every binding under which its rule's positive
//! atoms hold in that state needs the stream fact whose absence would make the rule
//! fire (the collision test against each block *where it stands at that step*, not
//! against every pose it might take). An external predicate on optimistic objects
//! that must stay false is a check the stream plan evaluates once its inputs are
//! bound.

use crate::focused::OPT;
use crate::problem::Fact;
use crate::store::FactStore;
use crate::value::ObjectId;
use pddl::ast::{Atom, Effect, Formula, Term, Typed};
use rustc_hash::{FxHashMap, FxHashSet};

/// What an optimistic plan relies on.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Need {
    /// A fact (a stream's, if it is optimistic).
    Fact(Fact),
    /// An external predicate on optimistic objects that must turn out false.
    NotPredicate(Fact),
}

/// Variables bound to objects.
type Binding<'f> = FxHashMap<&'f str, ObjectId>;

/// Derived predicates nest at most this deep (deeper ones count as false).
const MAX_DEPTH: usize = 12;

/// The replay of one optimistic plan.
pub(crate) struct Preimage<'a> {
    domain: &'a pddl::Domain,
    /// Object ids by name (constants and optimistic objects included).
    ids: &'a FxHashMap<String, ObjectId>,
    /// Every object, for variables no positive atom binds.
    objects: Vec<ObjectId>,
    /// The optimistic facts (their achievers are the stream plan).
    optimistic: &'a FxHashMap<Fact, usize>,
    /// Facts of predicates no action changes.
    statics: &'a FactStore,
    /// The current facts of the predicates actions change.
    fluent: FxHashMap<String, FxHashSet<Vec<ObjectId>>>,
    axioms: FxHashMap<&'a str, Vec<&'a pddl::Axiom>>,
    /// The external predicates (optimistically false).
    external: FxHashSet<&'a str>,
}

impl<'a> Preimage<'a> {
    /// A replay starting from `facts` (real and optimistic).
    pub fn new(
        domain: &'a pddl::Domain,
        external: FxHashSet<&'a str>,
        ids: &'a FxHashMap<String, ObjectId>,
        optimistic: &'a FxHashMap<Fact, usize>,
        facts: &'a FactStore,
    ) -> Self {
        let mut changed = FxHashSet::default();
        for a in &domain.actions {
            effect_predicates(&a.effect, &mut changed);
        }
        let fluent = changed
            .into_iter()
            .map(|p: &str| {
                let now = facts.of(p).iter().map(|(args, _)| args.clone()).collect();
                (p.to_string(), now)
            })
            .collect();
        let mut axioms: FxHashMap<&str, Vec<&pddl::Axiom>> = FxHashMap::default();
        for x in &domain.axioms {
            axioms.entry(x.head.name.as_str()).or_default().push(x);
        }
        let mut objects: Vec<ObjectId> = ids.values().copied().collect();
        objects.sort_unstable();
        objects.dedup();
        Preimage {
            domain,
            ids,
            objects,
            optimistic,
            statics: facts,
            fluent,
            axioms,
            external,
        }
    }

    /// The facts every step's precondition and the goal need, as the plan runs, each
    /// with the index of the step that needs it (the goal's is the plan's length);
    /// and before every step (and at the end) the facts of the `watched` predicates
    /// (the streams' `:fluents`), sorted.
    pub fn needs(
        mut self,
        steps: &[planner::PlanStep],
        goal: &Formula,
        watched: &FxHashSet<&str>,
    ) -> (Vec<(usize, Need)>, Vec<Vec<Fact>>) {
        let mut needs = Vec::new();
        let mut states = Vec::with_capacity(steps.len() + 1);
        for (k, step) in steps.iter().enumerate() {
            states.push(self.snapshot(watched));
            let Some(action) = self.domain.actions.iter().find(|a| a.name == step.action) else {
                continue;
            };
            let b: Binding = action
                .params
                .iter()
                .zip(&step.args)
                .filter_map(|(p, a)| Some((p.name.as_str(), *self.ids.get(a)?)))
                .collect();
            let mut out = Vec::new();
            self.need_true(&action.precondition, &b, 0, &mut out);
            let (mut adds, mut dels) = (Vec::new(), Vec::new());
            self.effects(&action.effect, &b, &mut adds, &mut dels, &mut out);
            needs.extend(out.into_iter().map(|n| (k, n)));
            for (p, args) in dels {
                if let Some(set) = self.fluent.get_mut(&p) {
                    set.remove(&args);
                }
            }
            for (p, args) in adds {
                self.fluent.entry(p).or_default().insert(args);
            }
        }
        states.push(self.snapshot(watched));
        let mut out = Vec::new();
        self.need_true(goal, &Binding::default(), 0, &mut out);
        needs.extend(out.into_iter().map(|n| (steps.len(), n)));
        (needs, states)
    }

    /// The current facts of the watched predicates, sorted.
    fn snapshot(&self, watched: &FxHashSet<&str>) -> Vec<Fact> {
        let mut facts: Vec<Fact> = Vec::new();
        for &p in watched {
            match self.fluent.get(p) {
                Some(set) => facts.extend(set.iter().map(|a| (p.to_string(), a.clone()))),
                None => facts.extend(
                    self.statics
                        .of(p)
                        .iter()
                        .map(|(a, _)| (p.to_string(), a.clone())),
                ),
            }
        }
        facts.sort_unstable();
        facts
    }

    fn term(&self, t: &Term, b: &Binding) -> Option<ObjectId> {
        match t {
            Term::Var(v) => b.get(v.as_str()).copied(),
            Term::Const(c) => self.ids.get(c).copied(),
        }
    }

    fn ground(&self, a: &Atom, b: &Binding) -> Option<Fact> {
        let args = a
            .args
            .iter()
            .map(|t| self.term(t, b))
            .collect::<Option<_>>()?;
        Some((a.predicate.clone(), args))
    }

    fn basic(&self, fact: &Fact) -> bool {
        match self.fluent.get(&fact.0) {
            Some(set) => set.contains(&fact.1),
            None => self.statics.contains(fact),
        }
    }

    /// Whether `f` holds now under `b`.
    fn holds(&self, f: &Formula, b: &Binding, depth: usize) -> bool {
        match f {
            Formula::True => true,
            Formula::Atom(a) => self.atom_holds(a, b, depth),
            Formula::Equals(x, y, _) => self.term(x, b) == self.term(y, b),
            Formula::Not(g) => !self.holds(g, b, depth),
            Formula::And(cs) => cs.iter().all(|c| self.holds(c, b, depth)),
            Formula::Or(cs) => cs.iter().any(|c| self.holds(c, b, depth)),
            Formula::Imply(x, y) => !self.holds(x, b, depth) || self.holds(y, b, depth),
            Formula::Exists(vars, g) => self
                .candidates(vars, g, b)
                .iter()
                .any(|b2| self.holds(g, b2, depth)),
            Formula::Forall(vars, g) => self
                .every(vars, b)
                .iter()
                .all(|b2| self.holds(g, b2, depth)),
        }
    }

    fn atom_holds(&self, a: &Atom, b: &Binding, depth: usize) -> bool {
        let Some(rules) = self.axioms.get(a.predicate.as_str()) else {
            return self.ground(a, b).is_some_and(|f| self.basic(&f));
        };
        if depth >= MAX_DEPTH {
            return false;
        }
        rules.iter().any(|rule| {
            self.rule_binding(rule, a, b)
                .is_some_and(|inner| self.holds(&rule.body, &inner, depth + 1))
        })
    }

    /// The rule's head parameters bound to the atom's arguments.
    fn rule_binding(&self, rule: &'a pddl::Axiom, a: &Atom, b: &Binding) -> Option<Binding<'a>> {
        rule.head
            .params
            .iter()
            .zip(&a.args)
            .map(|(p, t)| Some((p.name.as_str(), self.term(t, b)?)))
            .collect()
    }

    /// Collects the facts that keep `f` (true now) true.
    fn need_true(&self, f: &Formula, b: &Binding, depth: usize, out: &mut Vec<Need>) {
        match f {
            Formula::True | Formula::Equals(..) => {}
            Formula::Atom(a) => match self.axioms.get(a.predicate.as_str()) {
                None => out.extend(self.ground(a, b).map(Need::Fact)),
                Some(rules) if depth < MAX_DEPTH => {
                    let options = rules.iter().filter_map(|rule| {
                        let inner = self.rule_binding(rule, a, b)?;
                        self.holds(&rule.body, &inner, depth + 1).then(|| {
                            self.collect(|o| self.need_true(&rule.body, &inner, depth + 1, o))
                        })
                    });
                    out.extend(self.cheapest(options));
                }
                Some(_) => {}
            },
            Formula::Not(g) => self.need_false(g, b, depth, out),
            Formula::And(cs) => cs.iter().for_each(|c| self.need_true(c, b, depth, out)),
            Formula::Or(cs) => {
                let options = cs
                    .iter()
                    .filter(|c| self.holds(c, b, depth))
                    .map(|c| self.collect(|o| self.need_true(c, b, depth, o)));
                out.extend(self.cheapest(options));
            }
            Formula::Imply(x, y) => {
                if self.holds(x, b, depth) {
                    self.need_true(y, b, depth, out);
                } else {
                    self.need_false(x, b, depth, out);
                }
            }
            Formula::Exists(vars, g) => {
                let options = self.candidates(vars, g, b).into_iter().filter_map(|b2| {
                    self.holds(g, &b2, depth)
                        .then(|| self.collect(|o| self.need_true(g, &b2, depth, o)))
                });
                out.extend(self.cheapest(options));
            }
            Formula::Forall(vars, g) => {
                for b2 in self.every(vars, b) {
                    self.need_true(g, &b2, depth, out);
                }
            }
        }
    }

    /// Collects the facts that keep `f` (false now) false. Stream facts are only ever
    /// added, so a false basic atom needs nothing.
    fn need_false(&self, f: &Formula, b: &Binding, depth: usize, out: &mut Vec<Need>) {
        match f {
            Formula::True | Formula::Equals(..) => {}
            Formula::Atom(a) => {
                let Some(rules) = self.axioms.get(a.predicate.as_str()) else {
                    if self.external.contains(a.predicate.as_str()) {
                        let fact = self.ground(a, b);
                        out.extend(
                            fact.filter(|f| f.1.iter().any(|&o| o >= OPT))
                                .map(Need::NotPredicate),
                        );
                    }
                    return;
                };
                if depth >= MAX_DEPTH {
                    return;
                }
                for rule in rules {
                    if let Some(inner) = self.rule_binding(rule, a, b) {
                        self.need_false(&rule.body, &inner, depth + 1, out);
                    }
                }
            }
            Formula::Not(g) => self.need_true(g, b, depth, out),
            Formula::Or(cs) => cs.iter().for_each(|c| self.need_false(c, b, depth, out)),
            Formula::And(cs) => {
                let options = cs
                    .iter()
                    .filter(|c| !self.holds(c, b, depth))
                    .map(|c| self.collect(|o| self.need_false(c, b, depth, o)));
                out.extend(self.cheapest(options));
            }
            Formula::Imply(x, y) => {
                self.need_true(x, b, depth, out);
                self.need_false(y, b, depth, out);
            }
            // Bindings outside the candidates falsify a positive atom of the body
            // that stays false (external predicates may turn out true: not joined).
            Formula::Exists(vars, g) => {
                for b2 in self.candidates_with(vars, g, b, false) {
                    self.need_false(g, &b2, depth, out);
                }
            }
            Formula::Forall(vars, g) => {
                let options = self.every(vars, b).into_iter().filter_map(|b2| {
                    (!self.holds(g, &b2, depth))
                        .then(|| self.collect(|o| self.need_false(g, &b2, depth, o)))
                });
                out.extend(self.cheapest(options));
            }
        }
    }

    fn collect(&self, f: impl FnOnce(&mut Vec<Need>)) -> Vec<Need> {
        let mut v = Vec::new();
        f(&mut v);
        v
    }

    /// The option needing the fewest optimistic facts (the first among equals).
    fn cheapest(&self, options: impl Iterator<Item = Vec<Need>>) -> Vec<Need> {
        let mut best: Option<(usize, Vec<Need>)> = None;
        for o in options {
            let n = o
                .iter()
                .filter(|n| match n {
                    Need::Fact(f) => self.optimistic.contains_key(f),
                    Need::NotPredicate(_) => true,
                })
                .count();
            if best.as_ref().is_none_or(|(m, _)| n < *m) {
                let done = n == 0;
                best = Some((n, o));
                if done {
                    break;
                }
            }
        }
        best.map(|(_, o)| o).unwrap_or_default()
    }

    /// Bindings of `vars` (extending `b`) under which every positive basic atom of
    /// `g`'s top-level conjunction holds now; variables none of them binds range
    /// over every object.
    fn candidates<'f>(
        &self,
        vars: &'f [Typed],
        g: &'f Formula,
        b: &Binding<'f>,
    ) -> Vec<Binding<'f>> {
        self.candidates_with(vars, g, b, true)
    }

    /// [`Preimage::candidates`], joining external predicates' atoms only if `external`.
    fn candidates_with<'f>(
        &self,
        vars: &'f [Typed],
        g: &'f Formula,
        b: &Binding<'f>,
        external: bool,
    ) -> Vec<Binding<'f>> {
        let mut atoms = Vec::new();
        self.positive_atoms(g, &mut atoms);
        if !external {
            atoms.retain(|a| !self.external.contains(a.predicate.as_str()));
        }
        let mut out = Vec::new();
        self.join(&atoms, b.clone(), vars, &mut out);
        out
    }

    fn positive_atoms<'f>(&self, g: &'f Formula, out: &mut Vec<&'f Atom>) {
        match g {
            Formula::And(cs) => cs.iter().for_each(|c| self.positive_atoms(c, out)),
            Formula::Atom(a) if !self.axioms.contains_key(a.predicate.as_str()) => out.push(a),
            _ => {}
        }
    }

    fn join<'f>(
        &self,
        atoms: &[&'f Atom],
        b: Binding<'f>,
        vars: &'f [Typed],
        out: &mut Vec<Binding<'f>>,
    ) {
        let Some((atom, rest)) = atoms.split_first() else {
            out.extend(self.every(vars, &b));
            return;
        };
        let facts: Vec<&Vec<ObjectId>> = match self.fluent.get(&atom.predicate) {
            Some(set) => set.iter().collect(),
            None => self
                .statics
                .of(&atom.predicate)
                .iter()
                .map(|(a, _)| a)
                .collect(),
        };
        let mut facts = facts;
        facts.sort_unstable();
        for args in facts {
            let mut b2 = b.clone();
            let fits = atom.args.iter().zip(args).all(|(t, &o)| match t {
                Term::Const(c) => self.ids.get(c) == Some(&o),
                Term::Var(v) => *b2.entry(v.as_str()).or_insert(o) == o,
            });
            if fits {
                self.join(rest, b2, vars, out);
            }
        }
    }

    /// Every extension of `b` to the unbound `vars`, over all objects.
    fn every<'f>(&self, vars: &'f [Typed], b: &Binding<'f>) -> Vec<Binding<'f>> {
        let mut out = vec![b.clone()];
        for v in vars.iter().filter(|v| !b.contains_key(v.name.as_str())) {
            out = out
                .into_iter()
                .flat_map(|b2| {
                    self.objects.iter().map(move |&o| {
                        let mut b3 = b2.clone();
                        b3.insert(v.name.as_str(), o);
                        b3
                    })
                })
                .collect();
        }
        out
    }

    /// The effects of a step; a conditional effect that fires needs its condition.
    fn effects(
        &self,
        e: &Effect,
        b: &Binding,
        adds: &mut Vec<Fact>,
        dels: &mut Vec<Fact>,
        out: &mut Vec<Need>,
    ) {
        match e {
            Effect::And(es) => es.iter().for_each(|x| self.effects(x, b, adds, dels, out)),
            Effect::Add(a) => adds.extend(self.ground(a, b)),
            Effect::Delete(a) => dels.extend(self.ground(a, b)),
            Effect::When(c, x) => {
                if self.holds(c, b, 0) {
                    self.need_true(c, b, 0, out);
                    self.effects(x, b, adds, dels, out);
                }
            }
            Effect::Forall(vars, x) => {
                for b2 in self.every(vars, b) {
                    self.effects(x, &b2, adds, dels, out);
                }
            }
            Effect::IncreaseCost(_) => {}
        }
    }
}

fn effect_predicates<'e>(e: &'e Effect, out: &mut FxHashSet<&'e str>) {
    match e {
        Effect::And(es) => es.iter().for_each(|x| effect_predicates(x, out)),
        Effect::Add(a) | Effect::Delete(a) => {
            out.insert(a.predicate.as_str());
        }
        Effect::When(_, x) | Effect::Forall(_, x) => effect_predicates(x, out),
        Effect::IncreaseCost(_) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain place)
      (:requirements :adl :derived-predicates)
      (:predicates (block ?b) (pose ?b ?p) (atpose ?b ?p) (cfree ?b1 ?p1 ?b2 ?p2)
                   (unsafe ?b ?p) (holding ?b))
      (:derived (unsafe ?b ?p)
        (exists (?b2 ?p2) (and (pose ?b ?p) (block ?b2) (not (= ?b ?b2)) (atpose ?b2 ?p2)
                               (not (cfree ?b ?p ?b2 ?p2)))))
      (:action place :parameters (?b ?p)
        :precondition (and (holding ?b) (pose ?b ?p) (not (unsafe ?b ?p)))
        :effect (and (atpose ?b ?p) (not (holding ?b)))))";

    #[test]
    fn a_negated_derived_predicate_needs_only_the_tests_against_where_blocks_stand() {
        let domain = pddl::parse_domain(&pddl::Source::new("d", DOMAIN)).unwrap();
        // a is held; b stands at pb, c at pc; #p is a's optimistic placement and #q an
        // optimistic pose of b that b does not stand at.
        let names = ["a", "b", "c", "pb", "pc"];
        let (p_opt, q_opt) = (OPT, OPT + 1);
        let mut ids: FxHashMap<String, ObjectId> = names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.to_string(), k as ObjectId))
            .collect();
        ids.insert("#p".into(), p_opt);
        ids.insert("#q".into(), q_opt);
        let fact = |p: &str, args: &[ObjectId]| (p.to_string(), args.to_vec());
        let mut store = FactStore::default();
        for f in [
            fact("block", &[0]),
            fact("block", &[1]),
            fact("block", &[2]),
            fact("holding", &[0]),
            fact("pose", &[1, 3]),
            fact("pose", &[2, 4]),
            fact("atpose", &[1, 3]),
            fact("atpose", &[2, 4]),
        ] {
            store.add(f, 0);
        }
        let optimistic_facts = [
            fact("pose", &[0, p_opt]),
            fact("pose", &[1, q_opt]),
            fact("cfree", &[0, p_opt, 1, 3]),
            fact("cfree", &[0, p_opt, 2, 4]),
            fact("cfree", &[0, p_opt, 1, q_opt]),
        ];
        let mut optimistic = FxHashMap::default();
        for (k, f) in optimistic_facts.iter().enumerate() {
            store.add(f.clone(), 1);
            optimistic.insert(f.clone(), k);
        }
        let steps = [planner::PlanStep {
            action: "place".into(),
            args: vec!["a".into(), "#p".into()],
        }];
        let goal = Formula::Atom(Atom {
            predicate: "atpose".into(),
            args: vec![Term::Const("a".into()), Term::Const("#p".into())],
            span: pddl::Span::default(),
        });
        let watched: FxHashSet<&str> = ["atpose"].into_iter().collect();
        let (needs, states) =
            Preimage::new(&domain, FxHashSet::default(), &ids, &optimistic, &store)
                .needs(&steps, &goal, &watched);
        let needed: Vec<&Fact> = needs
            .iter()
            .filter_map(|(_, n)| match n {
                Need::Fact(f) if optimistic.contains_key(f) => Some(f),
                _ => None,
            })
            .collect();
        assert!(needed.contains(&&optimistic_facts[0]), "{needed:?}");
        assert!(needed.contains(&&optimistic_facts[2]), "{needed:?}");
        assert!(needed.contains(&&optimistic_facts[3]), "{needed:?}");
        assert!(
            !needed.contains(&&optimistic_facts[4]),
            "b does not stand at #q: {needed:?}"
        );
        assert!(!needed.contains(&&optimistic_facts[1]), "{needed:?}");
        // Before the step b and c stand; after it a stands at #p as well.
        assert_eq!(
            states[0],
            vec![fact("atpose", &[1, 3]), fact("atpose", &[2, 4])]
        );
        assert!(states[1].contains(&fact("atpose", &[0, p_opt])));
    }
}
