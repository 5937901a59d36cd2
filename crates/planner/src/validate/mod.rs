//! An independent plan validator over the *lifted* domain and problem: it evaluates
//! formulas, quantifiers and derived predicates directly on sets of ground atoms, so it
//! shares no code with the grounder whose output it checks.

mod derived;

use pddl::ast::{Domain, Effect, Formula, InitFact, NumExpr, Problem, Term};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as FactSet};

type Fact = (String, Vec<String>);

/// One step of a plan: an action name and its arguments.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanStep {
    /// Action name (lowercase).
    pub action: String,
    /// Object arguments.
    pub args: Vec<String>,
}

impl std::fmt::Display for PlanStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}", self.action)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// Why a plan is invalid.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", if *step == 0 { String::new() } else { format!("step {step}: ") })]
pub struct ValidationError {
    /// 1-based step number (0 for the plan file itself, plan length + 1 for the goal).
    pub step: usize,
    /// What is wrong.
    pub message: String,
}

/// Parses IPC plan text: `(action args)` steps, one or more per line, `;` comments,
/// optional `N:` prefixes and `[duration]` suffixes (as temporal planners write them).
/// A step left open, a nested `(`, or other text is an error naming its line.
pub fn parse_plan(text: &str) -> Result<Vec<PlanStep>, ValidationError> {
    let mut steps = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split(';').next().unwrap_or("");
        parse_plan_line(line, &mut steps).map_err(|why| ValidationError {
            step: 0,
            message: format!("line {}: {why}, in `{}`", i + 1, line.trim()),
        })?;
    }
    Ok(steps)
}

/// The steps of one plan line (its comment removed), appended to `steps`.
fn parse_plan_line(line: &str, steps: &mut Vec<PlanStep>) -> Result<(), String> {
    let mut rest = line.trim_start();
    // An optional `N:` (a step number or start time).
    if let Some((head, tail)) = rest.split_once(':') {
        if !head.contains('(') && head.trim().parse::<f64>().is_ok() {
            rest = tail;
        }
    }
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            return Ok(());
        }
        if let Some(after) = rest.strip_prefix('[') {
            // A duration, as in `0.000: (move a b) [1.000]`.
            let (d, tail) = after.split_once(']').ok_or("a `[` without its `]`")?;
            d.trim()
                .parse::<f64>()
                .map_err(|_| format!("`[{d}]` is not a duration"))?;
            rest = tail;
            continue;
        }
        let body = rest
            .strip_prefix('(')
            .ok_or_else(|| format!("expected `(action args ...)`, found `{}`", rest.trim()))?;
        let (inner, tail) = body.split_once(')').ok_or("a step `(` without its `)`")?;
        if inner.contains('(') {
            return Err("a `(` inside a step".into());
        }
        let mut words = inner.split_whitespace().map(str::to_lowercase);
        let action = words.next().ok_or("an empty step `()`")?;
        steps.push(PlanStep {
            action,
            args: words.collect(),
        });
        rest = tail;
    }
}

struct World<'a> {
    domain: &'a Domain,
    objects: Vec<(String, Vec<String>)>,
    /// Each object's declared types and all their ancestors.
    object_types: HashMap<String, Vec<String>>,
    /// Compiled axioms, when the domain has derived predicates.
    derived: Option<derived::Derived>,
    functions: HashMap<(String, Vec<String>), f64>,
}

/// Replays `plan` from the initial state; returns the plan's total cost (sum of every
/// `increase`, or the number of steps without action costs) when every step is
/// applicable and the goal holds at the end.
pub fn validate(
    domain: &Domain,
    problem: &Problem,
    plan: &[PlanStep],
) -> Result<f64, ValidationError> {
    Ok(validate_steps(domain, problem, plan)?.iter().sum())
}

