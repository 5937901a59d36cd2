//! Domain transition graphs over groups of mutually exclusive facts, for the landmark
//! generator's lookahead (Fast Downward's RHW `approximate_lookahead_orders`): when
//! every transition path of a group from its initial fact to a landmark passes through
//! another fact of the group, that fact is a landmark too.
//!
//! Fast Downward's groups are the variables of its finite-domain translation. Ours are
//! found without invariant synthesis: facts whose first argument is the same object
//! are split greedily into cliques of h² mutexes (so every group is sound: no
//! reachable state holds two of its facts), and a group's graph has one node per fact
//! plus a node for "none of them".

use crate::mutex::Mutexes;
use crate::task::{FactId, Task};
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

/// Facts of one first-argument object above which no groups are formed for it (the
/// greedy clique split is quadratic in them).
const MAX_CANDIDATES: usize = 1_000;
const NONE: u32 = u32::MAX;

/// One group and its transitions.
struct Group {
    facts: Vec<FactId>,
    /// Node of the fact true initially (`facts.len()`: none is).
    init: usize,
    /// Successors of each node (the last node is "none of them").
    succ: Vec<Vec<u32>>,
}

/// The groups of a task's basic facts.
pub(crate) struct Groups {
    group_of: Vec<u32>,
    node_of: Vec<u32>,
    groups: Vec<Group>,
}

impl Groups {
    /// Groups the facts of `task` by `mutexes` and builds their transition graphs.
    pub fn new(task: &Task, mutexes: &Mutexes) -> Self {
        let n = task.num_facts();
        let mut g = Groups {
            group_of: vec![NONE; n],
            node_of: vec![NONE; n],
            groups: Vec::new(),
        };
        if !mutexes.is_known() {
            return g;
        }
        let mut initially = vec![false; n];
        task.init.iter().for_each(|&f| initially[f as usize] = true);
        for clique in cliques(task, mutexes).into_iter().filter(|c| c.len() >= 2) {
            let id = g.groups.len() as u32;
            for (k, &f) in clique.iter().enumerate() {
                g.group_of[f as usize] = id;
                g.node_of[f as usize] = k as u32;
            }
            let init = clique
                .iter()
                .position(|&f| initially[f as usize])
                .unwrap_or(clique.len());
            let succ = vec![Vec::new(); clique.len() + 1];
            g.groups.push(Group {
                facts: clique,
                init,
                succ,
            });
        }
        g.add_transitions(task);
        g
    }

    /// Adds each operator's transitions: to a fact it adds from the group's fact it
    /// requires (from every node when it requires none), and from a fact it deletes to
    /// "none" when it adds no other fact of that group.
    fn add_transitions(&mut self, task: &Task) {
        for op in &task.operators {
            let effects = (op.add.iter().map(|&f| (f, true, None)))
                .chain(op.del.iter().map(|&f| (f, false, None)))
                .chain(op.cond.iter().map(|c| (c.fact, c.add, Some(&c.pre))));
            for (f, add, cond) in effects {
                let g = self.group_of[f as usize];
                if g == NONE {
                    continue;
                }
                let pre = (op.pre.iter().chain(cond.into_iter().flatten()))
                    .find(|&&p| self.group_of[p as usize] == g);
                let node = self.node_of[f as usize];
                let group = &mut self.groups[g as usize];
                let none = group.facts.len();
                if add {
                    match pre {
                        Some(&p) => group.succ[self.node_of[p as usize] as usize].push(node),
                        None => group.succ.iter_mut().for_each(|s| s.push(node)),
                    }
                } else if !op.add.iter().any(|&a| self.group_of[a as usize] == g) {
                    group.succ[node as usize].push(none as u32);
                }
            }
        }
        for s in self.groups.iter_mut().flat_map(|g| &mut g.succ) {
            s.sort_unstable();
            s.dedup();
        }
    }

