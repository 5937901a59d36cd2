//! Normalisation of the lifted task: types become object sets, conditions are put in
//! negation normal form and split into conjunctive clauses, universal quantifiers and
//! disjunctions nested too deep become new derived predicates (as Fast Downward's
//! translator does), and effects are flattened into conditional effects.

use crate::error::PlanError;
use pddl::ast::{self as ast, Effect, Formula, NumExpr, Term};
use rustc_hash::FxHashMap;

/// Object index.
pub type ObjId = u32;
/// Predicate index.
pub type PredId = u32;
/// Type index (an object set).
pub type TypeId = u32;

/// An argument of a lifted atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arg {
    /// A variable of the enclosing rule.
    Var(u16),
    /// An object.
    Obj(ObjId),
}

/// A lifted literal.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Lit {
    /// Predicate.
    pub pred: PredId,
    /// Arguments.
    pub args: Vec<Arg>,
    /// Whether negated.
    pub neg: bool,
}

/// A condition of a clause: a literal or an (in)equality.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Cond {
    /// A literal.
    Lit(Lit),
    /// `(= a b)`, negated when the flag is set.
    Eq(Arg, Arg, bool),
}

/// A predicate of the normalised task.
#[derive(Clone, Debug)]
pub struct PredInfo {
    /// Name (generated ones contain `@`).
    pub name: String,
    /// Arity.
    pub arity: usize,
    /// Whether it is defined by axioms.
    pub derived: bool,
}

/// A conditional effect with its own universally quantified variables.
#[derive(Clone, Debug)]
pub struct CondEffect {
    /// Variables of the effect beyond the action's parameters.
    pub vars: Vec<u16>,
    /// Conjunctive condition.
    pub conds: Vec<Cond>,
    /// The literal made true (`neg`: made false).
    pub lit: Lit,
}

/// A cost expression over an action's variables.
#[derive(Clone, Debug)]
pub enum CostExpr {
    /// Constant.
    Num(f64),
    /// Function value from `:init`.
    Func(u32, Vec<Arg>),
    /// Arithmetic.
    Bin(char, Box<CostExpr>, Box<CostExpr>),
}

/// A normalised action: its clauses (one ground operator family each), effects, cost.
#[derive(Clone, Debug)]
pub struct NormAction {
    /// Name.
    pub name: String,
    /// Number of parameters (the first variables).
    pub n_params: usize,
    /// Types of every variable (parameters, existential, effect variables).
    pub var_types: Vec<TypeId>,
    /// Precondition as a disjunction of conjunctive clauses.
    pub clauses: Vec<Vec<Cond>>,
    /// Effects.
    pub effects: Vec<CondEffect>,
    /// Summed `increase` expressions; `None` means the default cost.
    pub cost: Option<CostExpr>,
}

/// One rule of a derived predicate: `head(vars 0..arity) :- body`.
#[derive(Clone, Debug)]
pub struct AxiomRule {
    /// Derived predicate.
    pub pred: PredId,
    /// Types of every variable; the first `arity` are the head's.
    pub var_types: Vec<TypeId>,
    /// Conjunctive body.
    pub body: Vec<Cond>,
}

/// The normalised lifted task.
#[derive(Clone, Debug)]
pub struct NormTask {
    /// Object names.
    pub objects: Vec<String>,
    /// Membership of objects per type.
    pub types: Vec<Vec<ObjId>>,
    /// Predicates.
    pub preds: Vec<PredInfo>,
    /// Function names.
    pub functions: Vec<String>,
    /// Actions.
    pub actions: Vec<NormAction>,
    /// Axiom rules.
    pub axioms: Vec<AxiomRule>,
    /// Initial atoms.
    pub init: Vec<(PredId, Vec<ObjId>)>,
    /// Initial function values.
    pub function_values: FxHashMap<(u32, Vec<ObjId>), f64>,
    /// Goal literals (over objects only).
    pub goal: Vec<Lit>,
    /// Whether the domain uses action costs.
    pub action_costs: bool,
}

