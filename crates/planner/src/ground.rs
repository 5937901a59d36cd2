//! Grounding by relaxed reachability. Every precondition clause, conditional effect
//! and axiom rule becomes a Datalog-like rule over positive atoms; a semi-naive
//! fixpoint joins the rules against the facts reached so far, using per-argument
//! indexes, so only reachable operators are ever built. Static facts are then compiled
//! away, and negative conditions on facts that are never reached are dropped.

use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::normalize::{cond_vars, extend_vars, Arg, Cond, CostExpr, Lit, NormTask, ObjId, PredId};
use crate::task::{self, Cost, FactId, Task};
use rustc_hash::{FxHashMap, FxHashSet};
use std::time::Instant;

const UNBOUND: ObjId = ObjId::MAX;

/// Where a rule's bindings go.
#[derive(Clone, Copy, Debug)]
enum Head {
    /// A precondition clause of an action: a ground operator.
    Action { action: usize, clause: usize },
    /// A conditional / quantified effect of an action clause.
    Effect {
        action: usize,
        clause: usize,
        effect: usize,
    },
    /// An axiom rule.
    Axiom { rule: usize },
}

struct Rule {
    head: Head,
    /// Types of every variable in the rule's variable space.
    var_types: Vec<u32>,
    /// Variables that must be bound (enumerated from their type if no atom binds them).
    needed: Vec<u16>,
    /// Positive atoms to join.
    body: Vec<(PredId, Vec<Arg>)>,
    /// Equalities and negative static literals, checked on complete bindings.
    filters: Vec<Cond>,
    /// Facts a firing produces.
    produces: Vec<(PredId, Vec<Arg>)>,
}

/// The reached facts of one predicate, with one index per argument position.
#[derive(Default)]
struct Relation {
    arity: usize,
    flat: Vec<ObjId>,
    ids: FxHashMap<Box<[ObjId]>, u32>,
    index: Vec<FxHashMap<ObjId, Vec<u32>>>,
}

impl Relation {
    fn len(&self) -> u32 {
        self.ids.len() as u32
    }

    fn get(&self, i: u32) -> &[ObjId] {
        let a = self.arity;
        &self.flat[i as usize * a..(i as usize + 1) * a]
    }

    fn insert(&mut self, args: &[ObjId]) -> bool {
        if self.ids.contains_key(args) {
            return false;
        }
        let id = self.len();
        self.ids.insert(args.into(), id);
        self.flat.extend_from_slice(args);
        for (pos, &o) in args.iter().enumerate() {
            self.index[pos].entry(o).or_default().push(id);
        }
        true
    }
}

struct Grounder<'a> {
    task: &'a NormTask,
    /// Function values the task does not list, on demand.
    more: &'a MoreValues<'a>,
    rels: Vec<Relation>,
    type_bits: Vec<Vec<bool>>,
    static_preds: Vec<bool>,
    rules: Vec<Rule>,
    /// Every firing: rule index and the binding (one entry per variable).
    firings: Vec<(u32, Box<[ObjId]>)>,
    /// When grounding must give up.
    deadline: Deadline,
}

/// Answers the value of a function (index into [`NormTask::functions`]) at objects
/// that [`NormTask::function_values`] does not list, or `None`.
pub type MoreValues<'a> = dyn Fn(u32, &[ObjId]) -> Option<f64> + 'a;

/// Grounds a normalised task.
pub fn ground(task: &NormTask) -> Result<Task, PlanError> {
    ground_with(task, &|_, _| None)
}

/// [`ground`] with `more` answering the function values that the task does not list:
/// only the costs of grounded actions are asked for, so a caller with many values
/// (the stream planner) need not list them all.
pub fn ground_with<'a>(task: &'a NormTask, more: &'a MoreValues<'a>) -> Result<Task, PlanError> {
    ground_until(task, more, None)
}

/// [`ground_with`] that gives up at `deadline` with [`PlanError::OutOfTime`].
pub fn ground_until<'a>(
    task: &'a NormTask,
    more: &'a MoreValues<'a>,
    deadline: Option<Instant>,
) -> Result<Task, PlanError> {
    if deadline.is_some_and(|d| Instant::now() >= d) {
        return Err(PlanError::OutOfTime);
    }
    let mut g = Grounder::new(task, more);
    g.deadline.at = deadline;
    g.fixpoint();
    if g.deadline.passed() {
        return Err(PlanError::OutOfTime);
    }
    let task = g.build()?;
    if g.deadline.passed() {
        return Err(PlanError::OutOfTime);
    }
    Ok(task)
}

