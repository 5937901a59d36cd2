//! Derived predicates for the validator. Axiom bodies are compiled once to a small IR
//! over interned objects and variable slots, then evaluated bottom-up, stratum by
//! stratum, semi-naively: after a first full round, each round joins at least one atom
//! of the stratum's own predicates against the facts the previous round derived. Atoms
//! generate bindings from per-argument indexes; negations, universal quantifiers and
//! fully bound (in)equalities are tests.

use pddl::ast::{Axiom, Domain, Formula, Term, Typed};
use rustc_hash::{FxHashMap, FxHashSet};

const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
enum T {
    Var(u16),
    Obj(u32),
}

#[derive(Debug)]
enum C {
    True,
    Atom {
        pred: u32,
        args: Vec<T>,
        occ: Option<usize>,
    },
    Eq(T, T),
    Not(Box<C>),
    And(Vec<C>),
    Or(Vec<C>),
    Exists(Vec<(u16, u32)>, Box<C>),
    Forall(Vec<(u16, u32)>, Box<C>),
}

struct Rule {
    head: u32,
    head_slots: Vec<(u16, u32)>,
    body: C,
    slots: usize,
    occurrences: usize,
}

/// Append-only facts of one predicate with per-position indexes (ids ascending).
#[derive(Default)]
struct Rel {
    tuples: Vec<Box<[u32]>>,
    by_pos: Vec<FxHashMap<u32, Vec<u32>>>,
}

/// The compiled axioms of a domain over a problem's objects.
pub(super) struct Derived {
    objects: FxHashMap<String, u32>,
    names: Vec<String>,
    preds: FxHashMap<String, u32>,
    pred_names: Vec<String>,
    types: Vec<Vec<u32>>,
    type_bits: Vec<Vec<bool>>,
    type_ids: FxHashMap<Vec<String>, u32>,
    strata: Vec<Vec<Rule>>,
}

struct Compiler<'d> {
    d: &'d mut Derived,
    ancestors: &'d FxHashMap<String, Vec<String>>,
    scope: Vec<(String, u16)>,
    slots: u16,
    own: Vec<String>,
    occurrences: usize,
}

