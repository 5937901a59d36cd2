//! The heuristic interface. Implementations live in `heuristics/`, one per file.

use crate::state::StateId;
use crate::task::{Cost, OpId, Operator, Task};

/// How a heuristic sees operator costs (as Fast Downward's `adapt_costs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CostType {
    /// The task's costs.
    #[default]
    Normal,
    /// Every operator costs 1.
    One,
    /// Every operator costs its cost + 1.
    PlusOne,
}

impl CostType {
    /// The cost of `op` under this transformation.
    pub fn cost(self, task: &Task, op: &Operator) -> Cost {
        match self {
            CostType::Normal => op.cost,
            CostType::One => 1,
            CostType::PlusOne => op.cost + task.cost_scale,
        }
    }
}

/// A state evaluator. `None` means the state is a proven dead end.
pub trait Heuristic {
    /// Short name for statistics (`ff`, `hmax`, ...).
    fn name(&self) -> &'static str;

    /// Estimates the cost to the goal from `state` (derived facts included). When
    /// `preferred` is given, the heuristic may append helpful operators to it; they
    /// need not be applicable (the search filters them).
    fn evaluate(
        &mut self,
        state: &[u64],
        id: StateId,
        preferred: Option<&mut Vec<OpId>>,
    ) -> Option<Cost>;

    /// Whether the heuristic computes preferred operators.
    fn has_preferred(&self) -> bool {
        false
    }

    /// Called once for the initial state, before its `evaluate`.
    fn notify_initial(&mut self, _id: StateId) {}

    /// Called when state `child` is first reached from `parent` by `op`, before its
    /// `evaluate`; path-dependent heuristics (landmark counts) use it.
    fn notify_transition(&mut self, _parent: StateId, _op: OpId, _child: StateId) {}
}
