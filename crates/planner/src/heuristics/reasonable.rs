//! Reasonable orderings between landmarks, approximated as Hoffmann, Porteous and
//! Sebastia do (Fast Downward's `lm_reasonable_orders_hps`): A is ordered reasonably
//! before B when achieving A after B would destroy B, that is when A and B are mutex,
//! every achiever of A deletes B, the achievers of A share an effect mutex with B, or a
//! greedy-necessary predecessor of A is mutex with B. A goal landmark is tested against
//! every landmark; another landmark B against the other predecessors (and their
//! ancestors) of B's greedy-necessary successors. The landmark-count heuristic counts a
//! landmark reached before one of its reasonable predecessors as not reached.

use super::landmarks::Landmark;
use crate::mutex::Mutexes;
use crate::relaxation::Relaxation;
use crate::task::{FactId, OpId, Task};
use rustc_hash::FxHashSet;

/// Landmarks with more achievers are given no shared effects (with that many, an
/// effect common to all is rare, and collecting them is what would cost).
const MAX_SHARED_ACHIEVERS: usize = 256;
/// Interference tests the orderings may spend (deterministic bound).
const MAX_TESTS: usize = 1_000_000;

/// What the tests need of the task.
struct Orders<'a> {
    task: &'a Task,
    relaxation: &'a Relaxation,
    mutexes: &'a Mutexes,
    landmarks: &'a [Landmark],
    /// Per landmark: facts every achiever adds, and facts every achiever deletes
    /// (complements included), for single-fact landmarks with achievers.
    shared_adds: Vec<Vec<FactId>>,
    shared_dels: Vec<Vec<FactId>>,
}

/// Adds the reasonable orderings to `landmarks` (their `reasonable` lists).
pub(crate) fn add_reasonable_orders(
    task: &Task,
    relaxation: &Relaxation,
    mutexes: &Mutexes,
    landmarks: &mut [Landmark],
) {
    let found = {
        let o = Orders::new(task, relaxation, mutexes, landmarks);
        o.find()
    };
    for (b, parents) in found.into_iter().enumerate() {
        landmarks[b].reasonable = parents;
    }
}

impl<'a> Orders<'a> {
    fn new(
        task: &'a Task,
        relaxation: &'a Relaxation,
        mutexes: &'a Mutexes,
        landmarks: &'a [Landmark],
    ) -> Self {
        let mut o = Orders {
            task,
            relaxation,
            mutexes,
            landmarks,
            shared_adds: Vec::new(),
            shared_dels: Vec::new(),
        };
        for l in landmarks {
            let (adds, dels) = if l.facts.len() == 1 && l.achievers.len() <= MAX_SHARED_ACHIEVERS {
                o.shared_effects(&l.achievers)
            } else {
                (Vec::new(), Vec::new())
            };
            o.shared_adds.push(adds);
            o.shared_dels.push(dels);
        }
        o
    }

    /// The facts (and complements) every operator of `ops` adds, and deletes.
    fn shared_effects(&self, ops: &[OpId]) -> (Vec<FactId>, Vec<FactId>) {
        let Some((&first, rest)) = ops.split_first() else {
            return (Vec::new(), Vec::new());
        };
        let (mut adds, mut dels) = self.effects(first);
        for &o in rest {
            let (a, d) = self.effects(o);
            adds.retain(|f| a.contains(f));
            dels.retain(|f| d.contains(f));
        }
        (adds, dels)
    }

    /// An operator's unconditional effects on facts and complements: (made true, made false).
    fn effects(&self, o: OpId) -> (Vec<FactId>, Vec<FactId>) {
        let op = &self.task.operators[o as usize];
        let r = self.relaxation;
        let mut adds = op.add.clone();
        let mut dels = op.del.clone();
        adds.extend(op.del.iter().filter_map(|&f| r.complement_id(f)));
        dels.extend(op.add.iter().filter_map(|&f| r.complement_id(f)));
        (adds, dels)
    }