impl Derived {
    /// Compiles `domain`'s axioms; `objects` are (name, all types and ancestors).
    pub(super) fn new(
        domain: &Domain,
        objects: &FxHashMap<String, Vec<String>>,
        strata: &[Vec<usize>],
    ) -> Self {
        let mut names: Vec<String> = objects.keys().cloned().collect();
        names.sort();
        let mut d = Derived {
            objects: names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.clone(), i as u32))
                .collect(),
            names,
            preds: FxHashMap::default(),
            pred_names: Vec::new(),
            types: Vec::new(),
            type_bits: Vec::new(),
            type_ids: FxHashMap::default(),
            strata: Vec::new(),
        };
        for p in &domain.predicates {
            d.pred(&p.name);
        }
        for stratum in strata {
            let own: Vec<String> = stratum
                .iter()
                .map(|&i| domain.axioms[i].head.name.clone())
                .collect();
            let rules = stratum
                .iter()
                .map(|&i| {
                    let mut c = Compiler {
                        d: &mut d,
                        ancestors: objects,
                        scope: Vec::new(),
                        slots: 0,
                        own: own.clone(),
                        occurrences: 0,
                    };
                    c.rule(&domain.axioms[i])
                })
                .collect();
            d.strata.push(rules);
        }
        d
    }

    fn pred(&mut self, name: &str) -> u32 {
        if let Some(&p) = self.preds.get(name) {
            return p;
        }
        let p = self.pred_names.len() as u32;
        self.preds.insert(name.to_string(), p);
        self.pred_names.push(name.to_string());
        p
    }

    /// The derived facts of a state, as (predicate, arguments).
    pub(super) fn derive<'s>(
        &self,
        state: impl Iterator<Item = (&'s str, &'s [String])>,
    ) -> Vec<(String, Vec<String>)> {
        let mut rels: Vec<Rel> = (0..self.pred_names.len()).map(|_| Rel::default()).collect();
        let mut set: FxHashSet<(u32, Box<[u32]>)> = FxHashSet::default();
        for (p, args) in state {
            let (Some(&p), Some(args)) = (
                self.preds.get(p),
                args.iter()
                    .map(|a| self.objects.get(a).copied())
                    .collect::<Option<Box<[u32]>>>(),
            ) else {
                continue;
            };
            if set.insert((p, args.clone())) {
                push(&mut rels[p as usize], args);
            }
        }
        let mut derived: Vec<(u32, Box<[u32]>)> = Vec::new();
        for stratum in &self.strata {
            self.fixpoint(stratum, &mut rels, &mut set, &mut derived);
        }
        derived
            .into_iter()
            .map(|(p, args)| {
                (
                    self.pred_names[p as usize].clone(),
                    args.iter()
                        .map(|&o| self.names[o as usize].clone())
                        .collect(),
                )
            })
            .collect()
    }

    fn fixpoint(
        &self,
        rules: &[Rule],
        rels: &mut [Rel],
        set: &mut FxHashSet<(u32, Box<[u32]>)>,
        derived: &mut Vec<(u32, Box<[u32]>)>,
    ) {
        let mut lo: Vec<u32> = vec![0; rels.len()];
        let mut hi: Vec<u32> = rels.iter().map(|r| r.tuples.len() as u32).collect();
        let mut first = true;
        loop {
            let mut added: Vec<(u32, Box<[u32]>)> = Vec::new();
            for rule in rules {
                let passes: Vec<Option<usize>> = if first {
                    vec![None]
                } else {
                    (0..rule.occurrences).map(Some).collect()
                };
                for pass in passes {
                    let q = Query {
                        d: self,
                        rels,
                        set,
                        lo: &lo,
                        hi: &hi,
                        pass,
                    };
                    let mut b = vec![NONE; rule.slots];
                    q.solutions(&rule.body, &mut b, &mut |b| {
                        if rule.head_slots.iter().all(|&(s, t)| {
                            b[s as usize] != NONE
                                && self.type_bits[t as usize][b[s as usize] as usize]
                        }) {
                            let args: Box<[u32]> = rule
                                .head_slots
                                .iter()
                                .map(|&(s, _)| b[s as usize])
                                .collect();
                            if !set.contains(&(rule.head, args.clone())) {
                                added.push((rule.head, args));
                            }
                        }
                    });
                }
            }
            let mut any = false;
            lo.clone_from(&hi);
            for (p, args) in added {
                if set.insert((p, args.clone())) {
                    push(&mut rels[p as usize], args.clone());
                    derived.push((p, args));
                    any = true;
                }
            }
            if !any {
                return;
            }
            hi = rels.iter().map(|r| r.tuples.len() as u32).collect();
            first = false;
        }
    }
}

fn push(rel: &mut Rel, args: Box<[u32]>) {
    let id = rel.tuples.len() as u32;
    if rel.by_pos.len() < args.len() {
        rel.by_pos.resize_with(args.len(), FxHashMap::default);
    }
    for (pos, &o) in args.iter().enumerate() {
        rel.by_pos[pos].entry(o).or_default().push(id);
    }
    rel.tuples.push(args);
}

