//! Errors of the planner: problems the input has that no search can fix.

/// An error while building or solving a task.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The input uses a feature the planner does not implement.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// Derived predicates depend negatively on themselves.
    #[error("derived predicates are not stratifiable: `{0}` depends negatively on itself")]
    Unstratifiable(String),
    /// A cost refers to a function value that `:init` does not give.
    #[error("function value `{0}` is not given in `:init`")]
    MissingFunctionValue(String),
    /// A cost is negative (or not a number).
    #[error("action `{0}` has a negative cost {1}")]
    NegativeCost(String, f64),
    /// A cost is beyond what plan costs can sum exactly.
    #[error("action `{0}` costs {1}, more than the largest supported action cost {max}", max = crate::task::MAX_ACTION_COST)]
    CostTooLarge(String, f64),
    /// The time limit ran out while grounding (only where grounding was given one:
    /// [`crate::solve`] and its kin turn it into an exhausted time budget).
    #[error("the time limit ran out while grounding")]
    OutOfTime,
    /// Reading or parsing the input failed.
    #[error(transparent)]
    Pddl(#[from] pddl::Error),
}