    fn simple(&self, l: usize) -> Option<FactId> {
        let lm = &self.landmarks[l];
        let f = *lm.facts.first()?;
        let basic = self.relaxation.negated(f).unwrap_or(f);
        (lm.facts.len() == 1 && !self.task.derived[basic as usize]).then_some(f)
    }

    /// Whether no state holds facts-or-complements `x` and `y` together.
    fn mutex(&self, x: FactId, y: FactId) -> bool {
        let r = self.relaxation;
        match (r.negated(x), r.negated(y)) {
            _ if x == y => false,
            (None, None) => self.mutexes.are_mutex(x, y),
            (Some(bx), None) => bx == y,
            (None, Some(by)) => by == x,
            (Some(_), Some(_)) => false,
        }
    }

    /// Whether achieving landmark `a` would destroy landmark `b` (both single facts).
    fn interferes(&self, a: usize, fa: FactId, fb: FactId) -> bool {
        if fa == fb {
            return false;
        }
        self.mutex(fa, fb)
            || self.shared_dels[a].contains(&fb)
            || self.shared_adds[a]
                .iter()
                .any(|&e| e != fa && e != fb && self.mutex(e, fb))
            || self.landmarks[a].parents.iter().any(|&p| {
                self.simple(p as usize)
                    .is_some_and(|x| x != fb && self.mutex(x, fb))
            })
    }

    /// The candidates to order before non-goal landmark `b`.
    fn candidates(&self, b: usize) -> Vec<usize> {
        let mut seen = FxHashSet::default();
        let mut stack = Vec::new();
        for &c in &self.landmarks[b].children {
            for &p in &self.landmarks[c as usize].parents {
                if p as usize != b && seen.insert(p) {
                    stack.push(p);
                }
            }
        }
        while let Some(p) = stack.pop() {
            for &q in &self.landmarks[p as usize].parents {
                if q as usize != b && seen.insert(q) {
                    stack.push(q);
                }
            }
        }
        let mut out: Vec<usize> = seen.into_iter().map(|p| p as usize).collect();
        out.sort_unstable();
        out
    }

