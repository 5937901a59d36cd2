//! The state shared by the stream algorithms: certified facts, stream instances with
//! their generators, evaluated costs and predicates, statistics; and the translation of
//! facts into a classical planning problem.

use crate::bindings::StreamMap;
use crate::focused::OPT;
use crate::problem::{Fact, StreamProblem};
use crate::report::{Outcome, Plan, Report, Stats, Step};
use crate::store::{ground, FactStore};
use crate::value::ObjectId;
use crate::Options;
use crate::SolveError;
use pddl::ast::{InitFact, Metric, Problem, Term, Typed};
use planner::normalize::ValueLookup;
use planner::Budget;
use rustc_hash::FxHashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// Optimistic additions to the classical problem.
pub(crate) struct Extra<'o> {
    /// Names of the optimistic objects: object `OPT + k` is `objects[k]`.
    pub objects: Vec<String>,
    /// Facts over real and optimistic objects.
    pub facts: &'o [Fact],
    /// Every fact, real and optimistic: a cost function without a real value costs
    /// its optimistic value where its domain holds here.
    pub store: &'o FactStore,
}

/// A map keyed by a stream's (or rule's) index and arguments, looked up with borrowed
/// arguments: the focused algorithm checks tens of thousands of bindings per search.
#[derive(Clone, Debug)]
pub struct ByArgs<V>(Vec<FxHashMap<Vec<ObjectId>, V>>);

impl<V> Default for ByArgs<V> {
    fn default() -> Self {
        ByArgs(Vec::new())
    }
}

impl<V> ByArgs<V> {
    /// The value at (`index`, `args`).
    pub fn get(&self, index: usize, args: &[ObjectId]) -> Option<&V> {
        self.0.get(index)?.get(args)
    }

    /// Sets the value at (`index`, `args`), returning the previous one.
    pub fn insert(&mut self, index: usize, args: Vec<ObjectId>, v: V) -> Option<V> {
        if self.0.len() <= index {
            self.0.resize_with(index + 1, FxHashMap::default);
        }
        self.0[index].insert(args, v)
    }
}

/// Evaluated cost functions: function name → arguments → value.
#[derive(Clone, Debug, Default)]
pub struct CostValues(FxHashMap<String, FxHashMap<Vec<ObjectId>, f64>>);

impl CostValues {
    /// The value of `function` at `args`, if evaluated.
    pub fn get(&self, function: &str, args: &[ObjectId]) -> Option<f64> {
        self.0.get(function)?.get(args).copied()
    }

    /// Records a value.
    pub fn insert(&mut self, function: &str, args: Vec<ObjectId>, v: f64) {
        if let Some(m) = self.0.get_mut(function) {
            m.insert(args, v);
        } else {
            self.0
                .entry(function.to_string())
                .or_default()
                .insert(args, v);
        }
    }

    /// Every value: function name, arguments, value.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &[ObjectId], f64)> {
        self.0
            .iter()
            .flat_map(|(f, m)| m.iter().map(move |(args, &v)| (f.as_str(), &args[..], v)))
    }
}

/// A classical plan in object names.
pub(crate) struct RawPlan {
    pub steps: Vec<planner::PlanStep>,
    pub step_costs: Vec<f64>,
    pub cost: f64,
}

/// A stream applied to one input tuple.
pub(crate) struct Instance {
    pub stream: usize,
    pub inputs: Vec<ObjectId>,
    generator: Option<Box<dyn crate::sampler::Generator>>,
    pub complexity: u32,
    pub calls: u32,
    pub exhausted: bool,
    /// Every output tuple produced so far, in order.
    pub results: Vec<Vec<ObjectId>>,
    /// The state's facts of the stream's `:fluents` predicates it is evaluated in.
    pub fluents: Vec<Fact>,
}

impl Instance {
    /// An instance not called yet.
    fn new(stream: usize, inputs: Vec<ObjectId>, complexity: u32, fluents: Vec<Fact>) -> Self {
        Instance {
            stream,
            inputs,
            generator: None,
            complexity,
            calls: 0,
            exhausted: false,
            results: Vec::new(),
            fluents,
        }
    }
}

