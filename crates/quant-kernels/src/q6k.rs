//! candle's Q6_K × Q8_K dot product (`vec_dot_q6k_q8k`) with `vpdpwssd`.
//!
//! candle rebuilds each six-bit value from its low nibble and high two bits, subtracts
//! 32 through a second `maddubs` with the token, and multiplies by the sub-block
//! scales, for every token. Here a weight row is unpacked once per tile of tokens into
//! sixteen-bit products `(q6 − 32) · scale` (|·| ≤ 4096), and [`dot`] takes
//! four rows and the token's bytes widened to sixteen bits, so that `vpdpwssd` sums
//! pairs of products; adding neighbouring lanes at the end of a block gives candle's
//! lanes of four.

use super::{hsum_float_8, RawQ8K, Unpacked, QK_K};
use candle_core::quantized::k_quants::BlockQ6K;
use std::cell::RefCell;

/// candle's `BlockQ6K` (`#[repr(C)]`): 128 bytes of low nibbles, 64 of high bit
/// pairs, sixteen signed sub-block scales, a half-float scale.
#[repr(C)]
pub(crate) struct RawQ6K {
    pub(super) ql: [u8; QK_K / 2],
    pub(super) qh: [u8; QK_K / 4],
    pub(super) scales: [i8; QK_K / 16],
    pub(super) d: u16,
}

/// One weight block unpacked for [`dot`]: `(q6 − 32) · scale` for the 256 values,
/// in candle's eight vectors of 32 (vector `4j + c` holds values `128j + 32c ..`).
#[repr(C, align(64))]
#[derive(Clone, Copy)]
pub(crate) struct Decoded {
    pub(super) w: [[i16; 32]; 8],
    pub(super) d: f32,
}

impl Default for Decoded {
    fn default() -> Decoded {
        Decoded {
            w: [[0; 32]; 8],
            d: 0.0,
        }
    }
}

thread_local! {
    /// The rows being dotted, unpacked (one group per rayon worker).
    static ROWS: RefCell<Vec<Decoded>> = const { RefCell::new(Vec::new()) };
}

// SAFETY: `RawQ6K` is `#[repr(C)]` with exactly the fields of `BlockQ6K` (layout
// checked by `as_layout`); every bit pattern is valid for them.
#[allow(unsafe_code)]
unsafe impl Unpacked for Decoded {
    type Block = BlockQ6K;
    type Raw = RawQ6K;

    /// Unpacks one block as candle's kernel reads it: for half `j` and vector `c`, the low
    /// nibble (`c < 2`) or high nibble of `ql[64j + 32(c mod 2) + i]`, bits `2c, 2c + 1` of
    /// `qh[32j + i]` above it, and scale `8j + 2c` for the first sixteen values, `8j + 2c + 1`
    /// for the rest.
    fn decode(x: &RawQ6K, out: &mut Decoded) {
        for j in 0..2 {
            let (ql, qh) = (&x.ql[64 * j..64 * j + 64], &x.qh[32 * j..32 * j + 32]);
            for c in 0..4 {
                let w = &mut out.w[4 * j + c];
                for (i, v) in w.iter_mut().enumerate() {
                    let l = ql[32 * (c % 2) + i];
                    let low = if c < 2 { l & 0xf } else { l >> 4 };
                    let q6 = low | (((qh[i] >> (2 * c)) & 3) << 4);
                    let s = x.scales[8 * j + 2 * c + i / 16];
                    *v = (i16::from(q6) - 32) * i16::from(s);
                }
            }
        }
        out.d = half::f16::from_bits(x.d).to_f32();
    }

    fn with_rows<T>(f: impl FnOnce(&mut Vec<Decoded>) -> T) -> T {
        ROWS.with_borrow_mut(f)
    }

    #[allow(unsafe_code)]
    fn packed_dot(row: &[RawQ6K], y: &[RawQ8K]) -> f32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `vnni::packed_rows`, the only caller, asserted that the CPU has
            // every feature `packed_dot` enables.
            unsafe { packed_dot(row, y) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            unreachable!("vnni::q6k is x86-64 only ({}, {})", row.len(), y.len())
        }
    }

    #[allow(unsafe_code)]
    fn dot<const R: usize>(rows: [&[Decoded]; R], y: &[RawQ8K]) -> [f32; R] {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `vnni::dot_rows`, the only caller, asserted that the CPU has
            // every feature `dot` enables.
            unsafe { dot(rows, y) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            unreachable!(
                "vnni::q6k is x86-64 only ({:?}, {})",
                rows.map(|r| r.len()),
                y.len()
            )
        }
    }
}