    /// The facts of `d`'s group that every path from the group's initial node to `d`
    /// passes through, where `reached` tells which facts can hold before `d` (those
    /// that cannot are on no path to it).
    pub fn lookahead(&self, d: FactId, reached: &[bool]) -> Vec<FactId> {
        let g = self.group_of.get(d as usize).copied().unwrap_or(NONE);
        if g == NONE {
            return Vec::new();
        }
        let group = &self.groups[g as usize];
        let target = self.node_of[d as usize] as usize;
        if group.init == target {
            return Vec::new();
        }
        let mut closed: Vec<bool> = (group.facts.iter())
            .map(|&f| !reached[f as usize] && f != d)
            .chain([false])
            .collect();
        let unreached = closed.clone();
        let mut found = Vec::new();
        for (v, &f) in group.facts.iter().enumerate() {
            if v == target || v == group.init || unreached[v] {
                continue;
            }
            closed.copy_from_slice(&unreached);
            closed[v] = true;
            if !connected(group, target, &mut closed) {
                found.push(f);
            }
        }
        found
    }
}

/// Whether `target` is reachable from the group's initial node through nodes not
/// `closed` (which it marks as it goes).
fn connected(group: &Group, target: usize, closed: &mut [bool]) -> bool {
    if closed[group.init] {
        return false;
    }
    let mut open = VecDeque::from([group.init]);
    closed[group.init] = true;
    while let Some(c) = open.pop_front() {
        if c == target {
            return true;
        }
        for &s in &group.succ[c] {
            if !closed[s as usize] {
                closed[s as usize] = true;
                open.push_back(s as usize);
            }
        }
    }
    false
}

/// Basic facts split into cliques of mutexes: per first-argument object, each fact
/// joins the first clique all of whose facts it is mutex with, or starts one.
fn cliques(task: &Task, mutexes: &Mutexes) -> Vec<Vec<FactId>> {
    let mut by_object: FxHashMap<&str, Vec<FactId>> = FxHashMap::default();
    let mut order: Vec<&str> = Vec::new();
    for (f, name) in task.facts.iter().enumerate() {
        if task.derived[f] {
            continue;
        }
        let Some(object) = name
            .trim_matches(|c| c == '(' || c == ')')
            .split(' ')
            .nth(1)
        else {
            continue;
        };
        by_object
            .entry(object)
            .or_insert_with(|| {
                order.push(object);
                Vec::new()
            })
            .push(f as FactId);
    }
    let mut out = Vec::new();
    for object in order {
        let facts = &by_object[object];
        if facts.len() > MAX_CANDIDATES {
            continue;
        }
        let mut here: Vec<Vec<FactId>> = Vec::new();
        for &f in facts {
            match here
                .iter_mut()
                .find(|c| c.iter().all(|&x| mutexes.are_mutex(x, f)))
            {
                Some(c) => c.push(f),
                None => here.push(vec![f]),
            }
        }
        out.extend(here);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::TaskBuilder;

    #[test]
    fn facts_that_can_hold_together_are_never_one_group() {
        // (at-b p) and (flag p) share their object but hold together after (b); only
        // the places of p form a group, and the only way to c passes b.
        let t = TaskBuilder::new(&["(at-a p)", "(at-b p)", "(at-c p)", "(flag p)"], &[])
            .op(
                "(b)",
                1,
                &["(at-a p)"],
                &["(at-b p)", "(flag p)"],
                &["(at-a p)"],
            )
            .op("(c)", 1, &["(at-b p)"], &["(at-c p)"], &["(at-b p)"])
            .init(&["(at-a p)"])
            .goal(&["(at-c p)"], &[])
            .build();
        let groups = Groups::new(&t, &Mutexes::compute(&t));
        let name = |f: &FactId| t.facts[*f as usize].as_str();
        let facts: Vec<Vec<&str>> = (groups.groups.iter())
            .map(|g| g.facts.iter().map(name).collect())
            .collect();
        assert_eq!(facts, [["(at-a p)", "(at-b p)", "(at-c p)"]]);
        let reached = [true, true, false, true];
        let found: Vec<&str> = groups.lookahead(2, &reached).iter().map(name).collect();
        assert_eq!(found, ["(at-b p)"]);
    }
}