/// One solve's state.
pub(crate) struct Session<'p> {
    pub problem: &'p mut StreamProblem,
    pub map: &'p StreamMap,
    pub options: &'p Options,
    pub facts: FactStore,
    pub instances: Vec<Instance>,
    pub known: ByArgs<usize>,
    /// Instances of streams with `:fluents`, also keyed by their fluent facts.
    pub fluent_known: FxHashMap<(usize, Vec<ObjectId>, Vec<Fact>), usize>,
    pub values: CostValues,
    /// Evaluated external predicates: (predicate index, arguments) → value.
    pub predicate_values: FxHashMap<(usize, Vec<ObjectId>), bool>,
    pub stats: Stats,
}

impl<'p> Session<'p> {
    /// A session over the problem's initial facts, after checking the bindings.
    pub fn new(
        problem: &'p mut StreamProblem,
        map: &'p StreamMap,
        options: &'p Options,
    ) -> Result<Self, SolveError> {
        map.check(&problem.streams)?;
        problem.check_constants()?;
        let mut facts = FactStore::default();
        for f in problem.init.clone() {
            facts.add(f, 0);
        }
        let mut values = CostValues::default();
        for (f, args, v) in &problem.values {
            values.insert(f, args.clone(), *v);
        }
        Ok(Session {
            problem,
            map,
            options,
            facts,
            instances: Vec::new(),
            known: ByArgs::default(),
            fluent_known: FxHashMap::default(),
            values,
            predicate_values: FxHashMap::default(),
            stats: Stats::default(),
        })
    }

    /// Instantiates and calls streams until no instance of complexity ≤ `level` is left
    /// uncalled; returns the number of calls.
    pub fn sample_level(&mut self, level: u32, start: Duration) -> usize {
        let mut calls = 0;
        loop {
            self.instantiate();
            let ready: Vec<usize> = (0..self.instances.len())
                .filter(|&i| {
                    !self.instances[i].exhausted
                        && self.instances[i].complexity + self.instances[i].calls <= level
                })
                .collect();
            if ready.is_empty() || self.options.out_of_time(start) {
                return calls;
            }
            for i in ready {
                self.call(i);
                calls += 1;
            }
        }
    }

    pub fn instantiate(&mut self) {
        for (si, s) in self.problem.streams.streams.iter().enumerate() {
            if !s.fluents.is_empty() {
                // Evaluated only for a state, by the focused and adaptive algorithms.
                continue;
            }
            for (inputs, cx) in self
                .facts
                .bindings(&s.inputs, &s.domain, &self.problem.objects)
            {
                if self.known.get(si, &inputs).is_some() {
                    continue;
                }
                self.known.insert(si, inputs.clone(), self.instances.len());
                self.instances
                    .push(Instance::new(si, inputs, cx, Vec::new()));
            }
        }
    }

    /// Calls every instance of an eager stream of complexity ≤ `level` not called yet,
    /// instantiating anew after each round, until none is left; returns the number of
    /// calls. (The level bounds eager generators that feed themselves.)
    pub fn call_eager(&mut self, level: u32) -> usize {
        let mut calls = 0;
        loop {
            self.instantiate();
            let ready: Vec<usize> = (0..self.instances.len())
                .filter(|&i| {
                    let inst = &self.instances[i];
                    inst.calls == 0
                        && inst.complexity <= level
                        && !inst.exhausted
                        && self
                            .map
                            .eager
                            .contains(&self.problem.streams.streams[inst.stream].name)
                })
                .collect();
            if ready.is_empty() {
                return calls;
            }
            for i in ready {
                self.call(i);
                calls += 1;
            }
        }
    }

    /// Applies the `:rule`s (tests that always hold) to the real facts until nothing
    /// new follows; derived facts take the complexity of the facts they follow from.
    pub fn apply_rules(&mut self) {
        loop {
            let mut changed = false;
            for rule in &self.problem.streams.rules {
                for (inputs, cx) in
                    self.facts
                        .bindings(&rule.inputs, &rule.domain, &self.problem.objects)
                {
                    for atom in &rule.certified {
                        let fact = ground(atom, &rule.inputs, &inputs, &self.problem.objects);
                        changed |= self.facts.add(fact, cx);
                    }
                }
            }
            if !changed {
                return;
            }
        }
    }

