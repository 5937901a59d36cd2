//! The goal-count heuristic: the number of unsatisfied goal literals.

use crate::heuristic::Heuristic;
use crate::state::Bits;
use crate::state::StateId;
use crate::task::{Cost, OpId, Task};
use std::sync::Arc;

/// Goal-count heuristic.
pub struct GoalCount {
    task: Arc<Task>,
}

impl GoalCount {
    /// For `task`.
    pub fn new(task: Arc<Task>) -> Self {
        GoalCount { task }
    }
}

impl Heuristic for GoalCount {
    fn name(&self) -> &'static str {
        "goal-count"
    }

    fn evaluate(&mut self, state: &[u64], _: StateId, _: Option<&mut Vec<OpId>>) -> Option<Cost> {
        let t = &self.task;
        let missing = t.goal.iter().filter(|&&f| !state.bit(f)).count()
            + t.goal_neg.iter().filter(|&&f| state.bit(f)).count();
        Some(missing as Cost)
    }
}