#[derive(Clone, Debug)]
enum Nnf {
    True,
    False,
    Cond(Cond),
    And(Vec<Nnf>),
    Or(Vec<Nnf>),
    Exists(Vec<u16>, Box<Nnf>),
    Forall(Vec<u16>, Box<Nnf>),
}

impl Nnf {
    fn negate(self) -> Nnf {
        match self {
            Nnf::True => Nnf::False,
            Nnf::False => Nnf::True,
            Nnf::Cond(Cond::Lit(mut l)) => {
                l.neg = !l.neg;
                Nnf::Cond(Cond::Lit(l))
            }
            Nnf::Cond(Cond::Eq(a, b, n)) => Nnf::Cond(Cond::Eq(a, b, !n)),
            Nnf::And(cs) => Nnf::Or(cs.into_iter().map(Nnf::negate).collect()),
            Nnf::Or(cs) => Nnf::And(cs.into_iter().map(Nnf::negate).collect()),
            Nnf::Exists(v, b) => Nnf::Forall(v, Box::new(b.negate())),
            Nnf::Forall(v, b) => Nnf::Exists(v, Box::new(b.negate())),
        }
    }

    fn free_vars(&self, out: &mut Vec<u16>, bound: &mut Vec<u16>) {
        match self {
            Nnf::True | Nnf::False => {}
            Nnf::Cond(c) => {
                for v in cond_vars(c) {
                    if !bound.contains(&v) && !out.contains(&v) {
                        out.push(v);
                    }
                }
            }
            Nnf::And(cs) | Nnf::Or(cs) => cs.iter().for_each(|c| c.free_vars(out, bound)),
            Nnf::Exists(vs, b) | Nnf::Forall(vs, b) => {
                let n = bound.len();
                bound.extend(vs);
                b.free_vars(out, bound);
                bound.truncate(n);
            }
        }
    }
}

/// The variables a condition mentions, in order, with repeats.
pub fn cond_vars(c: &Cond) -> Vec<u16> {
    match c {
        Cond::Lit(l) => l.args.iter().copied().filter_map(arg_var).collect(),
        Cond::Eq(a, b, _) => [*a, *b].into_iter().filter_map(arg_var).collect(),
    }
}

fn arg_var(a: Arg) -> Option<u16> {
    match a {
        Arg::Var(v) => Some(v),
        Arg::Obj(_) => None,
    }
}

/// Clause-count limit of a conjunction before nested disjunctions become axioms.
const DNF_LIMIT: usize = 16;

/// Variable scope while converting one rule.
struct Scope {
    names: Vec<(String, u16)>,
    var_types: Vec<TypeId>,
}

impl Scope {
    fn bind(&mut self, typed: &[ast::Typed], types: &mut TypeTable) -> Vec<u16> {
        typed
            .iter()
            .map(|t| {
                let id = self.var_types.len() as u16;
                self.var_types.push(types.intern(&t.types));
                self.names.push((t.name.clone(), id));
                id
            })
            .collect()
    }

    fn unbind(&mut self, n: usize) {
        self.names.truncate(self.names.len() - n);
    }

    fn lookup(&self, name: &str) -> u16 {
        self.names
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, id)| *id)
            .expect("the parser checked that variables are bound")
    }
}

struct TypeTable {
    ids: FxHashMap<Vec<String>, TypeId>,
    sets: Vec<Vec<ObjId>>,
    /// Type name -> itself and its ancestors.
    ancestors: FxHashMap<String, Vec<String>>,
    /// Each object's declared types.
    object_types: Vec<Vec<String>>,
}

impl TypeTable {
    fn intern(&mut self, names: &[String]) -> TypeId {
        if let Some(&id) = self.ids.get(names) {
            return id;
        }
        let members = (0..self.object_types.len() as ObjId)
            .filter(|&o| {
                self.object_types[o as usize].iter().any(|ot| {
                    self.ancestors
                        .get(ot)
                        .is_some_and(|anc| names.iter().any(|n| anc.contains(n)))
                })
            })
            .collect();
        let id = self.sets.len() as TypeId;
        self.sets.push(members);
        self.ids.insert(names.to_vec(), id);
        id
    }
}

