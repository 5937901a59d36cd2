//! The focused algorithm with optimistic objects (PDDLStream's `focused` / `binding`).
//!
//! Instead of calling every stream, each stream instance whose domain holds in the
//! real-or-optimistic facts is given *optimistic* output objects (one tuple per
//! instance, stable across iterations) and its certified facts hold optimistically, up
//! to the complexity limit. The classical planner searches this optimistic task
//! (unevaluated costs count 0). The optimistic facts the plan uses, and recursively the
//! optimistic facts their instances need, form the *stream plan*; it is evaluated in
//! order, real outputs are bound to the optimistic objects downstream, and every
//! instance called is disabled until the complexity limit rises. A plan that needs no
//! optimistic fact is a solution. When the optimistic task has no plan, the limit rises
//! and disabled instances are enabled again; when nothing was disabled and nothing was
//! cut off by the limit, the problem is infeasible.

use crate::bindings::StreamMap;
use crate::preimage::{Need, Preimage};
use crate::problem::{Fact, StreamProblem};
use crate::report::{Outcome, Report};
use crate::session::{ByArgs, Extra, RawPlan, Session};
use crate::store::{ground, FactStore};
use crate::value::ObjectId;
use crate::Options;
use crate::SolveError;
use pddl::ast::{Formula, Term};
use rustc_hash::{FxHashMap, FxHashSet};

/// Optimistic objects have ids from here on.
pub(crate) const OPT: ObjectId = 1 << 30;

/// What an entry of a stream plan does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Calls a stream.
    Stream,
    /// Applies a `:rule` (nothing to call).
    Rule,
    /// Evaluates an external predicate that the plan needs to be false.
    Check,
}

#[derive(Clone)]
pub(crate) struct Achiever {
    /// The stream's index, the rule's, or the external predicate's.
    pub stream: usize,
    pub kind: Kind,
    pub inputs: Vec<ObjectId>,
    pub outputs: Vec<ObjectId>,
    pub complexity: u32,
    /// For a stream with `:fluents`: the facts of those predicates in the state of
    /// the step that first needs it (optimistic objects bound when it is called).
    pub fluents: Vec<Fact>,
}

/// One optimistic exploration.
pub(crate) struct Optimistic {
    store: FactStore,
    achiever: FxHashMap<Fact, usize>,
    /// The optimistic facts in the order they were reached.
    facts: Vec<Fact>,
    pub achievers: Vec<Achiever>,
    /// Whether the complexity limit cut something off.
    pub limited: bool,
}

/// Solves a stream problem with the focused algorithm.
pub fn solve_focused(
    problem: &mut StreamProblem,
    map: &StreamMap,
    options: &Options,
) -> Result<Report, SolveError> {
    let start = options.clock.now();
    let mut f = Focused::new(Session::new(problem, map, options)?);
    let mut level = options.initial_level;
    // Whether the stream plan takes real facts as witnesses of quantified conditions.
    let mut lean = true;
    loop {
        if options.out_of_time(start) {
            return Ok(f.fail(Outcome::Timeout));
        }
        f.prepare(level);
        let o = f.explore(level);
        let extra = f.extra(&o);
        let Some(raw) = f.s.search_raw(start, Some(&extra))? else {
            tracing::debug!(
                level,
                optimistic_facts = extra.facts.len(),
                disabled = f.disabled.len(),
                "focused: no optimistic plan"
            );
            if options.verbose {
                eprintln!(
                    "level {level}: no optimistic plan ({} optimistic facts, {} disabled)",
                    extra.facts.len(),
                    f.disabled.len()
                );
            }
            if f.disabled.is_empty() && !o.limited {
                return Ok(f.fail(Outcome::Infeasible));
            }
            if !f.raise(&mut level, options.max_level) {
                return Ok(f.fail(Outcome::LevelLimit));
            }
            lean = true;
            continue;
        };
        let stream_plan = f.stream_plan(&o, &raw, lean);
        if stream_plan.is_empty() {
            let checked = if lean {
                f.s.checked_binding(&raw)
            } else {
                f.s.checked_plan(&raw)
            };
            if let Some(plan) = checked {
                return Ok(f.s.report(Outcome::Solved(plan)));
            }
            if lean {
                lean = false;
                continue;
            }
            // Nothing left to evaluate for this plan: only a higher level can help.
            if !f.raise(&mut level, options.max_level) {
                return Ok(f.fail(Outcome::LevelLimit));
            }
            lean = true;
            continue;
        }
        tracing::debug!(
            level,
            steps = raw.steps.len(),
            stream_calls = stream_plan.len(),
            "focused: optimistic plan"
        );
        if options.verbose {
            eprintln!(
                "level {level}: optimistic plan of {} steps needs {} stream call(s)",
                raw.steps.len(),
                stream_plan.len()
            );
        }
        // When every call succeeded, the optimistic plan with the real outputs bound
        // is a candidate solution (PDDLStream's binding), checked on the real facts and
        // taken if its real cost is no more than the optimistic one (which bounds every
        // plan's cost from below); otherwise the search runs again on the new facts.
        if let Some(bound) = f.evaluate(&stream_plan, raw.cost) {
            match f.s.checked_binding(&f.bind(&raw, &bound)) {
                Some(plan) if plan.cost <= raw.cost + 1e-9 => {
                    return Ok(f.s.report(Outcome::Solved(plan)));
                }
                Some(_) => {}
                None => lean = false,
            }
        }
    }
}

