//! The grounded task: facts, operators and axioms over fact indices. This is what the
//! heuristics and search engines work on; it knows nothing of PDDL syntax.

/// Index of a ground fact.
pub type FactId = u32;
/// Index of a ground operator.
pub type OpId = u32;
/// An integer cost (the task's costs multiplied by [`Task::cost_scale`]).
pub type Cost = i64;

/// The largest action cost accepted (2^40, about 1.1e12, in the task's units): a
/// plan of a million such steps, scaled by 1000 for fractional costs, still sums
/// exactly in a [`Cost`].
pub const MAX_ACTION_COST: f64 = 1_099_511_627_776.0;

/// A conditional effect of a ground operator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CondEffect {
    /// Facts that must hold for the effect to trigger.
    pub pre: Vec<FactId>,
    /// Facts that must not hold.
    pub pre_neg: Vec<FactId>,
    /// The fact made true or false.
    pub fact: FactId,
    /// True for an add effect, false for a delete.
    pub add: bool,
}

/// A ground operator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Operator {
    /// Its name in plan syntax, `(stack a b)`.
    pub name: String,
    /// Scaled cost.
    pub cost: Cost,
    /// Positive preconditions.
    pub pre: Vec<FactId>,
    /// Negative preconditions.
    pub pre_neg: Vec<FactId>,
    /// Unconditional add effects.
    pub add: Vec<FactId>,
    /// Unconditional delete effects.
    pub del: Vec<FactId>,
    /// Conditional effects.
    pub cond: Vec<CondEffect>,
}

/// A ground axiom: `head` holds when every `body` fact holds and no `body_neg` fact does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Axiom {
    /// The derived fact.
    pub head: FactId,
    /// Positive body.
    pub body: Vec<FactId>,
    /// Negative body (facts of lower strata or basic facts).
    pub body_neg: Vec<FactId>,
}

/// A grounded planning task.
#[derive(Clone, Debug, Default)]
pub struct Task {
    /// Fact names, `(on a b)`.
    pub facts: Vec<String>,
    /// Whether each fact is derived (computed by axioms, never set by operators).
    pub derived: Vec<bool>,
    /// Basic facts true initially.
    pub init: Vec<FactId>,
    /// Facts the goal requires.
    pub goal: Vec<FactId>,
    /// Facts the goal forbids.
    pub goal_neg: Vec<FactId>,
    /// False when relaxed reachability already proves the goal unreachable.
    pub goal_reachable: bool,
    /// The goal literals that relaxed reachability proves unreachable (a derived goal
    /// from a complex goal formula appears as `(goal@)`).
    pub unreachable_goals: Vec<String>,
    /// Operators.
    pub operators: Vec<Operator>,
    /// Axioms, sorted by stratum.
    pub axioms: Vec<Axiom>,
    /// `axioms[layer_starts[k]..layer_starts[k+1]]` is stratum k.
    pub axiom_layers: Vec<usize>,
    /// Costs are stored multiplied by this factor (1 when all costs are integers).
    pub cost_scale: Cost,
    /// True when the task has no action costs (every operator costs 1).
    pub unit_cost: bool,
}

impl Task {
    /// Number of facts.
    pub fn num_facts(&self) -> usize {
        self.facts.len()
    }

    /// A scaled cost as a number in the task's units.
    pub fn unscale(&self, c: Cost) -> f64 {
        c as f64 / self.cost_scale as f64
    }

    /// Whether the task has derived facts.
    pub fn has_axioms(&self) -> bool {
        !self.axioms.is_empty()
    }
}
