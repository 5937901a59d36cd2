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