impl<'a> Grounder<'a> {
    fn new(task: &'a NormTask, more: &'a MoreValues<'a>) -> Self {
        let n_obj = task.objects.len();
        let type_bits = task
            .types
            .iter()
            .map(|members| {
                let mut bits = vec![false; n_obj];
                members.iter().for_each(|&o| bits[o as usize] = true);
                bits
            })
            .collect();
        let mut fluent = vec![false; task.preds.len()];
        for a in &task.actions {
            for e in &a.effects {
                fluent[e.lit.pred as usize] = true;
            }
        }
        for (p, info) in task.preds.iter().enumerate() {
            fluent[p] |= info.derived;
        }
        let rels = task
            .preds
            .iter()
            .map(|p| Relation {
                arity: p.arity,
                index: (0..p.arity).map(|_| FxHashMap::default()).collect(),
                ..Relation::default()
            })
            .collect();
        let mut g = Grounder {
            task,
            more,
            rels,
            type_bits,
            static_preds: fluent.iter().map(|f| !f).collect(),
            rules: Vec::new(),
            firings: Vec::new(),
            deadline: Deadline::default(),
        };
        g.make_rules();
        for (p, args) in &task.init {
            g.rels[*p as usize].insert(args);
        }
        g
    }

    fn split(&self, conds: &[Cond]) -> (Vec<(PredId, Vec<Arg>)>, Vec<Cond>) {
        let mut body = Vec::new();
        let mut filters = Vec::new();
        for c in conds {
            match c {
                Cond::Lit(l) if !l.neg => body.push((l.pred, l.args.clone())),
                Cond::Lit(l) if self.static_preds[l.pred as usize] => filters.push(c.clone()),
                Cond::Lit(_) => {}
                Cond::Eq(..) => filters.push(c.clone()),
            }
        }
        (body, filters)
    }

    fn make_rules(&mut self) {
        let task = self.task;
        for (ai, a) in task.actions.iter().enumerate() {
            for (ci, clause) in a.clauses.iter().enumerate() {
                let mut needed: Vec<u16> = (0..a.n_params as u16).collect();
                extend_vars(&mut needed, clause.iter().flat_map(cond_vars));
                let (body, filters) = self.split(clause);
                let produces = a
                    .effects
                    .iter()
                    .filter(|e| e.conds.is_empty() && e.vars.is_empty() && !e.lit.neg)
                    .map(|e| (e.lit.pred, e.lit.args.clone()))
                    .collect();
                self.rules.push(Rule {
                    head: Head::Action {
                        action: ai,
                        clause: ci,
                    },
                    var_types: a.var_types.clone(),
                    needed: needed.clone(),
                    body: body.clone(),
                    filters: filters.clone(),
                    produces,
                });
                for (ei, e) in a.effects.iter().enumerate() {
                    if e.conds.is_empty() && e.vars.is_empty() {
                        continue;
                    }
                    let mut needed = needed.clone();
                    extend_vars(&mut needed, e.vars.iter().copied());
                    extend_vars(&mut needed, e.conds.iter().flat_map(cond_vars));
                    let (eb, ef) = self.split(&e.conds);
                    self.rules.push(Rule {
                        head: Head::Effect {
                            action: ai,
                            clause: ci,
                            effect: ei,
                        },
                        var_types: a.var_types.clone(),
                        needed,
                        body: body.iter().cloned().chain(eb).collect(),
                        filters: filters.iter().cloned().chain(ef).collect(),
                        produces: if e.lit.neg {
                            vec![]
                        } else {
                            vec![(e.lit.pred, e.lit.args.clone())]
                        },
                    });
                }
            }
        }
        for (ri, ax) in task.axioms.iter().enumerate() {
            let arity = task.preds[ax.pred as usize].arity as u16;
            let mut needed: Vec<u16> = (0..arity).collect();
            extend_vars(&mut needed, ax.body.iter().flat_map(cond_vars));
            let (body, filters) = self.split(&ax.body);
            self.rules.push(Rule {
                head: Head::Axiom { rule: ri },
                var_types: ax.var_types.clone(),
                needed,
                body,
                filters,
                produces: vec![(ax.pred, (0..arity).map(Arg::Var).collect())],
            });
        }
    }