fn ancestors(domain: &ast::Domain) -> FxHashMap<String, Vec<String>> {
    let parents: FxHashMap<&str, Vec<&str>> = domain
        .types
        .iter()
        .map(|t| {
            (
                t.name.as_str(),
                t.parents.iter().map(String::as_str).collect(),
            )
        })
        .collect();
    let mut out = FxHashMap::default();
    let mut names: Vec<&str> = parents.keys().copied().collect();
    names.push("object");
    for name in names {
        let mut seen = vec![name.to_string()];
        let mut stack = vec![name];
        while let Some(t) = stack.pop() {
            for &p in parents.get(t).map(Vec::as_slice).unwrap_or(&[]) {
                if !seen.iter().any(|s| s == p) {
                    seen.push(p.to_string());
                    stack.push(p);
                }
            }
        }
        if !seen.iter().any(|s| s == "object") {
            seen.push("object".into());
        }
        out.insert(name.to_string(), seen);
    }
    out
}

struct Normalizer {
    obj_index: FxHashMap<String, ObjId>,
    objects: Vec<String>,
    preds: Vec<PredInfo>,
    pred_index: FxHashMap<String, PredId>,
    functions: Vec<String>,
    types: TypeTable,
    axioms: Vec<AxiomRule>,
}

/// Normalises a parsed domain and problem.
pub fn normalize(domain: &ast::Domain, problem: &ast::Problem) -> Result<NormTask, PlanError> {
    let objects: Vec<(&str, &[String])> = problem
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.types.as_slice()))
        .collect();
    let mut n = Normalizer::new(domain, &objects);
    let (actions, goal) = n.lifted(domain, &problem.goal)?;
    let init = problem
        .init
        .iter()
        .filter_map(|f| match f {
            ast::InitFact::Atom(a) => Some((n.pred_index[&a.predicate], n.ground_terms(&a.args))),
            ast::InitFact::Function(..) => None,
        })
        .collect();
    let function_values = problem
        .init
        .iter()
        .filter_map(|f| match f {
            ast::InitFact::Function(t, v) => {
                let fid = n.function(&t.name).expect("declared");
                Some(((fid, n.ground_terms(&t.args)), *v))
            }
            ast::InitFact::Atom(_) => None,
        })
        .collect();
    Ok(n.finish(domain, actions, goal, init, function_values))
}

/// A problem given by interned facts rather than a parsed `pddl::Problem`: what a
/// caller that keeps its own fact store (the stream planner) hands over on every
/// search, without spelling each fact out as PDDL.
#[derive(Clone, Debug, Default)]
pub struct Facts<'a> {
    /// Untyped objects by name; an argument below is an index into this list. A name
    /// that is also a domain constant is that constant.
    pub objects: Vec<&'a str>,
    /// Initial atoms: predicate name and argument indices.
    pub atoms: Vec<(&'a str, Vec<u32>)>,
    /// Function values: function name, argument indices and value.
    pub values: Vec<(&'a str, Vec<u32>, f64)>,
    /// The values not in `values`, asked for when a grounded action needs them.
    pub lookup: Option<ValueLookup<'a>>,
}

/// Answers a function value of a [`Facts`] problem on demand: the function's name and
/// its arguments (indices into [`Facts::objects`]) to the value, or `None`.
#[derive(Clone, Copy)]
pub struct ValueLookup<'a>(pub &'a dyn Fn(&str, &[u32]) -> Option<f64>);

impl std::fmt::Debug for ValueLookup<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ValueLookup(..)")
    }
}

/// Normalises a domain with a problem given as [`Facts`] and `goal`.
pub fn normalize_facts(
    domain: &ast::Domain,
    facts: &Facts,
    goal: &Formula,
) -> Result<NormTask, PlanError> {
    Ok(normalize_facts_indexed(domain, facts, goal)?.0)
}

