//! Hand-built grounded tasks for the unit tests next to the code, so that a heuristic
//! or an engine can be tested on a task whose values are worked out by hand, without
//! going through PDDL, normalisation and grounding.

use crate::axioms::stratify;
use crate::state::{words_for, Bits};
use crate::task::{Axiom, CondEffect, Cost, FactId, Operator, Task};

/// A unit-cost operator over fact ids, without negative or conditional parts.
pub(crate) fn operator(name: &str, pre: &[FactId], add: &[FactId], del: &[FactId]) -> Operator {
    Operator {
        name: name.into(),
        cost: 1,
        pre: pre.to_vec(),
        pre_neg: Vec::new(),
        add: add.to_vec(),
        del: del.to_vec(),
        cond: Vec::new(),
    }
}

/// Builds a [`Task`] over named facts; operators, axioms, the initial state and the
/// goal refer to facts by name.
pub(crate) struct TaskBuilder {
    task: Task,
}

impl TaskBuilder {
    /// A task over `basic` facts and `derived` facts (in this order of ids).
    pub(crate) fn new(basic: &[&str], derived: &[&str]) -> Self {
        let facts = basic.iter().chain(derived).map(|s| s.to_string()).collect();
        let derived = (0..basic.len() + derived.len())
            .map(|i| i >= basic.len())
            .collect();
        TaskBuilder {
            task: Task {
                facts,
                derived,
                goal_reachable: true,
                cost_scale: 1,
                ..Task::default()
            },
        }
    }

    /// The id of fact `name`.
    pub(crate) fn id(&self, name: &str) -> FactId {
        id_in(&self.task, name)
    }

    fn ids(&self, names: &[&str]) -> Vec<FactId> {
        names.iter().map(|n| self.id(n)).collect()
    }

    /// Adds operator `name` with its cost, preconditions, adds and deletes.
    pub(crate) fn op(
        mut self,
        name: &str,
        cost: Cost,
        pre: &[&str],
        add: &[&str],
        del: &[&str],
    ) -> Self {
        let op = Operator {
            name: name.to_string(),
            cost,
            pre: self.ids(pre),
            pre_neg: Vec::new(),
            add: self.ids(add),
            del: self.ids(del),
            cond: Vec::new(),
        };
        self.task.operators.push(op);
        self
    }

    /// Gives the last operator negative preconditions.
    pub(crate) fn not_pre(mut self, names: &[&str]) -> Self {
        let ids = self.ids(names);
        self.last_op().pre_neg = ids;
        self
    }

    /// Gives the last operator a conditional effect: when `pre` holds, `fact` is added
    /// (`add`) or deleted.
    pub(crate) fn when(mut self, pre: &[&str], fact: &str, add: bool) -> Self {
        let effect = CondEffect {
            pre: self.ids(pre),
            pre_neg: Vec::new(),
            fact: self.id(fact),
            add,
        };
        self.last_op().cond.push(effect);
        self
    }

    fn last_op(&mut self) -> &mut Operator {
        self.task.operators.last_mut().expect("an operator first")
    }

    /// Adds the axiom `head :- body, not body_neg`.
    pub(crate) fn axiom(mut self, head: &str, body: &[&str], body_neg: &[&str]) -> Self {
        let axiom = Axiom {
            head: self.id(head),
            body: self.ids(body),
            body_neg: self.ids(body_neg),
        };
        self.task.axioms.push(axiom);
        self
    }

    /// The basic facts true initially.
    pub(crate) fn init(mut self, names: &[&str]) -> Self {
        self.task.init = self.ids(names);
        self
    }

    /// The goal: `pos` must hold and `neg` must not.
    pub(crate) fn goal(mut self, pos: &[&str], neg: &[&str]) -> Self {
        self.task.goal = self.ids(pos);
        self.task.goal_neg = self.ids(neg);
        self
    }

    /// The task, with its axioms stratified.
    pub(crate) fn build(mut self) -> Task {
        let axioms = std::mem::take(&mut self.task.axioms);
        let (axioms, layers) =
            stratify(axioms, &self.task.facts, &self.task.derived).expect("stratifiable axioms");
        self.task.axioms = axioms;
        self.task.axiom_layers = layers;
        self.task.unit_cost = self.task.operators.iter().all(|o| o.cost == 1);
        self.task
    }
}

/// The id of fact `name` in `task`.
pub(crate) fn id_in(task: &Task, name: &str) -> FactId {
    task.facts
        .iter()
        .position(|f| f == name)
        .unwrap_or_else(|| panic!("no fact {name}")) as FactId
}

/// The packed state in which exactly the facts `names` hold.
pub(crate) fn state(task: &Task, names: &[&str]) -> Vec<u64> {
    let mut s = vec![0; words_for(task.num_facts())];
    for n in names {
        s.set_bit(id_in(task, n));
    }
    s
}

/// The names of the operators `ops` of `task`.
pub(crate) fn names(task: &Task, ops: &[crate::task::OpId]) -> Vec<String> {
    ops.iter()
        .map(|&o| task.operators[o as usize].name.clone())
        .collect()
}