/// [`validate`], returning each step's cost (every `increase` of the action summed;
/// 1 per step without action costs).
pub fn validate_steps(
    domain: &Domain,
    problem: &Problem,
    plan: &[PlanStep],
) -> Result<Vec<f64>, ValidationError> {
    let w = World::new(domain, problem);
    let mut state: FactSet<Fact> = problem
        .init
        .iter()
        .filter_map(|f| match f {
            InitFact::Atom(a) => Some((
                a.predicate.clone(),
                a.args.iter().map(|t| t.name().to_string()).collect(),
            )),
            InitFact::Function(..) => None,
        })
        .collect();
    let mut costs = Vec::with_capacity(plan.len());
    for (i, step) in plan.iter().enumerate() {
        let err = |message: String| ValidationError {
            step: i + 1,
            message: format!("{step}: {message}"),
        };
        let action = domain
            .actions
            .iter()
            .find(|a| a.name == step.action)
            .ok_or_else(|| err("no such action".into()))?;
        if action.params.len() != step.args.len() {
            return Err(err(format!("expects {} argument(s)", action.params.len())));
        }
        let mut b = HashMap::default();
        for (p, a) in action.params.iter().zip(&step.args) {
            if !w.has_type(a, &p.types) {
                return Err(err(format!(
                    "`{a}` is not an object of type {}",
                    p.types.join("/")
                )));
            }
            b.insert(p.name.clone(), a.clone());
        }
        let full = w.with_derived(&state);
        if !w.holds(&action.precondition, &full, &mut b) {
            return Err(err("precondition does not hold".into()));
        }
        let (mut add, mut del) = (Vec::new(), Vec::new());
        let mut step_cost = 0.0;
        w.effects(
            &action.effect,
            &full,
            &mut b,
            &mut add,
            &mut del,
            &mut step_cost,
        )
        .map_err(err)?;
        for f in del {
            state.remove(&f);
        }
        state.extend(add);
        costs.push(if domain.has_action_costs() {
            step_cost
        } else {
            1.0
        });
    }
    let full = w.with_derived(&state);
    if !w.holds(&problem.goal, &full, &mut HashMap::default()) {
        return Err(ValidationError {
            step: plan.len() + 1,
            message: "the goal does not hold after the plan".into(),
        });
    }
    Ok(costs)
}