impl Compiler<'_> {
    fn type_id(&mut self, names: &[String]) -> u32 {
        if let Some(&t) = self.d.type_ids.get(names) {
            return t;
        }
        let n = self.d.names.len();
        let mut bits = vec![false; n];
        let mut members = Vec::new();
        for (i, name) in self.d.names.iter().enumerate() {
            if self.ancestors[name].iter().any(|a| names.contains(a)) {
                bits[i] = true;
                members.push(i as u32);
            }
        }
        let t = self.d.types.len() as u32;
        self.d.types.push(members);
        self.d.type_bits.push(bits);
        self.d.type_ids.insert(names.to_vec(), t);
        t
    }

    fn bind(&mut self, vs: &[Typed]) -> Vec<(u16, u32)> {
        vs.iter()
            .map(|v| {
                let slot = self.slots;
                self.slots += 1;
                self.scope.push((v.name.clone(), slot));
                (slot, self.type_id(&v.types))
            })
            .collect()
    }

    fn rule(&mut self, ax: &Axiom) -> Rule {
        let head_slots = self.bind(&ax.head.params);
        let body = self.formula(&ax.body);
        Rule {
            head: self.d.pred(&ax.head.name),
            head_slots,
            body,
            slots: self.slots as usize,
            occurrences: self.occurrences,
        }
    }

    fn term(&self, t: &Term) -> T {
        match t {
            Term::Var(v) => T::Var(
                self.scope
                    .iter()
                    .rev()
                    .find(|(n, _)| n == v)
                    .expect("bound variable")
                    .1,
            ),
            Term::Const(c) => T::Obj(self.d.objects.get(c).copied().unwrap_or(NONE)),
        }
    }

    fn formula(&mut self, f: &Formula) -> C {
        match f {
            Formula::True => C::True,
            Formula::Atom(a) => {
                let occ = self.own.contains(&a.predicate).then(|| {
                    self.occurrences += 1;
                    self.occurrences - 1
                });
                C::Atom {
                    pred: self.d.pred(&a.predicate),
                    args: a.args.iter().map(|t| self.term(t)).collect(),
                    occ,
                }
            }
            Formula::Equals(x, y, _) => C::Eq(self.term(x), self.term(y)),
            Formula::Not(c) => C::Not(Box::new(self.formula(c))),
            Formula::And(cs) => C::And(cs.iter().map(|c| self.formula(c)).collect()),
            Formula::Or(cs) => C::Or(cs.iter().map(|c| self.formula(c)).collect()),
            Formula::Imply(a, b) => C::Or(vec![C::Not(Box::new(self.formula(a))), self.formula(b)]),
            Formula::Exists(vs, body) | Formula::Forall(vs, body) => {
                let slots = self.bind(vs);
                let inner = Box::new(self.formula(body));
                self.scope.truncate(self.scope.len() - vs.len());
                if matches!(f, Formula::Exists(..)) {
                    C::Exists(slots, inner)
                } else {
                    C::Forall(slots, inner)
                }
            }
        }
    }
}

struct Query<'q> {
    d: &'q Derived,
    rels: &'q [Rel],
    set: &'q FxHashSet<(u32, Box<[u32]>)>,
    lo: &'q [u32],
    hi: &'q [u32],
    pass: Option<usize>,
}

fn val(t: T, b: &[u32]) -> u32 {
    match t {
        T::Obj(o) => o,
        T::Var(s) => b[s as usize],
    }
}

fn generates(c: &C) -> bool {
    matches!(
        c,
        C::Atom { .. } | C::And(_) | C::Or(_) | C::Exists(..) | C::Eq(..)
    )
}