    /// Per landmark, its reasonable predecessors.
    fn find(&self) -> Vec<Vec<u32>> {
        let n = self.landmarks.len();
        let mut found = vec![Vec::new(); n];
        let mut tests = 0;
        for (b, lm) in self.landmarks.iter().enumerate() {
            let Some(fb) = self.simple(b) else { continue };
            let candidates = if lm.goal {
                (0..n).collect()
            } else {
                self.candidates(b)
            };
            for a in candidates {
                tests += 1;
                if tests > MAX_TESTS {
                    return found;
                }
                let Some(fa) = self.simple(a) else { continue };
                if a != b && !lm.parents.contains(&(a as u32)) && self.interferes(a, fa, fb) {
                    found[b].push(a as u32);
                }
            }
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::super::{LandmarkCount, LandmarkGraph};
    use crate::heuristic::{CostType, Heuristic};
    use crate::task::Task;
    use crate::testing::{id_in, state, TaskBuilder};
    use std::sync::Arc;

    /// Blocks a, b, c on the table; the goal is the tower a on b on c.
    fn tower() -> Task {
        let blocks = ["a", "b", "c"];
        let mut facts = vec!["(handempty)".to_string()];
        for x in blocks {
            for p in ["ontable", "clear", "holding"] {
                facts.push(format!("({p} {x})"));
            }
            for y in blocks.iter().filter(|&&y| y != x) {
                facts.push(format!("(on {x} {y})"));
            }
        }
        let names: Vec<&str> = facts.iter().map(String::as_str).collect();
        let mut b = TaskBuilder::new(&names, &[]);
        for x in blocks {
            let (t, c, h) = (
                format!("(ontable {x})"),
                format!("(clear {x})"),
                format!("(holding {x})"),
            );
            b = b.op(
                &format!("(pick-up {x})"),
                1,
                &[&c, &t, "(handempty)"],
                &[&h],
                &[&c, &t, "(handempty)"],
            );
            b = b.op(
                &format!("(put-down {x})"),
                1,
                &[&h],
                &[&c, &t, "(handempty)"],
                &[&h],
            );
            for y in blocks.iter().filter(|&&y| y != x) {
                let (on, cy) = (format!("(on {x} {y})"), format!("(clear {y})"));
                b = b.op(
                    &format!("(stack {x} {y})"),
                    1,
                    &[&h, &cy],
                    &[&on, &c, "(handempty)"],
                    &[&h, &cy],
                );
                b = b.op(
                    &format!("(unstack {x} {y})"),
                    1,
                    &[&on, &c, "(handempty)"],
                    &[&h, &cy],
                    &[&on, &c, "(handempty)"],
                );
            }
        }
        b.init(&[
            "(handempty)",
            "(ontable a)",
            "(ontable b)",
            "(ontable c)",
            "(clear a)",
            "(clear b)",
            "(clear c)",
        ])
        .goal(&["(on a b)", "(on b c)"], &[])
        .build()
    }

    #[test]
    fn the_lower_goal_is_ordered_before_the_upper_one_and_counted_until_reached() {
        let t = Arc::new(tower());
        let g = LandmarkGraph::generate(&t);
        let id = |name: &str| {
            let f = id_in(&t, name);
            g.landmarks.iter().position(|l| l.facts == [f]).unwrap() as u32
        };
        let (upper, lower) = (id("(on a b)"), id("(on b c)"));
        let before_upper: Vec<String> = g.landmarks[upper as usize]
            .reasonable
            .iter()
            .map(|&l| t.facts[g.landmarks[l as usize].facts[0] as usize].clone())
            .collect();
        // Also what stacking b needs: holding b, and c clear (lost under a tower).
        assert!(
            before_upper.contains(&"(on b c)".to_string()),
            "{before_upper:?}"
        );
        assert!(!g.landmarks[lower as usize].reasonable.contains(&upper));
        // Along the two one-stack paths from the start, the upper goal reached first
        // still counts (the lower one is not there yet): it is further from the goal.
        let mut h = LandmarkCount::new(t.clone(), CostType::One, false);
        let init = [
            "(handempty)",
            "(ontable a)",
            "(ontable b)",
            "(ontable c)",
            "(clear a)",
            "(clear b)",
            "(clear c)",
        ];
        h.evaluate(&state(&t, &init), 0, None).unwrap();
        let mut walk = |ids: [u32; 2], states: [&[&str]; 2]| {
            h.notify_transition(0, 0, ids[0]);
            h.evaluate(&state(&t, states[0]), ids[0], None).unwrap();
            h.notify_transition(ids[0], 0, ids[1]);
            h.evaluate(&state(&t, states[1]), ids[1], None).unwrap()
        };
        let hu = walk(
            [1, 2],
            [
                &[
                    "(holding a)",
                    "(ontable b)",
                    "(ontable c)",
                    "(clear b)",
                    "(clear c)",
                ],
                &[
                    "(on a b)",
                    "(clear a)",
                    "(handempty)",
                    "(ontable b)",
                    "(ontable c)",
                    "(clear c)",
                ],
            ],
        );
        let hl = walk(
            [3, 4],
            [
                &[
                    "(holding b)",
                    "(ontable a)",
                    "(ontable c)",
                    "(clear a)",
                    "(clear c)",
                ],
                &[
                    "(on b c)",
                    "(clear b)",
                    "(handempty)",
                    "(ontable a)",
                    "(ontable c)",
                    "(clear a)",
                ],
            ],
        );
        // Lower first: on a b and holding a to go. Upper first: on b c, holding b, and
        // on a b again (without the reasonable order it would count 3).
        assert_eq!((hu, hl), (4, 2));
    }
}