/// The dot products of `R` unpacked rows with one token's blocks, each in candle's
/// order: per block, the integer lane sums (sixteen lanes of pairs, then neighbours
/// added: candle's eight lanes of four) and one `fma` into the eight float lanes.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni,avx2,fma")]
fn dot<const R: usize>(rows: [&[Decoded]; R], y: &[RawQ8K]) -> [f32; R] {
    use std::arch::x86_64::*;
    let mut acc = [_mm256_setzero_ps(); R];
    for (b, y) in y.iter().enumerate() {
        let x: [&Decoded; R] = std::array::from_fn(|r| &rows[r][b]);
        // SAFETY: every load reads inside a row's block `b` or the token's block `b`
        // (64 bytes of a vector of 32 `i16`, 32 bytes of the 256 `qs`; `tokens` checked
        // the lengths, the rows have as many blocks); unaligned loads throughout.
        unsafe {
            let mut s = [_mm512_setzero_si512(); R];
            for v in 0..8 {
                let q8 = _mm512_cvtepi8_epi16(_mm256_loadu_si256(y.qs[32 * v..].as_ptr().cast()));
                for r in 0..R {
                    let w = _mm512_loadu_si512(x[r].w[v].as_ptr().cast());
                    s[r] = _mm512_dpwssd_epi32(s[r], w, q8);
                }
            }
            for r in 0..R {
                let fours = _mm512_add_epi32(s[r], _mm512_srli_epi64::<32>(s[r]));
                let sumi = _mm512_cvtepi64_epi32(fours);
                let d = y.d * x[r].d;
                acc[r] = _mm256_fmadd_ps(_mm256_set1_ps(d), _mm256_cvtepi32_ps(sumi), acc[r]);
            }
        }
    }
    std::array::from_fn(|r| hsum_float_8(acc[r]))
}

/// One row's dot product with one token straight from the packed blocks (for the
/// few tokens, generation's one, for which unpacking a row does not pay), in candle's
/// order: `row` holds the row's blocks (as many as `y`'s) and may go on with the
/// following rows', which are prefetched. Per 128 values, candle's four vectors of 32 six-bit values are built two to
/// a register (the 64 bytes of low nibbles, the 32 of high bit pairs in both halves
/// shifted by a different amount in each), with candle's `maddubs` products and
/// subtraction of `32 · q8`; `vpdpwssd` multiplies by the sub-block scales and sums
/// the pairs into sixteen lanes, and the two halves added are candle's eight lanes.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni,avx2,fma")]
pub(super) fn packed_dot(row: &[RawQ6K], y: &[RawQ8K]) -> f32 {
    use std::arch::x86_64::*;
    let (m4, m2, m32s) = (
        _mm512_set1_epi8(0xf),
        _mm512_set1_epi8(3),
        _mm512_set1_epi8(32),
    );
    // Word shifts of the lower and upper half: the high bit pairs of vectors 0 and 1,
    // then of vectors 2 and 3.
    let halves = |l: i16, h: i16| {
        _mm512_inserti64x4::<1>(
            _mm512_castsi256_si512(_mm256_set1_epi16(l)),
            _mm256_set1_epi16(h),
        )
    };
    let (first, second) = (halves(0, 2), halves(4, 6));
    // Scales 4i, 4i + 1, 4i + 2, 4i + 3, each for 16 values (eight words).
    let quarter = |i: i16| {
        let s: [i16; 32] = std::array::from_fn(|w| 4 * i + w as i16 / 8);
        // SAFETY: 64 bytes of a 32-word array.
        unsafe { _mm512_loadu_si512(s.as_ptr().cast()) }
    };
    let picks = [quarter(0), quarter(1), quarter(2), quarter(3)];
    let mut acc = _mm256_setzero_ps();
    for (b, (x, y)) in row.iter().zip(y).enumerate() {
        super::prefetch(row, b + super::PREFETCH);
        let d = y.d * half::f16::from_bits(x.d).to_f32();
        // SAFETY: every load reads inside block `x` or `y` (64 of the 128 `ql`, 32 of
        // the 64 `qh`, the 16 `scales`, 64 of the 256 `qs`); unaligned loads.
        unsafe {
            let scales = _mm512_castsi256_si512(_mm256_cvtepi8_epi16(_mm_loadu_si128(
                x.scales.as_ptr().cast(),
            )));
            let mut sumi = _mm512_setzero_si512();
            for j in 0..2 {
                let ql = _mm512_loadu_si512(x.ql[64 * j..].as_ptr().cast());
                let qh = _mm512_broadcast_i64x4(_mm256_loadu_si256(x.qh[32 * j..].as_ptr().cast()));
                let high = |shift| {
                    _mm512_slli_epi16::<4>(_mm512_and_si512(_mm512_srlv_epi16(qh, shift), m2))
                };
                let pair = [
                    _mm512_or_si512(_mm512_and_si512(ql, m4), high(first)),
                    _mm512_or_si512(
                        _mm512_and_si512(_mm512_srli_epi16::<4>(ql), m4),
                        high(second),
                    ),
                ];
                for (c, q6) in pair.into_iter().enumerate() {
                    let q8 = _mm512_loadu_si512(y.qs[128 * j + 64 * c..].as_ptr().cast());
                    let p16 = _mm512_sub_epi16(
                        _mm512_maddubs_epi16(q6, q8),
                        _mm512_maddubs_epi16(m32s, q8),
                    );
                    let s = _mm512_permutexvar_epi16(picks[2 * j + c], scales);
                    sumi = _mm512_dpwssd_epi32(sumi, s, p16);
                }
            }
            let sumi = _mm256_add_epi32(
                _mm512_castsi512_si256(sumi),
                _mm512_extracti64x4_epi64::<1>(sumi),
            );
            acc = _mm256_fmadd_ps(_mm256_set1_ps(d), _mm256_cvtepi32_ps(sumi), acc);
        }
    }
    hsum_float_8(acc)
}