pub(crate) struct Focused<'p> {
    pub s: Session<'p>,
    /// Optimistic outputs per (stream, inputs), stable across explorations.
    outputs: FxHashMap<(usize, Vec<ObjectId>), Vec<ObjectId>>,
    names: Vec<String>,
    pub disabled: FxHashSet<usize>,
    /// The failed instance that stopped the cheapest optimistic plan, with its cost.
    pub blocked: Option<(f64, usize)>,
}

impl<'p> Focused<'p> {
    /// A focused run over a new session.
    pub fn new(s: Session<'p>) -> Self {
        Focused {
            s,
            outputs: FxHashMap::default(),
            names: Vec::new(),
            disabled: FxHashSet::default(),
            blocked: None,
        }
    }

    /// The report of a solve that found no plan, naming the stream instance that
    /// blocked the cheapest optimistic plan.
    pub fn fail(self, outcome: Outcome) -> Report {
        let mut s = self.s;
        if let Some((cost, ri)) = self.blocked {
            let inst = &s.instances[ri];
            let name = &s.problem.streams.streams[inst.stream].name;
            let inputs: Vec<&str> = inst
                .inputs
                .iter()
                .map(|&o| s.problem.objects.get(o).name.as_str())
                .collect();
            s.stats.blocked_by = Some(format!(
                "the cheapest optimistic plan (cost {cost}) was blocked by stream `{name}` on ({}), which failed {} call(s)",
                inputs.join(", "),
                inst.calls
            ));
        }
        s.report(outcome)
    }

    /// Brings the real facts up to date for an optimistic search at `level`: rules,
    /// eager streams, cost values and external predicates.
    pub fn prepare(&mut self, level: u32) {
        self.s.stats.levels = self.s.stats.levels.max(level + 1);
        self.s.apply_rules();
        self.s.call_eager(level);
        self.s.apply_rules();
        self.s.evaluate_functions_and_predicates();
    }

    /// The instance a stream-plan entry calls on real `inputs`. A stream with
    /// `:fluents` has an instance per state (its fluent facts bound; `None` if one
    /// names an optimistic object not bound yet), and its instance on the inputs alone
    /// is disabled, so that the optimistic search looks elsewhere until the level rises.
    pub fn plan_instance(
        &mut self,
        ach: &Achiever,
        inputs: Vec<ObjectId>,
        bound: &FxHashMap<ObjectId, ObjectId>,
    ) -> Option<usize> {
        if self.s.problem.streams.streams[ach.stream]
            .fluents
            .is_empty()
        {
            return Some(self.s.instance(ach.stream, inputs, ach.complexity));
        }
        let mut fluents = ach
            .fluents
            .iter()
            .map(|(p, args)| Some((p.clone(), real_inputs(args, bound)?)))
            .collect::<Option<Vec<Fact>>>()?;
        fluents.sort_unstable();
        let plain = self.s.instance(ach.stream, inputs.clone(), ach.complexity);
        self.disabled.insert(plain);
        Some(
            self.s
                .fluent_instance(ach.stream, inputs, fluents, ach.complexity),
        )
    }

