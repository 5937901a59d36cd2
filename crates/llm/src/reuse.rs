//! When a prompt may start from the keys and values that the prompt before it left in
//! the model, so that its log-probabilities are bit-identical to running it from
//! position 0 (and an answer never depends on the questions asked before it).
//!
//! Every matrix product of the model is computed per token, except two parts of
//! attention, whose sums depend on the shape of the computation:
//! - the scores of the `m` new tokens against all `len` keys (an m × len product): the
//!   gemm crate sums them as the whole prompt's only with two rows or more (three here,
//!   for a margin) and more
//!   than 16 × 16 entries (else its matrix-vector or dot-product kernels run);
//! - the softmax of a score row (candle's `vec_sum`, in AVX2 builds): the first
//!   `32 ⌊n/32⌋` entries of a row of `n` are summed in eight-wide lanes, the rest one
//!   by one. A cached key at position t was computed in a pass over rows of some
//!   length `ran`; the same key in a fresh pass over the new prompt's rows of `len`
//!   is the same only if both put the entries up to t on the same side of that line,
//!   i.e. `min(V(ran), shared) = min(V(len), shared)` with `V(n) = 32 ⌊n/32⌋`.
//!
//! Single tokens fed after a prompt (generation, continuation scores) take the
//! matrix-vector kernels, so their keys are never reused. The test
//! `prefix_reuse_gives_the_same_distribution_bit_for_bit` checks the rule on the model.

/// The tokens whose keys and values the model holds, and how far they can be reused.
#[derive(Clone, Debug, Default)]
pub(crate) struct PromptCache {
    tokens: Vec<u32>,
    /// Prompt tokens run so far, and how many of them came from the cache.
    stats: ReuseStats,
    /// Leading tokens whose keys equal a fresh pass's over a prompt of `ran` tokens.
    exact: usize,
    ran: usize,
}

/// How much of the prompts run came from the cache.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReuseStats {
    /// Prompt tokens of every query.
    pub prompt_tokens: usize,
    /// Of those, tokens whose keys and values were reused.
    pub reused_tokens: usize,
}

/// Lanes of candle's summation in this build (0: it sums one by one, or its kernels
/// are not known here, so nothing is reused).
const SUM_STEP: usize = if cfg!(target_feature = "avx2") { 32 } else { 0 };

/// Whether `shared` cached tokens from a pass over `ran` tokens can start a prompt of
/// `len` tokens.
fn reusable(ran: usize, shared: usize, len: usize) -> bool {
    if SUM_STEP == 0 || shared == 0 || shared >= len {
        return false;
    }
    let new = len - shared;
    let lanes = |n: usize| n / SUM_STEP * SUM_STEP;
    new >= 3 && new * len > 256 && lanes(ran).min(shared) == lanes(len).min(shared)
}

impl PromptCache {
    /// The longest prefix of `prompt` the cache can start it from (0: run it all).
    pub(crate) fn reusable_prefix(&self, prompt: &[u32]) -> usize {
        let common = self
            .tokens
            .iter()
            .zip(prompt)
            .take_while(|(a, b)| a == b)
            .count()
            .min(self.exact);
        (1..=common)
            .rev()
            .find(|&s| reusable(self.ran, s, prompt.len()))
            .unwrap_or(0)
    }

    /// Records that `prompt` was run, from scratch or from a reusable prefix; the
    /// model's cache now holds exactly the prompt.
    pub(crate) fn ran_prompt(&mut self, prompt: &[u32], reused: usize) {
        self.stats.prompt_tokens += prompt.len();
        self.stats.reused_tokens += reused;
        self.tokens = prompt.to_vec();
        self.exact = prompt.len();
        self.ran = prompt.len();
    }

    /// Records one more token fed on its own after the cached ones.
    pub(crate) fn ran_token(&mut self, token: u32) {
        self.tokens.push(token);
    }

    /// Forgets the cached tokens (the model's cache is unknown or was replaced).
    pub(crate) fn clear(&mut self) {
        *self = PromptCache {
            stats: self.stats,
            ..PromptCache::default()
        };
    }

    /// This cache with the counts of `stats` (a parked cache taking over).
    pub(crate) fn with_stats(self, stats: ReuseStats) -> Self {
        PromptCache { stats, ..self }
    }

    /// Whether no tokens are cached.
    pub(crate) fn is_empty(&self) -> bool {
        self.tokens.is_empty()
    }

    /// Prompt tokens run and reused so far.
    pub(crate) fn stats(&self) -> ReuseStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reuse_needs_new_rows_and_the_same_summation_lanes() {
        if SUM_STEP == 0 {
            assert!(!reusable(95, 60, 95));
            return;
        }
        // Rotations of one question: the same length, so the lanes agree.
        assert!(reusable(95, 60, 95));
        // One new token, or a 2 × 100 score block, takes other kernels.
        assert!(!reusable(95, 94, 95));
        assert!(!reusable(100, 98, 100));
        assert!(!reusable(200, 198, 200));
        assert!(reusable(200, 197, 200));
        // Keys computed over rows of 100 (lanes up to 96) against rows of 90 (64):
        // positions 64..70 would be summed differently.
        assert!(!reusable(100, 70, 90));
        assert!(reusable(100, 60, 90));
        assert!(!reusable(95, 0, 95));
    }

    #[test]
    fn the_longest_reusable_prefix_within_the_exact_part() {
        let mut c = PromptCache::default();
        let a: Vec<u32> = (0..100).collect();
        assert_eq!(c.reusable_prefix(&a), 0);
        c.ran_prompt(&a, 0);
        let mut b: Vec<u32> = (0..70).collect();
        b.extend(200..220);
        // 70 shared, but a 90-token prompt's lanes end at 64.
        let s = c.reusable_prefix(&b);
        if SUM_STEP == 32 {
            assert_eq!(s, 64);
        }
        // Tokens fed one by one are never reused.
        c.ran_token(5);
        let mut d = a.clone();
        d.extend([5, 6, 7]);
        assert!(c.reusable_prefix(&d) <= 100);
        c.clear();
        assert_eq!(c.reusable_prefix(&a), 0);
        assert_eq!(c.stats().prompt_tokens, 100);
    }
}