    fn fixpoint(&mut self) {
        let n = self.rels.len();
        let mut old = vec![0u32; n];
        let mut first = true;
        loop {
            let cur: Vec<u32> = self.rels.iter().map(Relation::len).collect();
            if !first && cur == old {
                return;
            }
            let mut out: Vec<(u32, Box<[ObjId]>)> = Vec::new();
            for ri in 0..self.rules.len() {
                if self.deadline.passed() {
                    return;
                }
                let rule = &self.rules[ri];
                if rule.body.is_empty() {
                    if first {
                        let mut binding = vec![UNBOUND; rule.var_types.len()];
                        self.finish(rule, &mut binding, &mut |b| out.push((ri as u32, b.into())));
                    }
                    continue;
                }
                for delta in 0..rule.body.len() {
                    let p = rule.body[delta].0 as usize;
                    if cur[p] == old[p] {
                        continue;
                    }
                    let limits: Vec<(u32, u32)> = rule
                        .body
                        .iter()
                        .enumerate()
                        .map(|(j, (q, _))| {
                            let q = *q as usize;
                            match j.cmp(&delta) {
                                std::cmp::Ordering::Less => (0, old[q]),
                                std::cmp::Ordering::Equal => (old[q], cur[q]),
                                std::cmp::Ordering::Greater => (0, cur[q]),
                            }
                        })
                        .collect();
                    let mut binding = vec![UNBOUND; rule.var_types.len()];
                    let mut done = vec![false; rule.body.len()];
                    self.join(rule, delta, &limits, &mut done, &mut binding, &mut |b| {
                        out.push((ri as u32, b.into()))
                    });
                }
            }
            if self.deadline.passed() {
                return;
            }
            first = false;
            old = cur;
            for (ri, binding) in out {
                let rule = &self.rules[ri as usize];
                for (p, args) in &rule.produces {
                    let ground: Vec<ObjId> = args.iter().map(|a| resolve(*a, &binding)).collect();
                    self.rels[*p as usize].insert(&ground);
                }
                self.firings.push((ri, binding));
            }
        }
    }

    /// Joins atom `at` of `rule` and then the remaining atoms, most-bound first.
    fn join(
        &self,
        rule: &Rule,
        at: usize,
        limits: &[(u32, u32)],
        done: &mut [bool],
        binding: &mut [ObjId],
        emit: &mut dyn FnMut(&[ObjId]),
    ) {
        let (pred, args) = &rule.body[at];
        let rel = &self.rels[*pred as usize];
        let (lo, hi) = limits[at];
        done[at] = true;
        let bound_pos = args.iter().position(|a| resolve(*a, binding) != UNBOUND);
        let mut visit = |fact: u32, binding: &mut [ObjId], done: &mut [bool]| {
            if self.deadline.passed() {
                return;
            }
            let tuple = rel.get(fact);
            let mut newly: [u16; 8] = [0; 8];
            let mut n_new = 0;
            let mut ok = true;
            for (a, &o) in args.iter().zip(tuple) {
                match *a {
                    Arg::Obj(c) => ok = c == o,
                    Arg::Var(v) => {
                        let cur = binding[v as usize];
                        if cur == UNBOUND {
                            if self.type_bits[rule.var_types[v as usize] as usize][o as usize]
                                && n_new < 8
                            {
                                binding[v as usize] = o;
                                newly[n_new] = v;
                                n_new += 1;
                            } else {
                                ok = false;
                            }
                        } else {
                            ok = cur == o;
                        }
                    }
                }
                if !ok {
                    break;
                }
            }
            if ok {
                match self.next_atom(rule, done, binding) {
                    Some(next) => self.join(rule, next, limits, done, binding, emit),
                    None => self.finish(rule, binding, emit),
                }
            }
            for &v in &newly[..n_new] {
                binding[v as usize] = UNBOUND;
            }
        };
        match bound_pos {
            Some(pos) => {
                let value = resolve(args[pos], binding);
                if let Some(list) = rel.index[pos].get(&value) {
                    let start = list.partition_point(|&f| f < lo);
                    for &f in list[start..].iter().take_while(|&&f| f < hi) {
                        visit(f, binding, done);
                    }
                }
            }
            None => (lo..hi).for_each(|f| visit(f, binding, done)),
        }
        done[at] = false;
    }

