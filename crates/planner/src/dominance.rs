//! Dominance between unary operators of the delete relaxation, as Fast Downward's
//! `RelaxationHeuristic::simplify` ([`undominated`]).

use crate::relaxation::{Unary, MAX_PRECONDITIONS_TO_TEST};
use crate::task::{Cost, FactId};
use rustc_hash::FxHashMap;

/// Which of `unary` no other dominates (see [`crate::relaxation::Relaxation::undominated`]);
/// `cost` is each one's cost, `n_facts` bounds the facts they add. The achievers of
/// one fact are compared among themselves, one fact at a time, so that the table of
/// their preconditions stays small.
pub(crate) fn undominated(unary: &[Unary], n_facts: usize, cost: &[Cost]) -> Vec<bool> {
    let mut keep = vec![true; unary.len()];
    let mut best: FxHashMap<&[FactId], (Cost, usize)> = FxHashMap::default();
    let mut subset: Vec<FactId> = Vec::with_capacity(MAX_PRECONDITIONS_TO_TEST);
    for achievers in by_effect(unary, n_facts).iter().filter(|a| a.len() > 1) {
        best.clear();
        // Bit k: some achiever has k preconditions (bit 63: 63 or more).
        let mut sizes = 0u64;
        for &i in achievers {
            let (pre, c) = (unary[i].pre.as_slice(), cost[i]);
            sizes |= 1 << pre.len().min(63);
            let entry = best.entry(pre).or_insert((c, i));
            if c < entry.0 {
                *entry = (c, i);
            }
        }
        achievers.iter().for_each(|&i| keep[i] = false);
        for (&pre, &(c, i)) in &best {
            keep[i] = !cheaper_subset(pre, c, sizes, &best, &mut subset);
        }
    }
    keep
}

/// The indices of `unary` grouped by the fact each adds, in order within a group.
fn by_effect(unary: &[Unary], n_facts: usize) -> Vec<Vec<usize>> {
    let mut groups = vec![Vec::new(); n_facts];
    for (i, u) in unary.iter().enumerate() {
        groups[u.eff as usize].push(i);
    }
    groups
}

/// Whether `best` has a proper subset of `pre` costing at most `c`; `sizes` has bit
/// k set when some key has k facts. Preconditions beyond
/// [`MAX_PRECONDITIONS_TO_TEST`] are not tested (their subsets are too many).
fn cheaper_subset(
    pre: &[FactId],
    c: Cost,
    sizes: u64,
    best: &FxHashMap<&[FactId], (Cost, usize)>,
    subset: &mut Vec<FactId>,
) -> bool {
    let k = pre.len();
    let smaller = sizes & ((1u64 << k.min(63)) - 1);
    if k > MAX_PRECONDITIONS_TO_TEST || smaller == 0 {
        return false;
    }
    // Bit j of `mask` keeps precondition j.
    (0..(1u32 << k) - 1)
        .filter(|mask| smaller >> mask.count_ones() & 1 == 1)
        .any(|mask| {
            subset.clear();
            subset.extend((0..k).filter(|j| mask >> j & 1 == 1).map(|j| pre[j]));
            best.get(subset.as_slice()).is_some_and(|&(b, _)| b <= c)
        })
}