    /// Records that instance `ri` failed on an optimistic plan of cost `cost`, if that
    /// plan is the cheapest blocked so far.
    pub fn note_blocked(&mut self, cost: f64, ri: usize) {
        if self.blocked.is_none_or(|(c, _)| cost < c) {
            self.blocked = Some((cost, ri));
        }
    }

    /// Raises the complexity level and enables every disabled instance again; false
    /// at the limit.
    pub fn raise(&mut self, level: &mut u32, max: u32) -> bool {
        if *level >= max {
            return false;
        }
        *level += 1;
        self.disabled.clear();
        true
    }

    /// The optimistic facts reachable at complexity `level`: every stream instance
    /// whose domain holds (and the rules) applied with optimistic outputs until
    /// nothing new is reached, each fact with the instance that achieves it.
    pub fn explore(&mut self, level: u32) -> Optimistic {
        let mut o = Optimistic {
            store: self.s.facts.clone(),
            achiever: FxHashMap::default(),
            facts: Vec::new(),
            achievers: Vec::new(),
            limited: false,
        };
        let mut seen: ByArgs<()> = ByArgs::default();
        loop {
            let mut changed = false;
            for si in 0..self.s.problem.streams.streams.len() {
                let decl = &self.s.problem.streams.streams[si];
                for (inputs, cx) in
                    o.store
                        .bindings(&decl.inputs, &decl.domain, &self.s.problem.objects)
                {
                    let Some(cx) = self.further_complexity(si, &inputs, cx) else {
                        continue;
                    };
                    if cx + 1 > level {
                        o.limited = true;
                        continue;
                    }
                    if seen.get(si, &inputs).is_some() {
                        continue;
                    }
                    seen.insert(si, inputs.clone(), ());
                    let outputs = self.optimistic_outputs(si, &inputs);
                    changed |= self.certify(&mut o, si, inputs, outputs, cx);
                }
            }
            changed |= self.apply_rules_optimistically(&mut o);
            if !changed {
                return o;
            }
        }
    }

    /// The complexity of stream `si`'s next result on `inputs`, whose facts have
    /// complexity `cx`: a further result of a known instance costs its calls so far;
    /// `None` for an instance disabled or exhausted.
    fn further_complexity(&self, si: usize, inputs: &[ObjectId], cx: u32) -> Option<u32> {
        if !inputs.iter().all(|&x| x < OPT) {
            return Some(cx);
        }
        let Some(&ri) = self.s.known.get(si, inputs) else {
            return Some(cx);
        };
        let inst = &self.s.instances[ri];
        if self.disabled.contains(&ri) || inst.exhausted {
            return None;
        }
        Some(cx + inst.calls)
    }

    /// The optimistic objects standing for stream `si`'s outputs on `inputs`, named
    /// once per instance (once per stream for a shared-output stream).
    fn optimistic_outputs(&mut self, si: usize, inputs: &[ObjectId]) -> Vec<ObjectId> {
        let decl = &self.s.problem.streams.streams[si];
        let n_out = decl.outputs.len();
        let names = &mut self.names;
        let key = if self.s.map.shared.contains(&decl.name) {
            Vec::new()
        } else {
            inputs.to_vec()
        };
        self.outputs
            .entry((si, key))
            .or_insert_with(|| {
                (0..n_out)
                    .map(|_| {
                        names.push(format!("#o{}", names.len()));
                        OPT + names.len() as ObjectId - 1
                    })
                    .collect()
            })
            .clone()
    }