    /// The unjoined atom with the most bound arguments.
    fn next_atom(&self, rule: &Rule, done: &[bool], binding: &[ObjId]) -> Option<usize> {
        (0..rule.body.len()).filter(|&j| !done[j]).max_by_key(|&j| {
            let args = &rule.body[j].1;
            let bound = args
                .iter()
                .filter(|a| resolve(**a, binding) != UNBOUND)
                .count();
            (bound > 0, bound, std::cmp::Reverse(j))
        })
    }

    /// Enumerates needed variables no atom bound, checks filters, emits.
    fn finish(&self, rule: &Rule, binding: &mut [ObjId], emit: &mut dyn FnMut(&[ObjId])) {
        let Some(&v) = rule
            .needed
            .iter()
            .find(|&&v| binding[v as usize] == UNBOUND)
        else {
            if rule.filters.iter().all(|f| self.filter_holds(f, binding)) {
                emit(binding);
            }
            return;
        };
        for &o in &self.task.types[rule.var_types[v as usize] as usize] {
            if self.deadline.passed() {
                break;
            }
            binding[v as usize] = o;
            self.finish(rule, binding, emit);
        }
        binding[v as usize] = UNBOUND;
    }

    fn filter_holds(&self, f: &Cond, binding: &[ObjId]) -> bool {
        match f {
            Cond::Eq(a, b, neg) => (resolve(*a, binding) == resolve(*b, binding)) != *neg,
            Cond::Lit(l) => {
                let args: Vec<ObjId> = l.args.iter().map(|a| resolve(*a, binding)).collect();
                self.rels[l.pred as usize].ids.contains_key(args.as_slice()) != l.neg
            }
        }
    }
}

fn resolve(a: Arg, binding: &[ObjId]) -> ObjId {
    match a {
        Arg::Obj(o) => o,
        Arg::Var(v) => binding[v as usize],
    }
}

/// Turns the reached facts and firings into a [`Task`].
struct Builder<'g, 'a> {
    g: &'g Grounder<'a>,
    fact_ids: FxHashMap<(PredId, Box<[ObjId]>), FactId>,
    facts: Vec<String>,
    derived: Vec<bool>,
}

impl Grounder<'_> {
    fn build(&self) -> Result<Task, PlanError> {
        let mut b = Builder {
            g: self,
            fact_ids: FxHashMap::default(),
            facts: Vec::new(),
            derived: Vec::new(),
        };
        for (p, rel) in self.rels.iter().enumerate() {
            if self.static_preds[p] {
                continue;
            }
            for i in 0..rel.len() {
                b.add_fact(p as PredId, rel.get(i));
            }
        }
        b.finish()
    }
}

impl Builder<'_, '_> {
    fn add_fact(&mut self, p: PredId, args: &[ObjId]) {
        let t = self.g.task;
        let name = fact_name(
            &t.preds[p as usize].name,
            args.iter().map(|&o| t.objects[o as usize].as_str()),
        );
        self.fact_ids
            .insert((p, args.into()), self.facts.len() as FactId);
        self.facts.push(name);
        self.derived.push(t.preds[p as usize].derived);
    }

    fn fact(&self, l: &Lit, binding: &[ObjId]) -> Option<FactId> {
        let args: Box<[ObjId]> = l.args.iter().map(|a| resolve(*a, binding)).collect();
        self.fact_ids.get(&(l.pred, args)).copied()
    }

    /// Grounds a conjunction into positive and negative fact lists (statics dropped).
    fn conds(&self, conds: &[Cond], binding: &[ObjId]) -> (Vec<FactId>, Vec<FactId>) {
        let mut pos = Vec::new();
        let mut neg = Vec::new();
        for c in conds {
            let Cond::Lit(l) = c else { continue };
            if self.g.static_preds[l.pred as usize] {
                continue;
            }
            match (self.fact(l, binding), l.neg) {
                (Some(f), false) => pos.push(f),
                (Some(f), true) => neg.push(f),
                (None, true) => {}
                (None, false) => unreachable!("a fired rule's positive atoms are reached"),
            }
        }
        pos.sort_unstable();
        pos.dedup();
        neg.sort_unstable();
        neg.dedup();
        (pos, neg)
    }

