//! Landmarks and the landmark-count heuristic (the LAMA planner's lmcount).
//!
//! Landmarks are found by backchaining from the goals as in Richter, Helmert and
//! Westphal's method: for a landmark, the *possible first achievers* are the achievers
//! whose preconditions are reachable in the delete relaxation without the landmark;
//! preconditions they all share are landmarks ordered greedy-necessarily before it, and
//! preconditions of one predicate that every first achiever has form a disjunctive
//! landmark (at most four facts, none a landmark itself, none in another disjunctive
//! landmark; one whose fact is later found to be a landmark becomes that fact, as in
//! Fast Downward's `lm_rhw`). A simple landmark's group of mutually exclusive facts
//! adds, as `lm_rhw`'s lookahead does, every fact of the group that all transition
//! paths from the initial fact to it pass through (module `dtg`). The heuristic
//! counts the landmarks not yet reached on the path to a state plus those reached but
//! needed again (false now, and a goal or greedy-necessary for an unreached
//! landmark); it is path-dependent, so reached sets are stored per state.

use super::dtg::Groups;
use crate::heuristic::{CostType, Heuristic};
use crate::mutex::Mutexes;
use crate::relaxation::Relaxation;
use crate::state::{Bits, StateId};
use crate::successor::applicable;
use crate::task::{Cost, FactId, OpId, Task};
use rustc_hash::FxHashMap;
use std::sync::Arc;
use std::time::Instant;

const MAX_LANDMARKS: usize = 20_000;
const MAX_DISJUNCTION: usize = 4;

/// A (possibly disjunctive) fact landmark.
#[derive(Clone, Debug, Default)]
pub struct Landmark {
    /// Facts; the landmark holds when any of them does.
    pub facts: Vec<FactId>,
    /// Whether it is a goal.
    pub goal: bool,
    /// Operators adding one of its facts.
    pub achievers: Vec<OpId>,
    /// Landmarks that must hold just before this one is first achieved.
    pub parents: Vec<u32>,
    /// The reverse of `parents`.
    pub children: Vec<u32>,
    /// Landmarks ordered reasonably before this one: reaching this one before them
    /// means losing it again (Hoffmann, Porteous and Sebastia).
    pub reasonable: Vec<u32>,
}

/// One way to add a fact: an operator (or an axiom, `op = None`) with preconditions.
struct Achiever {
    op: Option<OpId>,
    pre: Vec<FactId>,
}

/// The landmarks of a task with their orderings.
pub struct LandmarkGraph {
    /// All landmarks.
    pub landmarks: Vec<Landmark>,
    /// The relaxation the landmarks are facts of (complements included).
    pub relaxation: Relaxation,
}

struct Generator {
    goal: Vec<FactId>,
    adders: Vec<Vec<Achiever>>,
    /// Unary entries for reachability: (precondition list, effect, op or axiom).
    pre_of: Vec<Vec<u32>>,
    entries: Vec<(Vec<FactId>, FactId, Option<OpId>)>,
    init: Vec<bool>,
    predicate: Vec<u32>,
    graph: Vec<Landmark>,
    by_key: FxHashMap<Vec<FactId>, u32>,
    /// The disjunctive landmark each fact belongs to, if any.
    in_disjunction: FxHashMap<FactId, u32>,
    /// Mutex groups and their transitions, for the lookahead.
    groups: Groups,
}

impl LandmarkGraph {
    /// Finds the landmarks of `task`.
    pub fn generate(task: &Task) -> Self {
        Self::generate_until(task, None).expect("no deadline to pass")
    }

    /// [`LandmarkGraph::generate`], giving up (`None`) once `until` has passed.
    pub fn generate_until(task: &Task, until: Option<Instant>) -> Option<Self> {
        let relaxation = Relaxation::new_until(task, until)?;
        let mutexes = Mutexes::compute(task);
        let mut g = Generator::new(task, &relaxation, Groups::new(task, &mutexes));
        g.run(until)?;
        let mut landmarks = g.graph;
        for i in 0..landmarks.len() {
            for p in landmarks[i].parents.clone() {
                landmarks[p as usize].children.push(i as u32);
            }
        }
        super::reasonable::add_reasonable_orders(task, &relaxation, &mutexes, &mut landmarks);
        Some(LandmarkGraph {
            landmarks,
            relaxation,
        })
    }
}