    /// Adds the facts stream `si` certifies on `inputs` and `outputs` to `o`, at
    /// complexity `cx + 1`, with the stream as their achiever; whether any was new.
    fn certify(
        &self,
        o: &mut Optimistic,
        si: usize,
        inputs: Vec<ObjectId>,
        outputs: Vec<ObjectId>,
        cx: u32,
    ) -> bool {
        let decl = &self.s.problem.streams.streams[si];
        let vars: Vec<String> = decl.inputs.iter().chain(&decl.outputs).cloned().collect();
        let binding: Vec<ObjectId> = inputs.iter().chain(&outputs).copied().collect();
        let idx = o.achievers.len();
        let mut changed = false;
        for atom in &decl.certified {
            let fact = ground(atom, &vars, &binding, &self.s.problem.objects);
            if o.store.add(fact.clone(), cx + 1) {
                o.facts.push(fact.clone());
                o.achiever.insert(fact, idx);
                changed = true;
            }
        }
        o.achievers.push(Achiever {
            stream: si,
            kind: Kind::Stream,
            inputs,
            outputs,
            complexity: cx,
            fluents: Vec::new(),
        });
        changed
    }

    /// Applies the rules to the optimistic facts, recording each application.
    fn apply_rules_optimistically(&self, o: &mut Optimistic) -> bool {
        let mut changed = false;
        for (ri, rule) in self.s.problem.streams.rules.iter().enumerate() {
            for (inputs, cx) in
                o.store
                    .bindings(&rule.inputs, &rule.domain, &self.s.problem.objects)
            {
                let idx = o.achievers.len();
                let mut used = false;
                for atom in &rule.certified {
                    let fact = ground(atom, &rule.inputs, &inputs, &self.s.problem.objects);
                    if o.store.add(fact.clone(), cx) {
                        o.facts.push(fact.clone());
                        o.achiever.insert(fact, idx);
                        used = true;
                    }
                }
                if used {
                    o.achievers.push(Achiever {
                        stream: ri,
                        kind: Kind::Rule,
                        inputs,
                        outputs: Vec::new(),
                        complexity: cx,
                        fluents: Vec::new(),
                    });
                    changed = true;
                }
            }
        }
        changed
    }