    fn finish(self) -> Result<Task, PlanError> {
        let (ops, costs_integral) = self.operators()?;
        let out_of_time = || self.g.deadline.passed_now();
        if out_of_time() {
            return Err(PlanError::OutOfTime);
        }
        let t = self.g.task;
        let init = t
            .init
            .iter()
            .filter_map(|(p, args)| self.fact_ids.get(&(*p, args.as_slice().into())).copied())
            .filter(|&f| !self.derived[f as usize])
            .collect::<FxHashSet<_>>();
        let mut init: Vec<FactId> = init.into_iter().collect();
        init.sort_unstable();
        let mut goal = Vec::new();
        let mut goal_neg = Vec::new();
        let mut unreachable_goals = Vec::new();
        for l in &t.goal {
            let args: Vec<ObjId> = l.args.iter().map(|a| resolve(*a, &[])).collect();
            let reached = self.g.rels[l.pred as usize]
                .ids
                .contains_key(args.as_slice());
            let name = || {
                let atom = fact_name(
                    &t.preds[l.pred as usize].name,
                    args.iter().map(|&o| t.objects[o as usize].as_str()),
                );
                if l.neg {
                    format!("(not {atom})")
                } else {
                    atom
                }
            };
            if self.g.static_preds[l.pred as usize] {
                if reached == l.neg {
                    unreachable_goals.push(name());
                }
                continue;
            }
            match (self.fact(l, &[]), l.neg) {
                (Some(f), false) => goal.push(f),
                (Some(f), true) => goal_neg.push(f),
                (None, false) => unreachable_goals.push(name()),
                (None, true) => {}
            }
        }
        let mut axioms = self.axioms();
        let goals = goal.iter().chain(&goal_neg).copied();
        let ops = crate::relevance::prune(ops, &mut axioms, goals, self.facts.len());
        if out_of_time() {
            return Err(PlanError::OutOfTime);
        }
        let conditions = ops.iter().flat_map(|(op, _)| {
            let effects = op.cond.iter().flat_map(|c| c.pre.iter().chain(&c.pre_neg));
            op.pre.iter().chain(&op.pre_neg).chain(effects).copied()
        });
        let conditions: Vec<FactId> = conditions
            .chain(goal.iter().chain(&goal_neg).copied())
            .collect();
        let axioms = crate::axioms::relevant(axioms, &self.derived, conditions);
        let (axioms, axiom_layers) = crate::axioms::stratify(axioms, &self.facts, &self.derived)?;
        let goal_reachable = unreachable_goals.is_empty();
        let scale: Cost = if costs_integral { 1 } else { 1000 };
        let operators = ops
            .into_iter()
            .map(|(mut op, c)| {
                op.cost = if t.action_costs {
                    (c * scale as f64).round() as Cost
                } else {
                    1
                };
                op
            })
            .collect();
        Ok(Task {
            facts: self.facts,
            derived: self.derived,
            init,
            goal,
            goal_neg,
            goal_reachable,
            unreachable_goals,
            operators,
            axioms,
            axiom_layers,
            cost_scale: scale,
            unit_cost: !t.action_costs,
        })
    }

    #[allow(clippy::type_complexity)]
    fn operators(&self) -> Result<(Vec<(task::Operator, f64)>, bool), PlanError> {
        let t = self.g.task;
        let mut ops: Vec<(task::Operator, f64)> = Vec::new();
        let mut by_key: FxHashMap<(usize, usize, Box<[ObjId]>), usize> = FxHashMap::default();
        let mut integral = true;
        for (ri, binding) in &self.g.firings {
            if self.g.deadline.passed() {
                break;
            }
            let rule = &self.g.rules[*ri as usize];
            let Head::Action { action, clause } = rule.head else {
                continue;
            };
            let a = &t.actions[action];
            let (pre, pre_neg) = self.conds(&a.clauses[clause], binding);
            let mut op = task::Operator {
                name: fact_name(
                    &a.name,
                    binding[..a.n_params]
                        .iter()
                        .map(|&o| t.objects[o as usize].as_str()),
                ),
                cost: 0,
                pre,
                pre_neg,
                add: Vec::new(),
                del: Vec::new(),
                cond: Vec::new(),
            };
            for e in a
                .effects
                .iter()
                .filter(|e| e.conds.is_empty() && e.vars.is_empty())
            {
                if let Some(f) = self.fact(&e.lit, binding) {
                    if e.lit.neg {
                        op.del.push(f)
                    } else {
                        op.add.push(f)
                    }
                }
            }
            let cost = match &a.cost {
                Some(c) => self.eval_cost(c, binding, &op.name)?,
                None => 1.0,
            };
            integral &= cost.fract() == 0.0;
            let key = key_of(&rule.needed, binding);
            by_key.insert((action, clause, key), ops.len());
            ops.push((op, cost));
        }
        self.attach_effects(&mut ops, &by_key);
        for (op, _) in &mut ops {
            op.add.sort_unstable();
            op.add.dedup();
            op.del.sort_unstable();
            op.del.dedup();
        }
        Ok((ops, integral))
    }

