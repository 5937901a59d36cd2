//! States as packed bit sets over facts, and a registry that stores each distinct state
//! once in one arena and hands out dense ids.

use crate::task::FactId;
use hashbrown::HashTable;
use std::hash::{BuildHasher, Hasher};

/// Dense id of a registered state.
pub type StateId = u32;

/// Bit access on a packed state.
pub trait Bits {
    /// Whether fact `f` holds.
    fn bit(&self, f: FactId) -> bool;
    /// Makes `f` hold.
    fn set_bit(&mut self, f: FactId);
    /// Makes `f` not hold.
    fn clear_bit(&mut self, f: FactId);
}

impl Bits for [u64] {
    #[inline]
    fn bit(&self, f: FactId) -> bool {
        self[(f >> 6) as usize] >> (f & 63) & 1 == 1
    }
    #[inline]
    fn set_bit(&mut self, f: FactId) {
        self[(f >> 6) as usize] |= 1 << (f & 63);
    }
    #[inline]
    fn clear_bit(&mut self, f: FactId) {
        self[(f >> 6) as usize] &= !(1 << (f & 63));
    }
}

/// Number of words for `n` facts.
pub fn words_for(n: usize) -> usize {
    n.div_ceil(64).max(1)
}

/// Stores distinct states contiguously.
pub struct StateRegistry {
    words: usize,
    arena: Vec<u64>,
    table: HashTable<StateId>,
    hasher: rustc_hash::FxBuildHasher,
}

impl StateRegistry {
    /// An empty registry for states of `words` words.
    pub fn new(words: usize) -> Self {
        StateRegistry {
            words,
            arena: Vec::new(),
            table: HashTable::new(),
            hasher: rustc_hash::FxBuildHasher,
        }
    }

    fn hash(hasher: &rustc_hash::FxBuildHasher, s: &[u64]) -> u64 {
        let mut h = hasher.build_hasher();
        for &w in s {
            h.write_u64(w);
        }
        h.finish()
    }

    /// Registers a state; returns its id and whether it was new.
    pub fn insert(&mut self, state: &[u64]) -> (StateId, bool) {
        let words = self.words;
        let hash = Self::hash(&self.hasher, state);
        let arena = &self.arena;
        if let Some(&id) = self.table.find(hash, |&id| {
            &arena[id as usize * words..(id as usize + 1) * words] == state
        }) {
            return (id, false);
        }
        let id = (self.arena.len() / words) as StateId;
        self.arena.extend_from_slice(state);
        let (arena, hasher) = (&self.arena, &self.hasher);
        self.table.insert_unique(hash, id, |&i| {
            Self::hash(hasher, &arena[i as usize * words..(i as usize + 1) * words])
        });
        (id, true)
    }

    /// The state with id `id`.
    pub fn get(&self, id: StateId) -> &[u64] {
        &self.arena[id as usize * self.words..(id as usize + 1) * self.words]
    }

    /// Number of registered states.
    pub fn len(&self) -> usize {
        self.arena.len() / self.words
    }

    /// Whether no state is registered.
    pub fn is_empty(&self) -> bool {
        self.arena.is_empty()
    }

    /// Bytes used by stored states.
    pub fn memory_bytes(&self) -> usize {
        self.arena.capacity() * 8 + self.table.capacity() * 12
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_are_set_and_cleared_across_word_boundaries() {
        let mut s = vec![0u64; words_for(130)];
        assert_eq!(s.len(), 3);
        for f in [0, 63, 64, 129] {
            s.set_bit(f);
        }
        let set: Vec<FactId> = (0..130).filter(|&f| s.bit(f)).collect();
        assert_eq!(set, [0, 63, 64, 129]);
        s.clear_bit(63);
        assert!(!s.bit(63) && s.bit(64));
        assert_eq!(words_for(0), 1);
        assert_eq!(words_for(64), 1);
    }

    #[test]
    fn the_registry_stores_each_distinct_state_once_with_dense_ids() {
        let mut reg = StateRegistry::new(2);
        assert!(reg.is_empty());
        assert_eq!(reg.insert(&[1, 0]), (0, true));
        assert_eq!(reg.insert(&[0, 1]), (1, true));
        assert_eq!(reg.insert(&[1, 0]), (0, false));
        for i in 2..500u64 {
            assert_eq!(reg.insert(&[i, i]), (i as StateId, true));
        }
        assert_eq!(reg.insert(&[0, 1]), (1, false));
        assert_eq!(reg.len(), 500);
        assert_eq!(reg.get(1), [0, 1]);
        assert_eq!(reg.get(499), [499, 499]);
    }
}