    /// The optimistic objects and facts to add to the classical problem; a cost not
    /// evaluated yet takes its optimistic value where its domain holds among them
    /// (`Session::search_raw` asks).
    pub fn extra<'o>(&self, o: &'o Optimistic) -> Extra<'o> {
        Extra {
            objects: self.names.clone(),
            facts: &o.facts,
            store: &o.store,
        }
    }

    /// The achievers of the optimistic facts the plan and the goal need, in order.
    pub fn stream_plan(&self, o: &Optimistic, raw: &RawPlan, lean: bool) -> Vec<Achiever> {
        let ids: FxHashMap<String, ObjectId> = (0..self.names.len() as ObjectId)
            .map(|k| (self.names[k as usize].clone(), OPT + k))
            .chain(
                (0..self.s.problem.objects.len() as ObjectId)
                    .map(|k| (self.s.problem.objects.get(k).name.clone(), k)),
            )
            .collect();
        let (mut needed, checks, states) = self.preimage(o, raw, &ids);
        if !lean {
            needed = self.conservative_needs(o, raw, &ids);
        }
        // Popped in order of the step that needs them, so each achiever gets the first.
        needed.sort_by_key(|n| std::cmp::Reverse(n.1));
        let mut plan: FxHashMap<usize, usize> = FxHashMap::default();
        while let Some((f, step)) = needed.pop() {
            let Some(&a) = o.achiever.get(&f) else {
                continue;
            };
            if plan.contains_key(&a) {
                continue;
            }
            plan.insert(a, step);
            let ach = &o.achievers[a];
            let files = &self.s.problem.streams;
            let decl = match ach.kind {
                Kind::Rule => &files.rules[ach.stream],
                _ => &files.streams[ach.stream],
            };
            for atom in &decl.domain {
                let fact = ground(atom, &decl.inputs, &ach.inputs, &self.s.problem.objects);
                needed.push((fact, step));
            }
        }
        let mut order: Vec<(usize, usize)> = plan
            .into_iter()
            .filter(|&(a, _)| o.achievers[a].kind == Kind::Stream)
            .collect();
        order.sort_unstable();
        let streams = &self.s.problem.streams.streams;
        let mut plan: Vec<Achiever> = order
            .into_iter()
            .map(|(a, step)| {
                let mut ach = o.achievers[a].clone();
                let watched = &streams[ach.stream].fluents;
                if !watched.is_empty() {
                    let step = if lean {
                        step
                    } else {
                        first_use(raw, &ach, &ids).unwrap_or(step)
                    };
                    ach.fluents = states[step.min(states.len() - 1)]
                        .iter()
                        .filter(|f| watched.contains(&f.0))
                        .cloned()
                        .collect();
                }
                ach
            })
            .collect();
        self.insert_checks(&mut plan, checks);
        plan
    }

    /// The facts the plan relies on with the step that needs each, the predicate
    /// checks, and the facts of the streams' `:fluents` predicates before each step;
    /// replayed state by state.
    #[allow(clippy::type_complexity)]
    fn preimage(
        &self,
        o: &Optimistic,
        raw: &RawPlan,
        ids: &FxHashMap<String, ObjectId>,
    ) -> (Vec<(Fact, usize)>, Vec<Fact>, Vec<Vec<Fact>>) {
        let files = &self.s.problem.streams;
        let external = files.predicates.iter().map(|p| p.name.as_str()).collect();
        let watched = files
            .streams
            .iter()
            .flat_map(|s| s.fluents.iter().map(String::as_str))
            .collect();
        let domain = &self.s.problem.domain;
        let (needs, states) = Preimage::new(domain, external, ids, &o.achiever, &o.store).needs(
            &raw.steps,
            &self.s.problem.goal,
            &watched,
        );
        let (mut facts, mut checks) = (Vec::new(), Vec::new());
        for (step, n) in needs {
            match n {
                Need::Fact(f) => facts.push((f, step)),
                Need::NotPredicate(f) if !checks.contains(&f) => checks.push(f),
                Need::NotPredicate(_) => {}
            }
        }
        (facts, checks, states)
    }

    /// Every optimistic fact the plan's conditions mention (the fallback when a plan
    /// bound from the preimage fails its check).
    fn conservative_needs(
        &self,
        o: &Optimistic,
        raw: &RawPlan,
        ids: &FxHashMap<String, ObjectId>,
    ) -> Vec<(Fact, usize)> {
        let domain = &self.s.problem.domain;
        let needs = Needs {
            domain,
            ids,
            optimistic: &o.achiever,
        };
        let mut needed = Vec::new();
        let mut stepped = Vec::new();
        for (k, step) in raw.steps.iter().enumerate() {
            let Some(action) = domain.actions.iter().find(|a| a.name == step.action) else {
                continue;
            };
            let binding: FxHashMap<&str, ObjectId> = action
                .params
                .iter()
                .zip(&step.args)
                .filter_map(|(p, a)| Some((p.name.as_str(), *ids.get(a)?)))
                .collect();
            needs.atoms(&action.precondition, &binding, 0, &mut needed);
            stepped.extend(needed.drain(..).map(|f| (f, k)));
        }
        needs.atoms(&self.s.problem.goal, &FxHashMap::default(), 0, &mut needed);
        stepped.extend(needed.drain(..).map(|f| (f, raw.steps.len())));
        stepped
    }

    /// Puts each predicate check right after the entry that binds its last
    /// optimistic argument; a check on an object the plan does not produce is left
    /// to the final check of the bound plan.
    fn insert_checks(&self, plan: &mut Vec<Achiever>, checks: Vec<Fact>) {
        let preds = &self.s.problem.streams.predicates;
        for (name, args) in checks {
            let Some(pi) = preds.iter().position(|p| p.name == name) else {
                continue;
            };
            let produced = |x: &ObjectId| plan.iter().any(|a| a.outputs.contains(x));
            if !args.iter().filter(|&&x| x >= OPT).all(produced) {
                continue;
            }
            let at = plan
                .iter()
                .rposition(|a| a.outputs.iter().any(|x| args.contains(x)))
                .map_or(0, |p| p + 1);
            plan.insert(
                at,
                Achiever {
                    stream: pi,
                    kind: Kind::Check,
                    inputs: args,
                    outputs: Vec::new(),
                    complexity: 0,
                    fluents: Vec::new(),
                },
            );
        }
    }

    /// The plan with optimistic objects replaced by the real ones bound to them.
    pub fn bind(&self, raw: &RawPlan, bound: &FxHashMap<ObjectId, ObjectId>) -> RawPlan {
        let by_name: FxHashMap<&str, ObjectId> = self
            .names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.as_str(), OPT + k as ObjectId))
            .collect();
        let steps = raw
            .steps
            .iter()
            .map(|s| planner::PlanStep {
                action: s.action.clone(),
                args: s
                    .args
                    .iter()
                    .map(
                        |a| match by_name.get(a.as_str()).and_then(|o| bound.get(o)) {
                            Some(&real) => self.s.problem.objects.get(real).name.clone(),
                            None => a.clone(),
                        },
                    )
                    .collect(),
            })
            .collect();
        RawPlan {
            steps,
            step_costs: raw.step_costs.clone(),
            cost: raw.cost,
        }
    }

    /// Calls the stream plan's instances in order, binding optimistic objects to real
    /// ones; stops at the first failure. Every instance called is disabled. Returns the
    /// bindings when every call produced outputs.
    fn evaluate(&mut self, plan: &[Achiever], cost: f64) -> Option<FxHashMap<ObjectId, ObjectId>> {
        let mut bound: FxHashMap<ObjectId, ObjectId> = FxHashMap::default();
        for ach in plan {
            let inputs = real_inputs(&ach.inputs, &bound)?;
            if ach.kind == Kind::Check {
                if self.s.predicate(ach.stream, &inputs) {
                    return None;
                }
                continue;
            }
            let ri = self.plan_instance(ach, inputs, &bound)?;
            if self.disabled.contains(&ri) || self.s.instances[ri].exhausted {
                return None;
            }
            self.disabled.insert(ri);
            let produced = self.s.call(ri);
            let Some(first) = produced.first() else {
                self.note_blocked(cost, ri);
                return None;
            };
            for (&opt, &real) in ach.outputs.iter().zip(first) {
                bound.insert(opt, real);
            }
        }
        Some(bound)
    }
}

