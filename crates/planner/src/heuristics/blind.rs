//! The blind heuristic: 0 at goal states, the cheapest operator cost elsewhere.

use crate::heuristic::{CostType, Heuristic};
use crate::state::StateId;
use crate::successor::is_goal;
use crate::task::{Cost, OpId, Task};
use std::sync::Arc;

/// Blind heuristic.
pub struct Blind {
    task: Arc<Task>,
    min_cost: Cost,
}

impl Blind {
    /// For `task` with the given cost view.
    pub fn new(task: Arc<Task>, cost_type: CostType) -> Self {
        let min_cost = task
            .operators
            .iter()
            .map(|o| cost_type.cost(&task, o))
            .min()
            .unwrap_or(0);
        Blind { task, min_cost }
    }
}

impl Heuristic for Blind {
    fn name(&self) -> &'static str {
        "blind"
    }

    fn evaluate(&mut self, state: &[u64], _: StateId, _: Option<&mut Vec<OpId>>) -> Option<Cost> {
        Some(if is_goal(&self.task, state) {
            0
        } else {
            self.min_cost
        })
    }
}