impl Generator {
    fn new(task: &Task, relaxation: &Relaxation, groups: Groups) -> Self {
        let n = relaxation.num_facts();
        let mut adders: Vec<Vec<Achiever>> = (0..n).map(|_| Vec::new()).collect();
        let mut entries = Vec::new();
        let mut pre_of = vec![Vec::new(); n];
        for u in &relaxation.unary {
            adders[u.eff as usize].push(Achiever {
                op: u.op,
                pre: u.pre.clone(),
            });
            for &p in &u.pre {
                pre_of[p as usize].push(entries.len() as u32);
            }
            entries.push((u.pre.clone(), u.eff, u.op));
        }
        let mut predicates: FxHashMap<String, u32> = FxHashMap::default();
        let predicate = (0..n as FactId)
            .map(|f| {
                let name = relaxation.fact_name(task, f);
                let key: String = match name.strip_prefix("(not ") {
                    Some(rest) => format!("not {}", predicate_of(rest)),
                    None => predicate_of(&name).to_string(),
                };
                let k = predicates.len() as u32;
                *predicates.entry(key).or_insert(k)
            })
            .collect();
        let mut state = vec![0u64; crate::state::words_for(task.num_facts())];
        for &f in &task.init {
            state.set_bit(f);
        }
        crate::successor::SuccessorGenerator::new(task).complete(&mut state, &mut Vec::new());
        let init = (0..n as FactId)
            .map(|f| relaxation.holds(f, &state))
            .collect();
        Generator {
            goal: relaxation.goal.clone(),
            adders,
            pre_of,
            entries,
            init,
            predicate,
            graph: Vec::new(),
            by_key: FxHashMap::default(),
            in_disjunction: FxHashMap::default(),
            groups,
        }
    }

    fn add(&mut self, mut facts: Vec<FactId>, goal: bool) -> (u32, bool) {
        facts.sort_unstable();
        facts.dedup();
        if let Some(&id) = self.by_key.get(&facts) {
            self.graph[id as usize].goal |= goal;
            return (id, false);
        }
        let id = self.graph.len() as u32;
        let achievers = self.achievers_of(&facts);
        self.by_key.insert(facts.clone(), id);
        self.graph.push(Landmark {
            facts,
            goal,
            achievers,
            ..Landmark::default()
        });
        (id, true)
    }

    /// The operators adding one of `facts`, in id order.
    fn achievers_of(&self, facts: &[FactId]) -> Vec<OpId> {
        let mut achievers: Vec<OpId> = facts
            .iter()
            .flat_map(|&f| self.adders[f as usize].iter().filter_map(|a| a.op))
            .collect();
        achievers.sort_unstable();
        achievers.dedup();
        achievers
    }

    /// The simple landmark `p`, found or added; whether it is to be backchained from.
    /// A disjunctive landmark holding `p` becomes `p`, as in Fast Downward's RHW: its
    /// orderings before other landmarks are dropped (they held for the disjunction,
    /// not for `p` alone), and it is backchained from again.
    fn add_simple(&mut self, p: FactId) -> (u32, bool) {
        if let Some(&id) = self.by_key.get(&vec![p]) {
            return (id, false);
        }
        let Some(&d) = self.in_disjunction.get(&p) else {
            return self.add(vec![p], false);
        };
        let old = std::mem::replace(&mut self.graph[d as usize].facts, vec![p]);
        self.by_key.remove(&old);
        self.by_key.insert(vec![p], d);
        for f in &old {
            self.in_disjunction.remove(f);
        }
        self.graph[d as usize].achievers = self.achievers_of(&[p]);
        for lm in &mut self.graph {
            lm.parents.retain(|&q| q != d);
        }
        (d, true)
    }