/// The first step of the plan that names one of the achiever's outputs (or, for a
/// test, its inputs).
fn first_use(raw: &RawPlan, ach: &Achiever, ids: &FxHashMap<String, ObjectId>) -> Option<usize> {
    let objects = if ach.outputs.is_empty() {
        &ach.inputs
    } else {
        &ach.outputs
    };
    raw.steps.iter().position(|s| {
        s.args
            .iter()
            .any(|a| ids.get(a).is_some_and(|o| objects.contains(o)))
    })
}

/// The inputs with optimistic objects replaced by the real ones bound to them; `None`
/// if one is unbound.
pub(crate) fn real_inputs(
    inputs: &[ObjectId],
    bound: &FxHashMap<ObjectId, ObjectId>,
) -> Option<Vec<ObjectId>> {
    inputs
        .iter()
        .map(|&x| {
            if x < OPT {
                Some(x)
            } else {
                bound.get(&x).copied()
            }
        })
        .collect()
}

/// What the facts a condition mentions need: its atoms with their known arguments;
/// atoms of derived predicates are expanded into their rules' bodies, and an atom with
/// an unknown argument (under a quantifier) stands for every optimistic fact it
/// matches.
struct Needs<'a> {
    domain: &'a pddl::Domain,
    ids: &'a FxHashMap<String, ObjectId>,
    optimistic: &'a FxHashMap<Fact, usize>,
}

