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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{state, TaskBuilder};

    #[test]
    fn counts_missing_positive_and_present_negative_goals() {
        let t = TaskBuilder::new(&["(a)", "(b)", "(c)"], &[])
            .goal(&["(a)", "(b)"], &["(c)"])
            .build();
        let t = Arc::new(t);
        let mut h = GoalCount::new(t.clone());
        let mut at = |facts: &[&str]| h.evaluate(&state(&t, facts), 0, None);
        assert_eq!(at(&["(c)"]), Some(3));
        assert_eq!(at(&["(a)"]), Some(1));
        assert_eq!(at(&["(a)", "(b)"]), Some(0));
    }
}