/// [`normalize_facts`], and the object id of each of [`Facts::objects`].
pub fn normalize_facts_indexed(
    domain: &ast::Domain,
    facts: &Facts,
    goal: &Formula,
) -> Result<(NormTask, Vec<ObjId>), PlanError> {
    let untyped = ["object".to_string()];
    let objects: Vec<(&str, &[String])> = facts
        .objects
        .iter()
        .map(|&o| (o, untyped.as_slice()))
        .collect();
    let mut n = Normalizer::new(domain, &objects);
    let (actions, goal) = n.lifted(domain, goal)?;
    let ids: Vec<ObjId> = facts.objects.iter().map(|&o| n.obj_index[o]).collect();
    let remap = |args: &[u32]| -> Result<Vec<ObjId>, PlanError> {
        args.iter()
            .map(|&a| {
                ids.get(a as usize).copied().ok_or_else(|| {
                    PlanError::Unsupported(format!("fact argument {a} names no object"))
                })
            })
            .collect()
    };
    let unknown =
        |what: &str, name: &str| PlanError::Unsupported(format!("{what} `{name}` is not declared"));
    let init = facts
        .atoms
        .iter()
        .map(|(p, args)| {
            let pid = *n
                .pred_index
                .get(*p)
                .ok_or_else(|| unknown("predicate", p))?;
            Ok((pid, remap(args)?))
        })
        .collect::<Result<_, PlanError>>()?;
    let function_values = facts
        .values
        .iter()
        .map(|(f, args, v)| {
            let fid = n.function(f).ok_or_else(|| unknown("function", f))?;
            Ok(((fid, remap(args)?), *v))
        })
        .collect::<Result<_, PlanError>>()?;
    Ok((n.finish(domain, actions, goal, init, function_values), ids))
}

