//! Pairs of facts that no reachable state holds together (h² mutexes), found by
//! forward reachability over fact pairs (Bonet and Geffner's h²), for the landmark
//! orderings of Hoffmann, Porteous and Sebastia.
//!
//! The reachable pairs are over-approximated, so every pair reported mutex is one:
//! conditional effects count as possible adds and never as deletes, negative
//! preconditions and derived facts are ignored (a derived fact is mutex with nothing).
//! The fixpoint's work is bounded (deterministically, by word operations, not by the
//! clock); a task too large for it gets no mutexes, which only weakens the orderings.

use crate::task::{FactId, Task};

/// Bitset words per row times rows above which no mutexes are computed.
const MAX_MATRIX_WORDS: usize = 2_000_000;
/// Word operations the fixpoint may spend (about 0.1 s).
const MAX_WORK: u64 = 100_000_000;
/// Passes over the operators the fixpoint is assumed to need when deciding up front
/// whether it fits in [`MAX_WORK`].
const EXPECTED_PASSES: u64 = 8;

/// The mutex pairs of a task's basic facts.
pub struct Mutexes {
    words: usize,
    /// Row `f`: the facts reachable together with `f` (`f` itself when reachable).
    /// Empty when nothing was computed.
    reach: Vec<u64>,
    derived: Vec<bool>,
}

impl Mutexes {
    /// Computes the mutexes of `task`, or none when the task is too large.
    pub fn compute(task: &Task) -> Self {
        let n = task.num_facts();
        let words = n.div_ceil(64).max(1);
        let mut m = Mutexes {
            words,
            reach: Vec::new(),
            derived: task.derived.clone(),
        };
        let pass: u64 = task
            .operators
            .iter()
            .map(|o| ((o.pre.len() + o.add.len() + o.cond.len() + 1) * words) as u64)
            .sum();
        if n.saturating_mul(words) > MAX_MATRIX_WORDS || pass * EXPECTED_PASSES > MAX_WORK {
            return m;
        }
        m.reach = vec![0; n * words];
        if !m.fixpoint(task) {
            m.reach.clear();
        }
        m
    }

    /// Whether the pair was computed at all (false: the task was too large).
    pub fn is_known(&self) -> bool {
        !self.reach.is_empty()
    }

    /// Whether no reachable state holds both basic facts `a` and `b` (`a != b`).
    pub fn are_mutex(&self, a: FactId, b: FactId) -> bool {
        let (a, b) = (a as usize, b as usize);
        if !self.is_known() || a == b || self.derived[a] || self.derived[b] {
            return false;
        }
        self.reach[a * self.words + b / 64] >> (b % 64) & 1 == 0
    }

    fn set(&mut self, a: usize, b: usize) -> bool {
        let w = &mut self.reach[a * self.words + b / 64];
        let bit = 1u64 << (b % 64);
        let new = *w & bit == 0;
        *w |= bit;
        new
    }

    /// Runs the pair reachability to its fixpoint; false when the work bound is hit.
    fn fixpoint(&mut self, task: &Task) -> bool {
        let basic = |f: &FactId| !task.derived[*f as usize];
        for &p in task.init.iter().filter(|f| basic(f)) {
            for &q in task.init.iter().filter(|f| basic(f)) {
                self.set(p as usize, q as usize);
            }
        }
        let w = self.words;
        let mut compat = vec![0u64; w];
        let mut work = 0u64;
        let mut changed = true;
        while changed {
            changed = false;
            for op in &task.operators {
                let pre: Vec<usize> = op
                    .pre
                    .iter()
                    .filter(|f| basic(f))
                    .map(|&f| f as usize)
                    .collect();
                let mut adds: Vec<usize> = op
                    .add
                    .iter()
                    .filter(|f| basic(f))
                    .map(|&f| f as usize)
                    .collect();
                adds.extend(
                    op.cond
                        .iter()
                        .filter(|c| c.add && basic(&c.fact))
                        .map(|c| c.fact as usize),
                );
                work += ((pre.len() + adds.len() + 1) * w) as u64;
                if work > MAX_WORK {
                    return false;
                }
                if adds.is_empty() || !self.pairwise_reached(&pre) {
                    continue;
                }
                self.compatible(&pre, &mut compat);
                for &d in &op.del {
                    compat[d as usize / 64] &= !(1u64 << (d % 64));
                }
                for &a in &adds {
                    changed |= self.add_row(a, &compat, &adds);
                }
            }
        }
        true
    }

    /// Whether every pair of `pre` (each fact with itself too) is reachable.
    fn pairwise_reached(&self, pre: &[usize]) -> bool {
        pre.iter().all(|&p| {
            pre.iter()
                .all(|&q| self.reach[p * self.words + q / 64] >> (q % 64) & 1 == 1)
        })
    }

    /// The facts reachable together with all of `pre` (all reachable facts if empty).
    fn compatible(&self, pre: &[usize], out: &mut [u64]) {
        let w = self.words;
        match pre.split_first() {
            Some((&p, rest)) => {
                out.copy_from_slice(&self.reach[p * w..(p + 1) * w]);
                for &q in rest {
                    for (o, r) in out.iter_mut().zip(&self.reach[q * w..(q + 1) * w]) {
                        *o &= r;
                    }
                }
            }
            None => {
                out.fill(0);
                for f in 0..self.derived.len() {
                    if self.reach[f * w + f / 64] >> (f % 64) & 1 == 1 {
                        out[f / 64] |= 1 << (f % 64);
                    }
                }
            }
        }
    }

    /// Marks `a` reachable with every fact of `compat` and every add; symmetric.
    fn add_row(&mut self, a: usize, compat: &[u64], adds: &[usize]) -> bool {
        let w = self.words;
        let mut changed = false;
        for (k, &c) in compat.iter().enumerate() {
            let fresh = c & !self.reach[a * w + k];
            if fresh == 0 {
                continue;
            }
            changed = true;
            self.reach[a * w + k] |= fresh;
            let mut bits = fresh;
            while bits != 0 {
                let q = k * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                self.set(q, a);
            }
        }
        for &b in adds {
            changed |= self.set(a, b) | self.set(b, a);
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{id_in, TaskBuilder};

    /// A robot moving between three rooms and a box it may carry.
    fn rooms() -> Task {
        let mut b = TaskBuilder::new(&["(at a)", "(at b)", "(at c)", "(holding)", "(free)"], &[])
            .init(&["(at a)", "(free)"])
            .goal(&["(at c)"], &[]);
        for (x, y) in [("a", "b"), ("b", "c"), ("c", "a")] {
            let (from, to) = (format!("(at {x})"), format!("(at {y})"));
            b = b.op(&format!("(move {x} {y})"), 1, &[&from], &[&to], &[&from]);
        }
        b.op(
            "(grab)",
            1,
            &["(free)", "(at b)"],
            &["(holding)"],
            &["(free)"],
        )
        .build()
    }

    #[test]
    fn positions_of_one_robot_are_mutex_and_reachable_pairs_are_not() {
        let t = rooms();
        let m = Mutexes::compute(&t);
        let f = |n: &str| id_in(&t, n);
        assert!(m.is_known());
        assert!(m.are_mutex(f("(at a)"), f("(at b)")));
        assert!(m.are_mutex(f("(at b)"), f("(at c)")));
        assert!(m.are_mutex(f("(holding)"), f("(free)")));
        assert!(!m.are_mutex(f("(at a)"), f("(free)")));
        assert!(!m.are_mutex(f("(holding)"), f("(at c)")), "carried to c");
        assert!(!m.are_mutex(f("(holding)"), f("(at a)")), "and on to a");
    }
}