    /// Facts reachable in the delete relaxation when no achiever of `excluded` is used.
    fn reachable_without(&self, excluded: &[FactId]) -> Vec<bool> {
        let n = self.init.len();
        let mut banned_ops = rustc_hash::FxHashSet::default();
        for &f in excluded {
            banned_ops.extend(self.adders[f as usize].iter().filter_map(|a| a.op));
        }
        let mut reached = vec![false; n];
        let mut unsat: Vec<u32> = self.entries.iter().map(|e| e.0.len() as u32).collect();
        let mut stack: Vec<FactId> = Vec::new();
        let allowed = |e: usize| {
            let (_, eff, op) = &self.entries[e];
            !excluded.contains(eff) && op.is_none_or(|o| !banned_ops.contains(&o))
        };
        for (f, r) in reached.iter_mut().enumerate() {
            if self.init[f] && !excluded.contains(&(f as FactId)) {
                *r = true;
                stack.push(f as FactId);
            }
        }
        for e in 0..self.entries.len() {
            if unsat[e] == 0 && allowed(e) && !reached[self.entries[e].1 as usize] {
                reached[self.entries[e].1 as usize] = true;
                stack.push(self.entries[e].1);
            }
        }
        while let Some(f) = stack.pop() {
            for &e in &self.pre_of[f as usize] {
                let e = e as usize;
                unsat[e] -= 1;
                let eff = self.entries[e].1 as usize;
                if unsat[e] == 0 && allowed(e) && !reached[eff] {
                    reached[eff] = true;
                    stack.push(eff as FactId);
                }
            }
        }
        reached
    }

    /// Backchains from the goals; `None` once `until` has passed.
    fn run(&mut self, until: Option<Instant>) -> Option<()> {
        let mut queue: Vec<u32> = Vec::new();
        for g in self.goal.clone() {
            let (id, new) = self.add(vec![g], true);
            if new {
                queue.push(id);
            }
        }
        let mut head = 0;
        while head < queue.len() && self.graph.len() < MAX_LANDMARKS {
            if until.is_some_and(|t| Instant::now() >= t) {
                return None;
            }
            let l = queue[head];
            head += 1;
            let facts = self.graph[l as usize].facts.clone();
            if facts.iter().any(|&f| self.init[f as usize]) {
                continue;
            }
            let reach = self.reachable_without(&facts);
            let first: Vec<&Achiever> = facts
                .iter()
                .flat_map(|&f| &self.adders[f as usize])
                .filter(|a| a.pre.iter().all(|&p| reach[p as usize]))
                .collect();
            if first.is_empty() {
                continue;
            }
            let mut shared: Vec<FactId> = first[0].pre.clone();
            for a in &first[1..] {
                shared.retain(|p| a.pre.contains(p));
            }
            let disjunctions = self.disjunctions(&first, &shared);
            for p in shared.into_iter().filter(|p| !facts.contains(p)) {
                let (id, new) = self.add_simple(p);
                self.order(id, l);
                if new {
                    queue.push(id);
                }
            }
            // Facts every transition path to the landmark passes (ordered naturally
            // before it, which the count does not use: no greedy-necessary order).
            if let [d] = facts[..] {
                for p in self.groups.lookahead(d, &reach) {
                    let (id, new) = self.add_simple(p);
                    if new {
                        queue.push(id);
                    }
                }
            }
            for d in disjunctions {
                if d.iter().any(|&f| self.by_key.contains_key(&vec![f])) {
                    continue;
                }
                // As Fast Downward's RHW: a disjunction that overlaps another one
                // without being it is not added.
                let known = self.by_key.contains_key(&d);
                if !known && d.iter().any(|f| self.in_disjunction.contains_key(f)) {
                    continue;
                }
                let (id, new) = self.add(d, false);
                self.order(id, l);
                if new {
                    for &f in &self.graph[id as usize].facts {
                        self.in_disjunction.insert(f, id);
                    }
                    queue.push(id);
                }
            }
        }
        Some(())
    }

    fn order(&mut self, before: u32, after: u32) {
        if before != after && !self.graph[after as usize].parents.contains(&before) {
            self.graph[after as usize].parents.push(before);
        }
    }