impl<'a> World<'a> {
    fn new(domain: &'a Domain, problem: &Problem) -> Self {
        let mut ancestors: HashMap<String, Vec<String>> = HashMap::default();
        for t in domain
            .types
            .iter()
            .map(|t| t.name.clone())
            .chain(["object".to_string()])
        {
            let mut seen = vec![t.clone(), "object".to_string()];
            let mut stack = vec![t.clone()];
            while let Some(x) = stack.pop() {
                for d in domain.types.iter().filter(|d| d.name == x) {
                    for p in &d.parents {
                        if !seen.contains(p) {
                            seen.push(p.clone());
                            stack.push(p.clone());
                        }
                    }
                }
            }
            ancestors.insert(t, seen);
        }
        let mut objects: Vec<(String, Vec<String>)> = Vec::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            match objects.iter_mut().find(|(n, _)| *n == o.name) {
                Some((_, ts)) => ts.extend(o.types.iter().cloned()),
                None => objects.push((o.name.clone(), o.types.clone())),
            }
        }
        let functions = problem
            .init
            .iter()
            .filter_map(|f| match f {
                InitFact::Function(t, v) => Some((
                    (
                        t.name.clone(),
                        t.args.iter().map(|a| a.name().to_string()).collect(),
                    ),
                    *v,
                )),
                InitFact::Atom(_) => None,
            })
            .collect();
        let object_types = objects
            .iter()
            .map(|(n, ts)| {
                let mut all: Vec<String> = ts
                    .iter()
                    .flat_map(|t| ancestors.get(t).cloned().unwrap_or_default())
                    .collect();
                all.sort();
                all.dedup();
                (n.clone(), all)
            })
            .collect();
        let mut w = World {
            domain,
            objects,
            object_types,
            functions,
            derived: None,
        };
        if !domain.axioms.is_empty() {
            w.derived = Some(derived::Derived::new(domain, &w.object_types, &w.strata()));
        }
        w
    }

    fn has_type(&self, obj: &str, types: &[String]) -> bool {
        self.object_types
            .get(obj)
            .is_some_and(|all| types.iter().any(|t| all.contains(t)))
    }

    fn objects_of<'s>(&'s self, types: &'s [String]) -> impl Iterator<Item = String> + 's {
        self.objects
            .iter()
            .map(|(n, _)| n)
            .filter(move |n| self.has_type(n, types))
            .cloned()
    }

    fn term(t: &Term, b: &HashMap<String, String>) -> String {
        match t {
            Term::Var(v) => b.get(v).cloned().unwrap_or_else(|| v.clone()),
            Term::Const(c) => c.clone(),
        }
    }

    fn holds(&self, f: &Formula, state: &FactSet<Fact>, b: &mut HashMap<String, String>) -> bool {
        match f {
            Formula::True => true,
            Formula::And(cs) => cs.iter().all(|c| self.holds(c, state, b)),
            Formula::Or(cs) => cs.iter().any(|c| self.holds(c, state, b)),
            Formula::Not(c) => !self.holds(c, state, b),
            Formula::Imply(x, y) => !self.holds(x, state, b) || self.holds(y, state, b),
            Formula::Atom(a) => {
                let fact = (
                    a.predicate.clone(),
                    a.args.iter().map(|t| Self::term(t, b)).collect(),
                );
                state.contains(&fact)
            }
            Formula::Equals(x, y, _) => Self::term(x, b) == Self::term(y, b),
            Formula::Exists(vs, body) => self.quantify(vs, 0, body, state, b, true),
            Formula::Forall(vs, body) => self.quantify(vs, 0, body, state, b, false),
        }
    }

    fn quantify(
        &self,
        vs: &[pddl::Typed],
        i: usize,
        body: &Formula,
        state: &FactSet<Fact>,
        b: &mut HashMap<String, String>,
        exists: bool,
    ) -> bool {
        let Some(v) = vs.get(i) else {
            return self.holds(body, state, b);
        };
        let saved = b.get(&v.name).cloned();
        let mut result = !exists;
        for o in self.objects_of(&v.types) {
            b.insert(v.name.clone(), o);
            if self.quantify(vs, i + 1, body, state, b, exists) == exists {
                result = exists;
                break;
            }
        }
        match saved {
            Some(s) => b.insert(v.name.clone(), s),
            None => b.remove(&v.name),
        };
        result
    }

    /// The state with its derived atoms, by a fixpoint per stratum of predicates. Rule
    /// bodies are answered as queries (atoms bind variables from matching facts), so
    /// the cost follows the facts, not all combinations of objects.
    fn with_derived<'s>(&self, state: &'s FactSet<Fact>) -> std::borrow::Cow<'s, FactSet<Fact>> {
        let Some(d) = &self.derived else {
            return std::borrow::Cow::Borrowed(state);
        };
        let mut full = state.clone();
        full.extend(d.derive(state.iter().map(|(p, a)| (p.as_str(), a.as_slice()))));
        std::borrow::Cow::Owned(full)
    }

    fn each_binding(
        &self,
        ps: &[pddl::Typed],
        i: usize,
        b: &mut HashMap<String, String>,
        f: &mut dyn FnMut(&HashMap<String, String>),
    ) {
        let Some(p) = ps.get(i) else {
            return f(b);
        };
        for o in self.objects_of(&p.types) {
            b.insert(p.name.clone(), o);
            self.each_binding(ps, i + 1, b, f);
        }
        b.remove(&p.name);
    }

    /// Axiom indices grouped by stratum: a predicate used negatively is computed first.
    fn strata(&self) -> Vec<Vec<usize>> {
        let axioms = &self.domain.axioms;
        let derived: Vec<&str> = self.domain.derived_predicates().collect();
        let mut level: HashMap<&str, usize> = derived.iter().map(|&d| (d, 0)).collect();
        for _ in 0..=derived.len() {
            let mut changed = false;
            for ax in axioms {
                let mut need = level[ax.head.name.as_str()];
                uses(&ax.body, false, &mut |p, neg| {
                    if let Some(&l) = level.get(p) {
                        need = need.max(l + usize::from(neg));
                    }
                });
                if need > level[ax.head.name.as_str()] {
                    level.insert(&ax.head.name, need);
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let max = level.values().copied().max().unwrap_or(0);
        (0..=max)
            .map(|l| {
                (0..axioms.len())
                    .filter(|&i| level[axioms[i].head.name.as_str()] == l)
                    .collect()
            })
            .collect()
    }

    fn effects(
        &self,
        e: &Effect,
        state: &FactSet<Fact>,
        b: &mut HashMap<String, String>,
        add: &mut Vec<Fact>,
        del: &mut Vec<Fact>,
        cost: &mut f64,
    ) -> Result<(), String> {
        let ground = |a: &pddl::Atom, b: &HashMap<String, String>| {
            (
                a.predicate.clone(),
                a.args.iter().map(|t| Self::term(t, b)).collect(),
            )
        };
        match e {
            Effect::And(es) => {
                for e in es {
                    self.effects(e, state, b, add, del, cost)?;
                }
            }
            Effect::Add(a) => add.push(ground(a, b)),
            Effect::Delete(a) => del.push(ground(a, b)),
            Effect::When(c, inner) => {
                if self.holds(c, state, b) {
                    self.effects(inner, state, b, add, del, cost)?;
                }
            }
            Effect::Forall(vs, inner) => {
                let mut err = Ok(());
                self.each_binding(vs, 0, &mut b.clone(), &mut |bb| {
                    if err.is_ok() {
                        err = self.effects(inner, state, &mut bb.clone(), add, del, cost);
                    }
                });
                err?;
            }
            Effect::IncreaseCost(x) => *cost += self.num(x, b)?,
        }
        Ok(())
    }

    fn num(&self, x: &NumExpr, b: &HashMap<String, String>) -> Result<f64, String> {
        Ok(match x {
            NumExpr::Number(v) => *v,
            NumExpr::Function(f) => {
                let key = (
                    f.name.clone(),
                    f.args.iter().map(|t| Self::term(t, b)).collect::<Vec<_>>(),
                );
                *self.functions.get(&key).ok_or_else(|| {
                    format!(
                        "function value ({} {}) is not defined",
                        key.0,
                        key.1.join(" ")
                    )
                })?
            }
            NumExpr::Binary(op, l, r) => {
                let (l, r) = (self.num(l, b)?, self.num(r, b)?);
                match op {
                    '+' => l + r,
                    '-' => l - r,
                    '*' => l * r,
                    _ => l / r,
                }
            }
        })
    }
}

fn uses<'f>(f: &'f Formula, neg: bool, out: &mut dyn FnMut(&'f str, bool)) {
    match f {
        Formula::True | Formula::Equals(..) => {}
        Formula::Atom(a) => out(&a.predicate, neg),
        Formula::Not(c) => uses(c, !neg, out),
        Formula::And(cs) | Formula::Or(cs) => cs.iter().for_each(|c| uses(c, neg, out)),
        Formula::Imply(a, c) => {
            uses(a, !neg, out);
            uses(c, neg, out);
        }
        Formula::Exists(_, c) | Formula::Forall(_, c) => uses(c, neg, out),
    }
}

#[cfg(test)]
mod tests {
    use super::parse_plan;

    fn names(text: &str) -> Vec<String> {
        let steps = parse_plan(text).unwrap();
        steps.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn plans_are_read_step_by_step_with_numbers_durations_and_comments() {
        let text = "(pick-up d) (stack d c) ; two on a line\n1: (Move A B)\n0.500: (go b) [1.0]\n";
        assert_eq!(
            names(text),
            ["(pick-up d)", "(stack d c)", "(move a b)", "(go b)"]
        );
    }

    #[test]
    fn malformed_steps_are_refused_with_their_line() {
        for (text, why) in [
            (
                "(pick-up d)\n(stack d c",
                "line 2: a step `(` without its `)`",
            ),
            ("((pick-up b))", "line 1: a `(` inside a step"),
            (
                "(a) junk",
                "line 1: expected `(action args ...)`, found `junk`",
            ),
            ("()", "line 1: an empty step `()`"),
            ("(a) [x]", "line 1: `[x]` is not a duration"),
        ] {
            let err = parse_plan(text).unwrap_err();
            assert_eq!(err.step, 0);
            assert!(err.message.starts_with(why), "{text:?}: {}", err.message);
        }
    }
}