    /// Calls instance `i` once; returns the output tuples it produced (as objects).
    pub fn call(&mut self, i: usize) -> Vec<Vec<ObjectId>> {
        let outputs = match self.draw(i) {
            Ok(o) => o,
            Err(why) => {
                self.failure(i, why);
                return Vec::new();
            }
        };
        let decl = &self.problem.streams.streams[self.instances[i].stream];
        if outputs.is_empty() {
            self.stats.calls.get_mut(&decl.name).expect("entry").1 += 1;
        }
        let inst = &self.instances[i];
        let complexity = inst.complexity + inst.calls;
        let inputs = inst.inputs.clone();
        let mut produced = Vec::new();
        for out in outputs {
            if out.len() != decl.outputs.len() {
                let msg = format!(
                    "returned {} output(s), expected {}",
                    out.len(),
                    decl.outputs.len()
                );
                self.failure(i, msg);
                break;
            }
            let outs: Vec<ObjectId> = out
                .into_iter()
                .map(|v| self.problem.objects.intern(v))
                .collect();
            let mut binding = inputs.clone();
            binding.extend(&outs);
            let vars: Vec<String> = decl.inputs.iter().chain(&decl.outputs).cloned().collect();
            for atom in &decl.certified {
                let fact = ground(atom, &vars, &binding, &self.problem.objects);
                self.facts.add(fact, complexity);
            }
            produced.push(outs);
        }
        self.instances[i].results.extend(produced.iter().cloned());
        produced
    }