impl Normalizer {
    /// The normaliser of `domain` with the problem's `objects` (name, types).
    fn new(domain: &ast::Domain, objects: &[(&str, &[String])]) -> Self {
        let mut names = Vec::new();
        let mut object_types: Vec<Vec<String>> = Vec::new();
        let mut obj_index = FxHashMap::default();
        let constants = domain
            .constants
            .iter()
            .map(|c| (c.name.as_str(), c.types.as_slice()));
        for (name, types) in constants.chain(objects.iter().copied()) {
            match obj_index.get(name) {
                Some(&id) => object_types[id as usize].extend(types.iter().cloned()),
                None => {
                    obj_index.insert(name.to_string(), names.len() as ObjId);
                    names.push(name.to_string());
                    object_types.push(types.to_vec());
                }
            }
        }
        let objects = names;
        let derived: Vec<&str> = domain.derived_predicates().collect();
        let preds: Vec<PredInfo> = domain
            .predicates
            .iter()
            .map(|p| PredInfo {
                name: p.name.clone(),
                arity: p.params.len(),
                derived: derived.contains(&p.name.as_str()),
            })
            .collect();
        let pred_index = preds
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), i as PredId))
            .collect();
        Normalizer {
            obj_index,
            objects,
            preds,
            pred_index,
            functions: domain.functions.iter().map(|f| f.name.clone()).collect(),
            types: TypeTable {
                ids: FxHashMap::default(),
                sets: Vec::new(),
                ancestors: ancestors(domain),
                object_types,
            },
            axioms: Vec::new(),
        }
    }

    /// The lifted actions (with the domain's axioms) and the goal.
    fn lifted(
        &mut self,
        domain: &ast::Domain,
        goal: &Formula,
    ) -> Result<(Vec<NormAction>, Vec<Lit>), PlanError> {
        let actions = domain
            .actions
            .iter()
            .map(|a| self.action(a, domain.has_action_costs()))
            .collect::<Result<Vec<_>, _>>()?;
        for ax in &domain.axioms {
            self.derived(ax);
        }
        Ok((actions, self.goal(goal)))
    }

    /// The index of a declared function.
    fn function(&self, name: &str) -> Option<u32> {
        self.functions
            .iter()
            .position(|f| f == name)
            .map(|i| i as u32)
    }

    fn finish(
        self,
        domain: &ast::Domain,
        actions: Vec<NormAction>,
        goal: Vec<Lit>,
        init: Vec<(PredId, Vec<ObjId>)>,
        function_values: FxHashMap<(u32, Vec<ObjId>), f64>,
    ) -> NormTask {
        NormTask {
            objects: self.objects,
            types: self.types.sets,
            preds: self.preds,
            functions: self.functions,
            actions,
            axioms: self.axioms,
            init,
            function_values,
            goal,
            action_costs: domain.has_action_costs(),
        }
    }

    fn ground_terms(&self, terms: &[Term]) -> Vec<ObjId> {
        terms.iter().map(|t| self.obj_index[t.name()]).collect()
    }

    fn arg(&self, t: &Term, scope: &Scope) -> Arg {
        match t {
            Term::Var(v) => Arg::Var(scope.lookup(v)),
            Term::Const(c) => Arg::Obj(self.obj_index[c]),
        }
    }

    fn lit(&self, a: &ast::Atom, neg: bool, scope: &Scope) -> Lit {
        Lit {
            pred: self.pred_index[&a.predicate],
            args: a.args.iter().map(|t| self.arg(t, scope)).collect(),
            neg,
        }
    }

    fn nnf(&mut self, f: &Formula, neg: bool, scope: &mut Scope) -> Nnf {
        let node = match f {
            Formula::True => Nnf::True,
            Formula::Atom(a) => Nnf::Cond(Cond::Lit(self.lit(a, false, scope))),
            Formula::Equals(a, b, _) => {
                Nnf::Cond(Cond::Eq(self.arg(a, scope), self.arg(b, scope), false))
            }
            Formula::Not(inner) => return self.nnf(inner, !neg, scope),
            Formula::And(cs) => Nnf::And(cs.iter().map(|c| self.nnf(c, false, scope)).collect()),
            Formula::Or(cs) => Nnf::Or(cs.iter().map(|c| self.nnf(c, false, scope)).collect()),
            Formula::Imply(a, b) => {
                Nnf::Or(vec![self.nnf(a, true, scope), self.nnf(b, false, scope)])
            }
            Formula::Exists(vs, b) | Formula::Forall(vs, b) => {
                let ids = scope.bind(vs, &mut self.types);
                let body = Box::new(self.nnf(b, false, scope));
                scope.unbind(vs.len());
                if matches!(f, Formula::Exists(..)) {
                    Nnf::Exists(ids, body)
                } else {
                    Nnf::Forall(ids, body)
                }
            }
        };
        if neg {
            node.negate()
        } else {
            node
        }
    }

    fn clauses(&mut self, f: Nnf, scope: &Scope) -> Vec<Vec<Cond>> {
        match f {
            Nnf::True => vec![vec![]],
            Nnf::False => vec![],
            Nnf::Cond(c) => vec![vec![c]],
            Nnf::Exists(_, b) => self.clauses(*b, scope),
            Nnf::Or(cs) => cs
                .into_iter()
                .flat_map(|c| self.clauses(c, scope))
                .collect(),
            Nnf::Forall(vs, b) => {
                let negated = Nnf::Exists(vs, Box::new(b.negate()));
                let Cond::Lit(mut l) = self.axiomize(negated, scope) else {
                    unreachable!("axiomize returns a literal")
                };
                l.neg = true;
                vec![vec![Cond::Lit(l)]]
            }
            Nnf::And(cs) => {
                let mut acc: Vec<Vec<Cond>> = vec![vec![]];
                for c in cs {
                    let mut free = Vec::new();
                    c.free_vars(&mut free, &mut Vec::new());
                    let mut sub = self.clauses(c, scope);
                    if sub.len() > 1 && acc.len() * sub.len() > DNF_LIMIT {
                        sub = vec![vec![self.define_axiom(free, sub, scope)]];
                    }
                    acc = acc
                        .iter()
                        .flat_map(|a| {
                            sub.iter().map(move |s| {
                                let mut v = a.clone();
                                v.extend(s.iter().cloned());
                                v
                            })
                        })
                        .collect();
                }
                acc
            }
        }
    }

    /// Replaces a condition by a new derived predicate over its free variables.
    fn axiomize(&mut self, f: Nnf, scope: &Scope) -> Cond {
        let mut free = Vec::new();
        f.free_vars(&mut free, &mut Vec::new());
        let clauses = self.clauses(f, scope);
        self.define_axiom(free, clauses, scope)
    }

    /// Defines a new derived predicate over `free` by the given clauses.
    fn define_axiom(&mut self, free: Vec<u16>, clauses: Vec<Vec<Cond>>, scope: &Scope) -> Cond {
        let pred = self.preds.len() as PredId;
        self.preds.push(PredInfo {
            name: format!("new-axiom@{pred}"),
            arity: free.len(),
            derived: true,
        });
        for clause in clauses {
            self.push_rule(pred, &free, &clause, scope);
        }
        Cond::Lit(Lit {
            pred,
            args: free.into_iter().map(Arg::Var).collect(),
            neg: false,
        })
    }

    fn action(&mut self, a: &ast::Action, action_costs: bool) -> Result<NormAction, PlanError> {
        let mut scope = Scope {
            names: Vec::new(),
            var_types: Vec::new(),
        };
        scope.bind(&a.params, &mut self.types);
        let pre = self.nnf(&a.precondition, false, &mut scope);
        let clauses = self.clauses(pre, &scope);
        let mut effects = Vec::new();
        let mut cost = None;
        self.effects(
            &a.effect,
            &mut scope,
            &mut Vec::new(),
            a.params.len(),
            &mut effects,
            &mut cost,
            &a.name,
        )?;
        if !action_costs {
            cost = None;
        } else if cost.is_none() {
            cost = Some(CostExpr::Num(0.0));
        }
        Ok(NormAction {
            name: a.name.clone(),
            n_params: a.params.len(),
            var_types: scope.var_types,
            clauses,
            effects,
            cost,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn effects(
        &mut self,
        e: &Effect,
        scope: &mut Scope,
        conds: &mut Vec<Nnf>,
        n_params: usize,
        out: &mut Vec<CondEffect>,
        cost: &mut Option<CostExpr>,
        action: &str,
    ) -> Result<(), PlanError> {
        match e {
            Effect::And(es) => {
                for e in es {
                    self.effects(e, scope, conds, n_params, out, cost, action)?;
                }
            }
            Effect::Forall(vs, inner) => {
                scope.bind(vs, &mut self.types);
                self.effects(inner, scope, conds, n_params, out, cost, action)?;
                scope.unbind(vs.len());
            }
            Effect::When(f, inner) => {
                let c = self.nnf(f, false, scope);
                conds.push(c);
                self.effects(inner, scope, conds, n_params, out, cost, action)?;
                conds.pop();
            }
            Effect::Add(atom) | Effect::Delete(atom) => {
                let lit = self.lit(atom, matches!(e, Effect::Delete(_)), scope);
                for clause in self.clauses(Nnf::And(conds.clone()), scope) {
                    let mut vars = Vec::new();
                    for v in clause
                        .iter()
                        .flat_map(cond_vars)
                        .chain(lit.args.iter().copied().filter_map(arg_var))
                    {
                        if v as usize >= n_params && !vars.contains(&v) {
                            vars.push(v);
                        }
                    }
                    out.push(CondEffect {
                        vars,
                        conds: clause,
                        lit: lit.clone(),
                    });
                }
            }
            Effect::IncreaseCost(expr) => {
                if !conds.is_empty() || scope.names.len() > n_params {
                    return Err(PlanError::Unsupported(format!(
                        "action `{action}`: a cost increase under `when` or `forall` is not supported"
                    )));
                }
                let c = self.cost_expr(expr, scope);
                *cost = Some(match cost.take() {
                    None => c,
                    Some(prev) => CostExpr::Bin('+', Box::new(prev), Box::new(c)),
                });
            }
        }
        Ok(())
    }

    fn cost_expr(&self, e: &NumExpr, scope: &Scope) -> CostExpr {
        match e {
            NumExpr::Number(v) => CostExpr::Num(*v),
            NumExpr::Function(f) => CostExpr::Func(
                self.functions
                    .iter()
                    .position(|n| *n == f.name)
                    .expect("declared") as u32,
                f.args.iter().map(|t| self.arg(t, scope)).collect(),
            ),
            NumExpr::Binary(op, a, b) => CostExpr::Bin(
                *op,
                Box::new(self.cost_expr(a, scope)),
                Box::new(self.cost_expr(b, scope)),
            ),
        }
    }

    fn derived(&mut self, ax: &ast::Axiom) {
        let mut scope = Scope {
            names: Vec::new(),
            var_types: Vec::new(),
        };
        scope.bind(&ax.head.params, &mut self.types);
        let pred = self.pred_index[&ax.head.name];
        let arity = ax.head.params.len();
        let body = self.nnf(&ax.body, false, &mut scope);
        let head: Vec<u16> = (0..arity as u16).collect();
        for clause in self.clauses(body, &scope) {
            self.push_rule(pred, &head, &clause, &scope);
        }
    }

    /// Adds the rule `pred(head) :- clause`, renumbering the variables compactly: the
    /// head's first, then the clause's others in order of appearance.
    fn push_rule(&mut self, pred: PredId, head: &[u16], clause: &[Cond], scope: &Scope) {
        let mut map: Vec<u16> = head.to_vec();
        extend_vars(&mut map, clause.iter().flat_map(cond_vars));
        let remap = |a: Arg| match a {
            Arg::Var(v) => Arg::Var(map.iter().position(|&m| m == v).expect("mapped") as u16),
            o => o,
        };
        let body = clause.iter().map(|c| remap_cond(c, &remap)).collect();
        let var_types = map.iter().map(|&v| scope.var_types[v as usize]).collect();
        self.axioms.push(AxiomRule {
            pred,
            var_types,
            body,
        });
    }

    fn goal(&mut self, goal: &Formula) -> Vec<Lit> {
        let mut scope = Scope {
            names: Vec::new(),
            var_types: Vec::new(),
        };
        let nnf = self.nnf(goal, false, &mut scope);
        let clauses = self.clauses(nnf.clone(), &scope);
        if let [only] = clauses.as_slice() {
            if only.iter().all(
                |c| matches!(c, Cond::Lit(l) if l.args.iter().all(|a| matches!(a, Arg::Obj(_)))),
            ) {
                return only
                    .iter()
                    .map(|c| match c {
                        Cond::Lit(l) => l.clone(),
                        Cond::Eq(..) => unreachable!("filtered"),
                    })
                    .collect();
            }
        }
        let Cond::Lit(l) = self.axiomize(nnf, &scope) else {
            unreachable!("axiomize returns a literal")
        };
        self.preds[l.pred as usize].name = "goal@".into();
        vec![l]
    }
}

/// Appends the items not yet in `v`, keeping order.
pub(crate) fn extend_vars(v: &mut Vec<u16>, items: impl IntoIterator<Item = u16>) {
    for x in items {
        if !v.contains(&x) {
            v.push(x);
        }
    }
}

fn remap_cond(c: &Cond, f: &impl Fn(Arg) -> Arg) -> Cond {
    match c {
        Cond::Lit(l) => Cond::Lit(Lit {
            pred: l.pred,
            args: l.args.iter().map(|&a| f(a)).collect(),
            neg: l.neg,
        }),
        Cond::Eq(a, b, n) => Cond::Eq(f(*a), f(*b), *n),
    }
}