    /// Per predicate: when every first achiever has a precondition of it (and none is
    /// shared), the union of those preconditions, if small and false initially.
    fn disjunctions(&self, first: &[&Achiever], shared: &[FactId]) -> Vec<Vec<FactId>> {
        // Per predicate: the union of the preconditions, and how many achievers have one.
        let mut by_pred: FxHashMap<u32, (Vec<FactId>, usize)> = FxHashMap::default();
        for a in first {
            let mut preds_here: Vec<u32> = Vec::new();
            for &p in a.pre.iter().filter(|p| !shared.contains(p)) {
                let pred = self.predicate[p as usize];
                let entry = by_pred.entry(pred).or_default();
                if !entry.0.contains(&p) {
                    entry.0.push(p);
                }
                if !preds_here.contains(&pred) {
                    preds_here.push(pred);
                    entry.1 += 1;
                }
            }
        }
        let mut out: Vec<Vec<FactId>> = by_pred
            .into_values()
            .filter(|(facts, covered)| {
                *covered == first.len()
                    && (2..=MAX_DISJUNCTION).contains(&facts.len())
                    && facts.iter().all(|&f| !self.init[f as usize])
            })
            .map(|(mut facts, _)| {
                facts.sort_unstable();
                facts
            })
            .collect();
        out.sort();
        out
    }
}

/// The landmark-count heuristic.
pub struct LandmarkCount {
    task: Arc<Task>,
    graph: LandmarkGraph,
    cost: Vec<Cost>,
    words: usize,
    reached: Vec<u64>,
    has_reached: Vec<bool>,
    pending: Option<(StateId, StateId)>,
    preferred: bool,
    /// Scratch of an evaluation: the landmarks that hold in the state, and the state's
    /// reached set.
    holding: Vec<u64>,
    reached_here: Vec<u64>,
}

impl LandmarkCount {
    /// Generates the landmarks of `task`. With `preferred`, applicable achievers of
    /// the landmarks to achieve next are preferred operators (LAMA itself does not use
    /// them: `lmcount(pref=false)`).
    pub fn new(task: Arc<Task>, cost_type: CostType, preferred: bool) -> Self {
        Self::new_until(task, cost_type, preferred, None).expect("no deadline to pass")
    }

    /// [`LandmarkCount::new`], giving up (`None`) once `until` has passed.
    pub fn new_until(
        task: Arc<Task>,
        cost_type: CostType,
        preferred: bool,
        until: Option<Instant>,
    ) -> Option<Self> {
        let graph = LandmarkGraph::generate_until(&task, until)?;
        let ls = &graph.landmarks;
        tracing::debug!(
            landmarks = ls.len(),
            disjunctive = ls.iter().filter(|l| l.facts.len() > 1).count(),
            orderings = ls
                .iter()
                .map(|l| l.parents.len() + l.reasonable.len())
                .sum::<usize>(),
            "landmark graph"
        );
        if tracing::enabled!(tracing::Level::TRACE) {
            for (i, l) in ls.iter().enumerate() {
                let facts: Vec<_> = (l.facts.iter())
                    .map(|&f| graph.relaxation.fact_name(&task, f))
                    .collect();
                tracing::trace!(id = i, facts = %facts.join(" | "), goal = l.goal, parents = ?l.parents, "landmark");
            }
        }
        let cost = graph
            .landmarks
            .iter()
            .map(|l| match cost_type {
                CostType::One => 1,
                _ => l
                    .achievers
                    .iter()
                    .map(|&o| cost_type.cost(&task, &task.operators[o as usize]))
                    .min()
                    .unwrap_or(0),
            })
            .collect();
        let words = graph.landmarks.len().div_ceil(64).max(1);
        Some(LandmarkCount {
            task,
            graph,
            cost,
            words,
            reached: Vec::new(),
            has_reached: Vec::new(),
            pending: None,
            preferred,
            holding: vec![0; words],
            reached_here: vec![0; words],
        })
    }

    /// The landmark graph.
    pub fn graph(&self) -> &LandmarkGraph {
        &self.graph
    }