#[cfg(test)]
mod tests {
    use super::super::available;
    use super::super::tests::{as_raw_mut, blocks, uniform};
    use super::*;
    use candle_core::quantized::k_quants::BlockQ8K;
    use rand::{Rng, SeedableRng};

    /// Checks every row of `w` (rows of `blocks`) against candle's kernel.
    fn check(w: &[BlockQ6K], blocks: usize, xs: &[Vec<BlockQ8K>]) {
        super::super::tests::check::<Decoded>(w, blocks, xs);
    }

    #[test]
    fn equals_candles_kernel_bit_for_bit_on_random_blocks() {
        if !available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        for (n, seed) in [(1, 1), (6, 2), (35, 3)] {
            let w: Vec<BlockQ6K> = blocks(&uniform(6 * n, 0.05, seed));
            let xs: Vec<Vec<BlockQ8K>> = (0..6)
                .map(|t| blocks(&uniform(n, 3.0, seed * 10 + t)))
                .collect();
            check(&w, n, &xs);
        }
    }

    #[test]
    fn equals_candles_kernel_at_the_extremes_of_every_field() {
        if !available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut w: Vec<BlockQ6K> = blocks(&uniform(4, 0.05, 9));
        let mut x: Vec<BlockQ8K> = blocks(&uniform(4, 3.0, 10));
        for (i, b) in as_raw_mut::<_, RawQ6K>(&mut w).iter_mut().enumerate() {
            let (bits, scale) = [(0xff, -128), (0x00, -128), (0xff, 127), (0x00, 127)][i];
            b.ql = [bits; QK_K / 2];
            b.qh = [bits; QK_K / 4];
            b.scales = [scale; QK_K / 16];
            b.d = half::f16::from_f32(rng.random_range(-2.0..2.0)).to_bits();
        }
        for (i, b) in as_raw_mut::<_, RawQ8K>(&mut x).iter_mut().enumerate() {
            b.qs = [if i % 2 == 0 { -128 } else { 127 }; QK_K];
            b.d = rng.random_range(-10.0..10.0);
        }
        // As one row of four blocks, and as four rows of one block (dotted together).
        let singles: Vec<Vec<BlockQ8K>> = x.chunks(1).map(|b| b.to_vec()).collect();
        check(&w, 1, &singles);
        check(&w, 4, &[x]);
    }

    #[test]
    fn every_value_and_scale_position_is_read_where_candle_reads_it() {
        if !available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut w: Vec<BlockQ6K> = blocks(&uniform(2, 0.05, 12));
        for b in as_raw_mut::<_, RawQ6K>(&mut w) {
            b.ql.iter_mut().for_each(|q| *q = rng.random());
            b.qh.iter_mut().for_each(|q| *q = rng.random());
            b.scales.iter_mut().for_each(|s| *s = rng.random());
        }
        let xs: Vec<Vec<BlockQ8K>> = (0..5).map(|t| blocks(&uniform(2, 3.0, 20 + t))).collect();
        check(&w, 2, &xs);
    }
}