impl Query<'_> {
    fn solutions(&self, c: &C, b: &mut Vec<u32>, out: &mut dyn FnMut(&mut Vec<u32>)) {
        match c {
            C::Atom { pred, args, occ } => self.atom(*pred, args, *occ, b, out),
            C::And(cs) => {
                let mut order: Vec<&C> = cs.iter().filter(|c| generates(c)).collect();
                order.extend(cs.iter().filter(|c| !generates(c)));
                self.conjunction(&order, b, out);
            }
            C::Or(cs) => cs.iter().for_each(|c| self.solutions(c, b, out)),
            C::Exists(vs, body) => self.solutions(body, b, &mut |bb| {
                if vs.iter().all(|&(s, t)| {
                    bb[s as usize] != NONE && self.d.type_bits[t as usize][bb[s as usize] as usize]
                }) {
                    out(bb);
                }
            }),
            C::Eq(x, y) => match (val(*x, b), val(*y, b), x, y) {
                (vx, NONE, _, T::Var(s)) | (NONE, vx, T::Var(s), _) if vx != NONE => {
                    b[*s as usize] = vx;
                    out(b);
                    b[*s as usize] = NONE;
                }
                _ => self.filter(c, b, out),
            },
            _ => self.filter(c, b, out),
        }
    }

    fn atom(
        &self,
        pred: u32,
        args: &[T],
        occ: Option<usize>,
        b: &mut Vec<u32>,
        out: &mut dyn FnMut(&mut Vec<u32>),
    ) {
        let p = pred as usize;
        let rel = &self.rels[p];
        let (lo, hi) = match (self.pass, occ) {
            (Some(k), Some(i)) if i < k => (0, self.lo[p]),
            (Some(k), Some(i)) if i == k => (self.lo[p], self.hi[p]),
            _ => (0, self.hi[p]),
        };
        let mut best: Option<&Vec<u32>> = None;
        for (pos, &t) in args.iter().enumerate() {
            let v = val(t, b);
            if v == NONE {
                continue;
            }
            match rel.by_pos.get(pos).and_then(|m| m.get(&v)) {
                None => return,
                Some(ids) if best.is_none_or(|x| ids.len() < x.len()) => best = Some(ids),
                _ => {}
            }
        }
        let mut visit = |id: u32, b: &mut Vec<u32>| {
            let tuple = &rel.tuples[id as usize];
            let mut newly: Vec<u16> = Vec::new();
            let ok = args.iter().zip(tuple.iter()).all(|(&t, &o)| match t {
                T::Obj(c) => c == o,
                T::Var(s) => match b[s as usize] {
                    NONE => {
                        b[s as usize] = o;
                        newly.push(s);
                        true
                    }
                    x => x == o,
                },
            });
            if ok {
                out(b);
            }
            for s in newly {
                b[s as usize] = NONE;
            }
        };
        match best {
            Some(ids) => {
                let start = ids.partition_point(|&i| i < lo);
                for &id in ids[start..].iter().take_while(|&&i| i < hi) {
                    visit(id, b);
                }
            }
            None => (lo..hi.min(rel.tuples.len() as u32)).for_each(|id| visit(id, b)),
        }
    }

    fn conjunction(&self, cs: &[&C], b: &mut Vec<u32>, out: &mut dyn FnMut(&mut Vec<u32>)) {
        let Some((first, rest)) = cs.split_first() else {
            return out(b);
        };
        self.solutions(first, b, &mut |bb| self.conjunction(rest, bb, out));
    }

    /// A test: its unbound free slots range over all objects, then it is evaluated.
    fn filter(&self, c: &C, b: &mut Vec<u32>, out: &mut dyn FnMut(&mut Vec<u32>)) {
        let mut free = Vec::new();
        free_slots(c, &mut free);
        free.retain(|&s| b[s as usize] == NONE);
        self.enumerate(c, &free, b, out);
    }

    fn enumerate(
        &self,
        c: &C,
        slots: &[u16],
        b: &mut Vec<u32>,
        out: &mut dyn FnMut(&mut Vec<u32>),
    ) {
        let Some((&s, rest)) = slots.split_first() else {
            if self.holds(c, b) {
                out(b);
            }
            return;
        };
        for o in 0..self.d.names.len() as u32 {
            b[s as usize] = o;
            self.enumerate(c, rest, b, out);
        }
        b[s as usize] = NONE;
    }

    fn holds(&self, c: &C, b: &mut Vec<u32>) -> bool {
        match c {
            C::True => true,
            C::Atom { pred, args, .. } => {
                let key: Box<[u32]> = args.iter().map(|&t| val(t, b)).collect();
                self.set.contains(&(*pred, key))
            }
            C::Eq(x, y) => val(*x, b) == val(*y, b),
            C::Not(c) => !self.holds(c, b),
            C::And(cs) => cs.iter().all(|c| self.holds(c, b)),
            C::Or(cs) => cs.iter().any(|c| self.holds(c, b)),
            C::Exists(vs, body) => self.quantify(vs, body, b, true),
            C::Forall(vs, body) => self.quantify(vs, body, b, false),
        }
    }

    fn quantify(&self, vs: &[(u16, u32)], body: &C, b: &mut Vec<u32>, exists: bool) -> bool {
        let Some((&(s, t), rest)) = vs.split_first() else {
            return self.holds(body, b);
        };
        let mut result = !exists;
        for &o in &self.d.types[t as usize] {
            b[s as usize] = o;
            if self.quantify(rest, body, b, exists) == exists {
                result = exists;
                break;
            }
        }
        b[s as usize] = NONE;
        result
    }
}

fn free_slots(c: &C, out: &mut Vec<u16>) {
    let add = |t: &T, out: &mut Vec<u16>| {
        if let T::Var(s) = t {
            if !out.contains(s) {
                out.push(*s);
            }
        }
    };
    match c {
        C::True => {}
        C::Atom { args, .. } => args.iter().for_each(|t| add(t, out)),
        C::Eq(x, y) => {
            add(x, out);
            add(y, out);
        }
        C::Not(c) => free_slots(c, out),
        C::And(cs) | C::Or(cs) => cs.iter().for_each(|c| free_slots(c, out)),
        C::Exists(vs, c) | C::Forall(vs, c) => {
            let mut inner = Vec::new();
            free_slots(c, &mut inner);
            for s in inner {
                if !vs.iter().any(|&(v, _)| v == s) && !out.contains(&s) {
                    out.push(s);
                }
            }
        }
    }
}