impl Needs<'_> {
    fn atoms(&self, f: &Formula, b: &FxHashMap<&str, ObjectId>, depth: usize, out: &mut Vec<Fact>) {
        match f {
            Formula::Atom(a) => {
                let args: Vec<Option<ObjectId>> = a
                    .args
                    .iter()
                    .map(|t| match t {
                        Term::Var(v) => b.get(v.as_str()).copied(),
                        Term::Const(c) => self.ids.get(c).copied(),
                    })
                    .collect();
                let rules: Vec<&pddl::Axiom> = self
                    .domain
                    .axioms
                    .iter()
                    .filter(|x| x.head.name == a.predicate)
                    .collect();
                if !rules.is_empty() {
                    if depth < 8 {
                        for rule in rules {
                            let inner: FxHashMap<&str, ObjectId> = rule
                                .head
                                .params
                                .iter()
                                .zip(&args)
                                .filter_map(|(p, v)| Some((p.name.as_str(), (*v)?)))
                                .collect();
                            self.atoms(&rule.body, &inner, depth + 1, out);
                        }
                    }
                } else if let Some(ground) = args.iter().copied().collect::<Option<Vec<_>>>() {
                    out.push((a.predicate.clone(), ground));
                } else {
                    let matches = |f: &&Fact| {
                        f.0 == a.predicate
                            && f.1
                                .iter()
                                .zip(&args)
                                .all(|(x, y)| y.is_none_or(|y| *x == y))
                    };
                    out.extend(self.optimistic.keys().filter(matches).cloned());
                }
            }
            Formula::Not(c) | Formula::Exists(_, c) | Formula::Forall(_, c) => {
                self.atoms(c, b, depth, out)
            }
            Formula::And(cs) | Formula::Or(cs) => {
                cs.iter().for_each(|c| self.atoms(c, b, depth, out))
            }
            Formula::Imply(x, y) => {
                self.atoms(x, b, depth, out);
                self.atoms(y, b, depth, out);
            }
            Formula::True | Formula::Equals(..) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{from_fn, Value};

    /// Two start configurations, a `next` stream on each; its optimistic outputs.
    fn outputs(shared: bool) -> Vec<Vec<ObjectId>> {
        let d = pddl::parse_domain(&pddl::Source::new(
            "d",
            "(define (domain line) (:predicates (conf ?q) (step ?a ?b) (at ?q))
               (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b))
                  :effect (and (at ?b) (not (at ?a)))))",
        ))
        .unwrap();
        let f = pddl::parse_streams(
            &pddl::Source::new(
                "s",
                "(define (stream line) (:stream next :inputs (?a) :domain (conf ?a)
                   :outputs (?b) :certified (and (conf ?b) (step ?a ?b))))",
            ),
            &d,
        )
        .unwrap();
        let mut p = StreamProblem::new(d, f);
        for q in 0..2i64 {
            let id = p.object(&format!("q{q}"), Value::new(q));
            p.init("conf", &[id]).unwrap();
        }
        let mut map = StreamMap::new().stream("next", from_fn::<1, 1>(|[a]| Some([a.clone()])));
        if shared {
            map = map.shared("next");
        }
        let options = Options::default();
        let mut f = Focused {
            s: Session::new(&mut p, &map, &options).unwrap(),
            outputs: FxHashMap::default(),
            names: Vec::new(),
            disabled: FxHashSet::default(),
            blocked: None,
        };
        f.s.instantiate();
        let o = f.explore(1);
        o.achievers.iter().map(|a| a.outputs.clone()).collect()
    }

    #[test]
    fn shared_streams_give_all_instances_one_optimistic_output() {
        let unique = outputs(false);
        assert_eq!(unique.len(), 2);
        assert_ne!(unique[0], unique[1]);
        let shared = outputs(true);
        assert_eq!(shared.len(), 2);
        assert_eq!(shared[0], shared[1]);
    }
}