    fn slot(&mut self, id: StateId) -> usize {
        let i = id as usize;
        if self.has_reached.len() <= i {
            self.has_reached.resize(i + 1, false);
            self.reached.resize((i + 1) * self.words, 0);
        }
        i * self.words
    }

    fn holds(&self, l: usize, state: &[u64]) -> bool {
        let r = &self.graph.relaxation;
        self.graph.landmarks[l]
            .facts
            .iter()
            .any(|&f| r.holds(f, state))
    }
}

impl Heuristic for LandmarkCount {
    fn name(&self) -> &'static str {
        "lmcount"
    }

    fn has_preferred(&self) -> bool {
        self.preferred
    }

    fn notify_transition(&mut self, parent: StateId, _op: OpId, child: StateId) {
        self.pending = Some((parent, child));
    }

    fn evaluate(
        &mut self,
        state: &[u64],
        id: StateId,
        preferred: Option<&mut Vec<OpId>>,
    ) -> Option<Cost> {
        let n = self.graph.landmarks.len();
        let at = self.slot(id);
        let w = self.words;
        if let Some((parent, child)) = self.pending.take() {
            if child == id
                && self
                    .has_reached
                    .get(parent as usize)
                    .copied()
                    .unwrap_or(false)
            {
                let p = parent as usize * w;
                for k in 0..w {
                    self.reached[at + k] |= self.reached[p + k];
                }
            }
        }
        let mut holding = std::mem::take(&mut self.holding);
        holding.fill(0);
        for l in 0..n {
            if self.holds(l, state) {
                holding.set_bit(l as u32);
            }
        }
        for (r, h) in self.reached[at..at + w].iter_mut().zip(&holding) {
            *r |= h;
        }
        self.has_reached[id as usize] = true;
        let mut reached = std::mem::take(&mut self.reached_here);
        reached.copy_from_slice(&self.reached[at..at + w]);
        let mut h = 0;
        let mut interesting = Vec::new();
        let wants_preferred = preferred.is_some();
        for l in 0..n {
            let lm = &self.graph.landmarks[l];
            if !reached.bit(l as u32) {
                h += self.cost[l];
                if wants_preferred && lm.parents.iter().all(|&p| reached.bit(p)) {
                    interesting.push(l);
                }
            } else if !holding.bit(l as u32)
                && (lm.goal || lm.children.iter().any(|&c| !reached.bit(c)))
            {
                h += self.cost[l];
                if wants_preferred {
                    interesting.push(l);
                }
            } else if lm.reasonable.iter().any(|&p| !reached.bit(p)) {
                h += self.cost[l];
            }
        }
        self.holding = holding;
        self.reached_here = reached;
        if let Some(pref) = preferred {
            for l in interesting {
                for &o in &self.graph.landmarks[l].achievers {
                    if applicable(&self.task.operators[o as usize], state) {
                        pref.push(o);
                    }
                }
            }
        }
        Some(h)
    }
}