    fn attach_effects(
        &self,
        ops: &mut [(task::Operator, f64)],
        by_key: &FxHashMap<(usize, usize, Box<[ObjId]>), usize>,
    ) {
        let t = self.g.task;
        for (ri, binding) in &self.g.firings {
            if self.g.deadline.passed() {
                break;
            }
            let rule = &self.g.rules[*ri as usize];
            let Head::Effect {
                action,
                clause,
                effect,
            } = rule.head
            else {
                continue;
            };
            let a = &t.actions[action];
            let mut clause_needed: Vec<u16> = (0..a.n_params as u16).collect();
            extend_vars(
                &mut clause_needed,
                a.clauses[clause].iter().flat_map(cond_vars),
            );
            let Some(&oi) = by_key.get(&(action, clause, key_of(&clause_needed, binding))) else {
                continue;
            };
            let e = &a.effects[effect];
            let Some(fact) = self.fact(&e.lit, binding) else {
                continue;
            };
            let (mut pre, mut pre_neg) = self.conds(&e.conds, binding);
            let op = &mut ops[oi].0;
            pre.retain(|f| op.pre.binary_search(f).is_err());
            pre_neg.retain(|f| op.pre_neg.binary_search(f).is_err());
            if pre.is_empty() && pre_neg.is_empty() {
                if e.lit.neg {
                    op.del.push(fact)
                } else {
                    op.add.push(fact)
                }
            } else {
                op.cond.push(task::CondEffect {
                    pre,
                    pre_neg,
                    fact,
                    add: !e.lit.neg,
                });
            }
        }
    }

    fn axioms(&self) -> Vec<task::Axiom> {
        let t = self.g.task;
        let mut out = Vec::new();
        for (ri, binding) in &self.g.firings {
            if self.g.deadline.passed() {
                break;
            }
            let Head::Axiom { rule } = self.g.rules[*ri as usize].head else {
                continue;
            };
            let ax = &t.axioms[rule];
            let arity = t.preds[ax.pred as usize].arity as u16;
            let head = Lit {
                pred: ax.pred,
                args: (0..arity).map(Arg::Var).collect(),
                neg: false,
            };
            let head = self
                .fact(&head, binding)
                .expect("a fired axiom's head is reached");
            let (body, body_neg) = self.conds(&ax.body, binding);
            out.push(task::Axiom {
                head,
                body,
                body_neg,
            });
        }
        out
    }

    fn eval_cost(&self, c: &CostExpr, binding: &[ObjId], op: &str) -> Result<f64, PlanError> {
        let t = self.g.task;
        let v = match c {
            CostExpr::Num(v) => *v,
            CostExpr::Func(f, args) => {
                let key = (
                    *f,
                    args.iter()
                        .map(|a| resolve(*a, binding))
                        .collect::<Vec<_>>(),
                );
                let v = t.function_values.get(&key).copied();
                match v.or_else(|| (self.g.more)(*f, &key.1)) {
                    Some(v) => v,
                    None => {
                        let names = key.1.iter().map(|&o| t.objects[o as usize].as_str());
                        return Err(PlanError::MissingFunctionValue(fact_name(
                            &t.functions[*f as usize],
                            names,
                        )));
                    }
                }
            }
            CostExpr::Bin(op_c, a, b) => {
                let (a, b) = (
                    self.eval_cost(a, binding, op)?,
                    self.eval_cost(b, binding, op)?,
                );
                match op_c {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    _ => a / b,
                }
            }
        };
        if v < 0.0 || v.is_nan() {
            return Err(PlanError::NegativeCost(op.to_string(), v));
        }
        if v > crate::task::MAX_ACTION_COST {
            return Err(PlanError::CostTooLarge(op.to_string(), v));
        }
        Ok(v)
    }
}

fn key_of(vars: &[u16], binding: &[ObjId]) -> Box<[ObjId]> {
    vars.iter().map(|&v| binding[v as usize]).collect()
}

/// `(name a b)`.
pub fn fact_name<'s>(pred: &str, args: impl Iterator<Item = &'s str>) -> String {
    let mut s = format!("({pred}");
    for a in args {
        s.push(' ');
        s.push_str(a);
    }
    s.push(')');
    s
}