    /// Draws the next output tuples of instance `i` from its generator (started on
    /// the first call), counting the call; why, if the stream failed or panicked (a
    /// panicking instance is exhausted).
    fn draw(&mut self, i: usize) -> Result<Vec<Vec<crate::Value>>, String> {
        let decl = &self.problem.streams.streams[self.instances[i].stream];
        let imp = &self.map.streams[&decl.name];
        let inst = &mut self.instances[i];
        let objects = &self.problem.objects;
        let value = |o: &ObjectId| objects.get(*o).value.clone();
        let values: Vec<crate::Value> = inst.inputs.iter().map(value).collect();
        let fluents: Vec<(String, Vec<crate::Value>)> = inst
            .fluents
            .iter()
            .map(|(p, args)| (p.clone(), args.iter().map(value).collect()))
            .collect();
        let generator = &mut inst.generator;
        let result = catch_unwind(AssertUnwindSafe(|| {
            generator
                .get_or_insert_with(|| imp.start(&values, &fluents))
                .next()
        }));
        inst.calls += 1;
        inst.exhausted = inst.generator.as_ref().is_none_or(|g| g.exhausted());
        self.stats.calls.entry(decl.name.clone()).or_default().0 += 1;
        match result {
            Ok(Ok(o)) => Ok(o),
            Ok(Err(msg)) => Err(format!("failed: {msg}")),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                inst.exhausted = true;
                Err(format!("panicked: {msg}"))
            }
        }
    }

    /// The instance of stream `stream` on `inputs`, created if new.
    pub fn instance(&mut self, stream: usize, inputs: Vec<ObjectId>, complexity: u32) -> usize {
        if let Some(&i) = self.known.get(stream, &inputs) {
            return i;
        }
        self.known
            .insert(stream, inputs.clone(), self.instances.len());
        self.instances
            .push(Instance::new(stream, inputs, complexity, Vec::new()));
        self.instances.len() - 1
    }

    /// The instance of a stream with `:fluents` on `inputs` in a state whose facts of
    /// those predicates are `fluents` (sorted), created if new.
    pub fn fluent_instance(
        &mut self,
        stream: usize,
        inputs: Vec<ObjectId>,
        fluents: Vec<Fact>,
        complexity: u32,
    ) -> usize {
        let key = (stream, inputs, fluents);
        if let Some(&i) = self.fluent_known.get(&key) {
            return i;
        }
        let (stream, inputs, fluents) = key.clone();
        self.fluent_known.insert(key, self.instances.len());
        self.instances
            .push(Instance::new(stream, inputs, complexity, fluents));
        self.instances.len() - 1
    }

    /// Reports that instance `i` `what` (failed, panicked, returned the wrong
    /// number of outputs): counted as a call without results, and listed with the
    /// instance's inputs among the report's errors.
    pub fn failure(&mut self, i: usize, what: String) {
        let inst = &self.instances[i];
        let decl = &self.problem.streams.streams[inst.stream];
        let names: Vec<String> = inst
            .inputs
            .iter()
            .map(|&o| {
                format!(
                    "{} = {:?}",
                    self.problem.objects.get(o).name,
                    self.problem.objects.get(o).value
                )
            })
            .collect();
        self.stats.calls.entry(decl.name.clone()).or_default().1 += 1;
        self.stats.errors.push(format!(
            "stream `{}` on ({}) {what}",
            decl.name,
            names.join(", ")
        ));
    }

    pub fn evaluate_functions_and_predicates(&mut self) {
        let objects = &self.problem.objects;
        for f in &self.problem.streams.functions {
            for (args, _) in self.facts.bindings(&f.params, &f.domain, objects) {
                if self.values.get(&f.name, &args).is_some() {
                    continue;
                }
                let vals: Vec<crate::Value> =
                    args.iter().map(|&o| objects.get(o).value.clone()).collect();
                let v = catch_unwind(AssertUnwindSafe(|| (self.map.functions[&f.name])(&vals)))
                    .unwrap_or(f64::NAN);
                if !(v.is_finite() && v >= 0.0) {
                    self.stats.errors.push(format!(
                        "function `{}` gave {v} (costs must be finite and non-negative)",
                        f.name
                    ));
                    continue;
                }
                self.values.insert(&f.name, args, v);
            }
        }
        let mut pending: Vec<(usize, Vec<ObjectId>)> = Vec::new();
        for (pi, p) in self.problem.streams.predicates.iter().enumerate() {
            for (args, _) in self.facts.bindings(&p.params, &p.domain, objects) {
                if !self.predicate_values.contains_key(&(pi, args.clone())) {
                    pending.push((pi, args));
                }
            }
        }
        for (pi, args) in pending {
            self.predicate(pi, &args);
        }
    }

    /// External predicate `pi` on real objects `args`, evaluated once (a true value
    /// becomes a fact; a panic counts as false and is reported).
    pub fn predicate(&mut self, pi: usize, args: &[ObjectId]) -> bool {
        if let Some(&v) = self.predicate_values.get(&(pi, args.to_vec())) {
            return v;
        }
        let p = &self.problem.streams.predicates[pi];
        let objects = &self.problem.objects;
        let vals: Vec<crate::Value> = args.iter().map(|&o| objects.get(o).value.clone()).collect();
        let v = match catch_unwind(AssertUnwindSafe(|| (self.map.predicates[&p.name])(&vals))) {
            Ok(v) => v,
            Err(_) => {
                let what = format!("predicate `{}` panicked on {vals:?}", p.name);
                self.stats.errors.push(what);
                false
            }
        };
        if v {
            self.facts.add((p.name.clone(), args.to_vec()), 0);
        }
        self.predicate_values.insert((pi, args.to_vec()), v);
        v
    }

    /// The classical problem over every real fact so far, as PDDL (what plans are
    /// validated against).
    pub fn pddl_problem(&self) -> Problem {
        let objects = &self.problem.objects;
        let name = |o: ObjectId| objects.get(o).name.clone();
        let atom = |p: &str, args: Vec<String>| {
            InitFact::Atom(pddl::Atom {
                predicate: p.to_string(),
                args: args.into_iter().map(Term::Const).collect(),
                span: pddl::Span::default(),
            })
        };
        let value = |f: &str, args: Vec<String>, v: f64| {
            InitFact::Function(
                pddl::FunctionTerm {
                    name: f.to_string(),
                    args: args.into_iter().map(Term::Const).collect(),
                    span: pddl::Span::default(),
                },
                v,
            )
        };
        let constants: Vec<&str> = self
            .problem
            .domain
            .constants
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        let mut init: Vec<InitFact> = self
            .facts
            .iter()
            .map(|((p, args), _)| atom(p, args.iter().map(|&o| name(o)).collect()))
            .collect();
        init.extend(
            self.values
                .iter()
                .map(|(f, args, v)| value(f, args.iter().map(|&o| name(o)).collect(), v)),
        );
        let names: Vec<String> = (0..objects.len() as ObjectId)
            .map(name)
            .filter(|n| !constants.contains(&n.as_str()))
            .collect();
        Problem {
            name: format!("{}-streams", self.problem.domain.name),
            domain: self.problem.domain.name.clone(),
            objects: names
                .into_iter()
                .map(|n| Typed {
                    name: n,
                    types: vec!["object".into()],
                    span: pddl::Span::default(),
                })
                .collect(),
            init,
            goal: self.problem.goal.clone(),
            metric: self
                .problem
                .domain
                .has_action_costs()
                .then_some(Metric::MinimizeTotalCost),
        }
    }

    /// The classical problem over every real fact, plus `extra` (optimistic) objects
    /// and facts, as interned facts for the planner: object `k` is the table's object
    /// `k`, optimistic object `OPT + k` comes after them. No cost value is listed:
    /// `lookup` answers those the grounder asks for (a few thousand of the tens of
    /// thousands a household task defines).
    fn facts<'a>(
        &'a self,
        extra: Option<&'a Extra>,
        lookup: &'a dyn Fn(&str, &[u32]) -> Option<f64>,
    ) -> planner::normalize::Facts<'a> {
        let objects = &self.problem.objects;
        let real = objects.len() as ObjectId;
        let mut f = planner::normalize::Facts {
            objects: (0..real).map(|k| objects.get(k).name.as_str()).collect(),
            atoms: self
                .facts
                .iter()
                .map(|((p, args), _)| (p, args.to_vec()))
                .collect(),
            values: Vec::new(),
            lookup: Some(ValueLookup(lookup)),
        };
        if let Some(x) = extra {
            let id = |args: &[ObjectId]| -> Vec<u32> {
                args.iter()
                    .map(|&o| if o >= OPT { real + (o - OPT) } else { o })
                    .collect()
            };
            f.objects.extend(x.objects.iter().map(String::as_str));
            f.atoms
                .extend(x.facts.iter().map(|(p, args)| (p.as_str(), id(args))));
        }
        f
    }

    /// The value of cost `function` at `args` (real or optimistic objects) in a search
    /// with `extra`: its real value, else its optimistic cost where its domain holds
    /// among the optimistic facts.
    fn cost_value(&self, extra: Option<&Extra>, function: &str, args: &[ObjectId]) -> Option<f64> {
        if let Some(v) = self.values.get(function, args) {
            return Some(v);
        }
        let store = extra?.store;
        let streams = &self.problem.streams;
        let decl = streams.functions.iter().find(|d| d.name == function)?;
        let objects = &self.problem.objects;
        let holds = decl
            .domain
            .iter()
            .all(|a| store.contains(&ground(a, &decl.params, args, objects)));
        holds.then(|| {
            let costs = &self.map.optimistic_costs;
            costs.get(function).copied().unwrap_or(0.0)
        })
    }

    /// Searches the classical problem (with `extra` facts); the plan in object names.
    pub fn search_raw(
        &mut self,
        start: Duration,
        extra: Option<&Extra>,
    ) -> Result<Option<RawPlan>, SolveError> {
        let t = Instant::now();
        let budget = Budget {
            time: Some(
                self.options
                    .time_limit
                    .saturating_sub(self.options.since(start)),
            ),
            ..Budget::default()
        };
        let real = self.problem.objects.len() as ObjectId;
        let lookup = |f: &str, args: &[u32]| {
            let ids: Vec<ObjectId> = args
                .iter()
                .map(|&k| if k < real { k } else { OPT + (k - real) })
                .collect();
            self.cost_value(extra, f, &ids)
        };
        let result = planner::solve_facts_layered(
            &self.problem.domain,
            &self.facts(extra, &lookup),
            &self.problem.goal,
            &self.options.search,
            &budget,
            &self.options.hierarchy,
        );
        self.stats.searches += 1;
        self.stats.search_time += t.elapsed();
        let r = match result {
            Ok(r) => r,
            Err(planner::PlanError::MissingFunctionValue(f)) => {
                self.stats.errors.push(format!(
                    "no value yet for cost `{f}`; its function's domain does not hold"
                ));
                return Ok(None);
            }
            Err(e) => return Err(e.into()),
        };
        self.stats.unreachable_goals = r.unreachable_goals.clone();
        let planner::Outcome::Solved { plan, cost } = r.outcome else {
            return Ok(None);
        };
        Ok(Some(RawPlan {
            steps: plan,
            step_costs: r.step_costs,
            cost,
        }))
    }

    /// Searches on real facts only.
    pub fn search(&mut self, start: Duration) -> Result<Option<Plan>, SolveError> {
        Ok(self
            .search_raw(start, None)?
            .and_then(|raw| self.checked_plan(&raw)))
    }

    /// A plan over real objects, replayed by the validator on the real facts, or
    /// `None` if it names an optimistic object or does not replay (then the reason is
    /// recorded among the errors).
    pub fn checked_plan(&mut self, raw: &RawPlan) -> Option<Plan> {
        self.check(raw, true)
    }

    /// [`Session::checked_plan`] for a plan bound from an optimistic one: a failed
    /// check is counted, not reported as an error.
    pub fn checked_binding(&mut self, raw: &RawPlan) -> Option<Plan> {
        self.apply_rules();
        self.evaluate_functions_and_predicates();
        let plan = self.check(raw, false);
        self.stats.rejected_bindings += u32::from(plan.is_none());
        plan
    }

    fn check(&mut self, raw: &RawPlan, report: bool) -> Option<Plan> {
        let mut plan = self.real_plan(raw)?;
        match planner::validate_steps(&self.problem.domain, &self.pddl_problem(), &raw.steps) {
            Ok(costs) => {
                // The costs on the real facts (the search may have seen optimistic ones).
                for (step, c) in plan.steps.iter_mut().zip(&costs) {
                    step.cost = *c;
                }
                plan.cost = costs.iter().sum();
                Some(plan)
            }
            Err(e) => {
                if report {
                    self.stats
                        .errors
                        .push(format!("a plan failed validation on the real facts: {e}"));
                }
                None
            }
        }
    }

    fn real_plan(&self, raw: &RawPlan) -> Option<Plan> {
        let objects = &self.problem.objects;
        let steps = raw
            .steps
            .iter()
            .zip(&raw.step_costs)
            .map(|(s, &c)| {
                let args = s
                    .args
                    .iter()
                    .map(|a| objects.by_name(a))
                    .collect::<Option<Vec<_>>>()?;
                Some(Step {
                    action: s.action.clone(),
                    args,
                    cost: c,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Plan {
            steps,
            cost: raw.cost,
        })
    }

    pub fn report(self, outcome: Outcome) -> Report {
        let mut stats = self.stats;
        stats.facts = self.facts.len();
        stats.objects = self.problem.objects.len();
        Report { outcome, stats }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_by_arguments_look_up_borrowed_keys_of_any_index() {
        let mut known: ByArgs<usize> = ByArgs::default();
        assert_eq!(known.get(3, &[1, 2]), None);
        assert_eq!(known.insert(3, vec![1, 2], 7), None);
        assert_eq!(known.insert(3, vec![1, 2], 8), Some(7));
        assert_eq!(known.get(3, &[1, 2]), Some(&8));
        assert_eq!(known.get(3, &[2, 1]), None);
        assert_eq!(known.get(0, &[1, 2]), None);

        let mut costs = CostValues::default();
        costs.insert("MoveCost", vec![0, 1], 2.5);
        costs.insert("MoveCost", vec![1, 0], 3.0);
        costs.insert("DetectCost", vec![4], 1.0);
        assert_eq!(costs.get("MoveCost", &[1, 0]), Some(3.0));
        assert_eq!(costs.get("DetectCost", &[0, 1]), None);
        let mut all: Vec<(String, Vec<ObjectId>, f64)> = costs
            .iter()
            .map(|(f, a, v)| (f.to_string(), a.to_vec(), v))
            .collect();
        all.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            all,
            [
                ("DetectCost".to_string(), vec![4], 1.0),
                ("MoveCost".to_string(), vec![0, 1], 2.5),
                ("MoveCost".to_string(), vec![1, 0], 3.0),
            ]
        );
    }
}