/// `on` for `(on a b)`.
fn predicate_of(name: &str) -> &str {
    name.trim_start_matches('(')
        .split([' ', ')'])
        .next()
        .unwrap_or("")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, state, TaskBuilder};

    /// a → b → c → g, each step deleting where it came from.
    fn chain() -> Arc<Task> {
        let t = TaskBuilder::new(&["(at a)", "(at b)", "(at c)", "(g)"], &[])
            .op("(ab)", 1, &["(at a)"], &["(at b)"], &["(at a)"])
            .op("(bc)", 1, &["(at b)"], &["(at c)"], &["(at b)"])
            .op("(cg)", 1, &["(at c)"], &["(g)"], &[])
            .init(&["(at a)"])
            .goal(&["(g)"], &[])
            .build();
        Arc::new(t)
    }

    /// Each landmark as its facts' names, with its parents' first facts.
    fn described(task: &Task, graph: &LandmarkGraph) -> Vec<String> {
        let name = |l: &Landmark| {
            let facts: Vec<_> = l
                .facts
                .iter()
                .map(|&f| task.facts[f as usize].as_str())
                .collect();
            facts.join("|")
        };
        graph
            .landmarks
            .iter()
            .map(|l| {
                let parents: Vec<_> = l
                    .parents
                    .iter()
                    .map(|&p| name(&graph.landmarks[p as usize]))
                    .collect();
                format!(
                    "{}{} after [{}]",
                    name(l),
                    if l.goal { " (goal)" } else { "" },
                    parents.join(", ")
                )
            })
            .collect()
    }

    #[test]
    fn backchaining_finds_the_shared_preconditions_in_order() {
        let t = chain();
        let g = LandmarkGraph::generate(&t);
        assert_eq!(
            described(&t, &g),
            [
                "(g) (goal) after [(at c)]",
                "(at c) after [(at b)]",
                "(at b) after [(at a)]",
                "(at a) after []",
            ]
        );
    }

    #[test]
    fn a_fact_every_transition_path_passes_is_a_landmark() {
        // p goes a → b, then through one of two different places to c: no precondition
        // is shared by both achievers of (at-c p), nor are theirs of one predicate, but
        // every path of p's places passes (at-b p).
        let t = TaskBuilder::new(
            &["(at-a p)", "(at-b p)", "(via1 p)", "(via2 p)", "(at-c p)"],
            &[],
        )
        .op("(ab)", 1, &["(at-a p)"], &["(at-b p)"], &["(at-a p)"])
        .op("(b1)", 1, &["(at-b p)"], &["(via1 p)"], &["(at-b p)"])
        .op("(b2)", 1, &["(at-b p)"], &["(via2 p)"], &["(at-b p)"])
        .op("(1c)", 1, &["(via1 p)"], &["(at-c p)"], &["(via1 p)"])
        .op("(2c)", 1, &["(via2 p)"], &["(at-c p)"], &["(via2 p)"])
        .init(&["(at-a p)"])
        .goal(&["(at-c p)"], &[])
        .build();
        let g = LandmarkGraph::generate(&t);
        assert_eq!(
            described(&t, &g),
            [
                "(at-c p) (goal) after []",
                "(at-b p) after [(at-a p)]",
                "(at-a p) after []",
            ]
        );
    }

    #[test]
    fn achievers_of_one_predicate_give_a_disjunctive_landmark() {
        let t = TaskBuilder::new(&["(at a)", "(at b)", "(at c)", "(at d)", "(g)"], &[])
            .op("(ab)", 1, &["(at a)"], &["(at b)"], &[])
            .op("(bc)", 1, &["(at b)"], &["(at c)"], &[])
            .op("(bd)", 1, &["(at b)"], &["(at d)"], &[])
            .op("(cg)", 1, &["(at c)"], &["(g)"], &[])
            .op("(dg)", 1, &["(at d)"], &["(g)"], &[])
            .init(&["(at a)"])
            .goal(&["(g)"], &[])
            .build();
        let g = LandmarkGraph::generate(&t);
        assert_eq!(
            described(&t, &g),
            [
                "(g) (goal) after [(at c)|(at d)]",
                "(at c)|(at d) after [(at b)]",
                "(at b) after [(at a)]",
                "(at a) after []",
            ]
        );
        assert_eq!(names(&t, &g.landmarks[1].achievers), ["(bc)", "(bd)"]);
    }

    #[test]
    fn a_disjunction_overlapping_another_is_not_a_landmark() {
        let facts = ["(at a)", "(at c)", "(at d)", "(at e)", "(g1)", "(g2)"];
        let t = TaskBuilder::new(&facts, &[])
            .op("(ac)", 1, &["(at a)"], &["(at c)"], &[])
            .op("(ad)", 1, &["(at a)"], &["(at d)"], &[])
            .op("(ae)", 1, &["(at a)"], &["(at e)"], &[])
            .op("(cg1)", 1, &["(at c)"], &["(g1)"], &[])
            .op("(dg1)", 1, &["(at d)"], &["(g1)"], &[])
            .op("(dg2)", 1, &["(at d)"], &["(g2)"], &[])
            .op("(eg2)", 1, &["(at e)"], &["(g2)"], &[])
            .init(&["(at a)"])
            .goal(&["(g1)", "(g2)"], &[])
            .build();
        let g = LandmarkGraph::generate(&t);
        // (at d)|(at e) would share (at d) with (at c)|(at d): Fast Downward's RHW
        // leaves it out, and so do we.
        assert_eq!(
            described(&t, &g),
            [
                "(g1) (goal) after [(at c)|(at d)]",
                "(g2) (goal) after []",
                "(at c)|(at d) after [(at a)]",
                "(at a) after []",
            ]
        );
    }

    #[test]
    fn a_disjunction_with_a_fact_found_to_be_a_landmark_becomes_that_fact() {
        let facts = ["(at a)", "(at c)", "(at d)", "(g1)", "(g2)"];
        let t = TaskBuilder::new(&facts, &[])
            .op("(ac)", 1, &["(at a)"], &["(at c)"], &[])
            .op("(ad)", 1, &["(at a)"], &["(at d)"], &[])
            .op("(cg1)", 1, &["(at c)"], &["(g1)"], &[])
            .op("(dg1)", 1, &["(at d)"], &["(g1)"], &[])
            .op("(dg2)", 1, &["(at d)"], &["(g2)"], &[])
            .init(&["(at a)"])
            .goal(&["(g1)", "(g2)"], &[])
            .build();
        let g = LandmarkGraph::generate(&t);
        // g1 first gives (at c)|(at d); g2 then needs (at d) itself. The ordering
        // before g1 held for the disjunction only, so it goes.
        assert_eq!(
            described(&t, &g),
            [
                "(g1) (goal) after []",
                "(g2) (goal) after [(at d)]",
                "(at d) after [(at a)]",
                "(at a) after []",
            ]
        );
        assert_eq!(names(&t, &g.landmarks[2].achievers), ["(ad)"]);
    }

    #[test]
    fn the_count_falls_along_a_path_and_prefers_the_next_achievers() {
        let t = chain();
        let mut h = LandmarkCount::new(t.clone(), CostType::One, true);
        let mut preferred = Vec::new();
        assert_eq!(
            h.evaluate(&state(&t, &["(at a)"]), 0, Some(&mut preferred)),
            Some(3)
        );
        assert_eq!(names(&t, &preferred), ["(ab)"]);
        // Reached landmarks are inherited along the path; (at a) and (at b), false
        // again, are not needed again.
        let path = [
            (0, 1, &["(at b)"][..], 2),
            (1, 2, &["(at c)"], 1),
            (2, 3, &["(at c)", "(g)"], 0),
        ];
        for (parent, child, facts, expected) in path {
            h.notify_transition(parent, 0, child);
            assert_eq!(h.evaluate(&state(&t, facts), child, None), Some(expected));
        }
        // Reached without its path, (at c) alone has nothing reached before it.
        assert_eq!(h.evaluate(&state(&t, &["(at c)"]), 9, None), Some(3));
    }

    #[test]
    fn a_goal_landmark_reached_and_lost_is_counted_again() {
        let t = TaskBuilder::new(&["(p)", "(q)"], &[])
            .op("(get-p)", 1, &[], &["(p)"], &["(q)"])
            .op("(get-q)", 1, &["(p)"], &["(q)"], &[])
            .goal(&["(p)", "(q)"], &[])
            .build();
        let t = Arc::new(t);
        let mut h = LandmarkCount::new(t.clone(), CostType::One, false);
        assert_eq!(h.evaluate(&state(&t, &[]), 0, None), Some(2));
        h.notify_transition(0, 0, 1);
        assert_eq!(h.evaluate(&state(&t, &["(p)"]), 1, None), Some(1));
        h.notify_transition(1, 1, 2);
        assert_eq!(h.evaluate(&state(&t, &["(p)", "(q)"]), 2, None), Some(0));
        h.notify_transition(2, 0, 3);
        assert_eq!(
            h.evaluate(&state(&t, &["(p)"]), 3, None),
            Some(1),
            "q lost again"
        );
    }
}
