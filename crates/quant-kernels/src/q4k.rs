//! candle's Q4_K × Q8_K dot product (`vec_dot_q4k_q8k`) with `vpdpbusd`.
//!
//! A weight row is unpacked once per tile of tokens (each nibble times its scale, the
//! scale split in two parts of three bits so that the products stay bytes) and then
//! dotted, four rows at a time, with each token ([`dot`]) by `vpdpbusd`, which sums
//! the same groups of four byte products as candle's `madd` lanes, into two
//! accumulators per row for the whole block. Nothing saturates (nibbles ≤ 15,
//! |q8| ≤ 128, scales ≤ 63).

use super::{hsum_float_8, RawQ8K, Unpacked, QK_K};
use candle_core::quantized::k_quants::BlockQ4K;
use std::cell::RefCell;

/// candle's `BlockQ4K` (`#[repr(C)]`): half-float scale and minimum, twelve bytes of
/// packed six-bit sub-block scales and minimums, 128 bytes of nibbles.
#[repr(C)]
pub(crate) struct RawQ4K {
    pub(super) d: u16,
    pub(super) dmin: u16,
    pub(super) scales: [u8; 12],
    pub(super) qs: [u8; QK_K / 2],
}

/// One weight block unpacked for [`dot`]: each nibble times its sub-block's six-bit
/// scale, split as `scale = 8 · (scale >> 3) + (scale & 7)` so that both products fit
/// the unsigned bytes `vpdpbusd` takes (≤ 15 · 7), and every sub-block can go into
/// the same two accumulators.
#[repr(C, align(64))]
#[derive(Clone, Copy)]
pub(crate) struct Decoded {
    /// For each 64 values, nibble × (scale >> 3): the low nibbles of 32 bytes (with
    /// sub-block 2j's scale), then their high nibbles (sub-block 2j + 1's).
    pub(super) hi: [[u8; 64]; 4],
    /// The same, nibble × (scale & 7).
    pub(super) lo: [[u8; 64]; 4],
    /// The eight sub-block minimums.
    pub(super) mins: [i16; 8],
    pub(super) d: f32,
    pub(super) dmin: f32,
}

impl Default for Decoded {
    fn default() -> Decoded {
        Decoded {
            hi: [[0; 64]; 4],
            lo: [[0; 64]; 4],
            mins: [0; 8],
            d: 0.0,
            dmin: 0.0,
        }
    }
}

thread_local! {
    /// The rows being dotted, unpacked (one group per rayon worker).
    static ROWS: RefCell<Vec<Decoded>> = const { RefCell::new(Vec::new()) };
}

// SAFETY: `RawQ4K` is `#[repr(C)]` with exactly the fields of `BlockQ4K` (layout
// checked by `as_layout`); every bit pattern is valid for them.
#[allow(unsafe_code)]
unsafe impl Unpacked for Decoded {
    type Block = BlockQ4K;
    type Raw = RawQ4K;

    /// Unpacks one block: candle's scale shuffle (`utmp`), then nibbles and scales laid
    /// out per 64 values.
    fn decode(x: &RawQ4K, out: &mut Decoded) {
        let bytes = scales_and_mins(x);
        for j in 0..4 {
            let q = &x.qs[32 * j..32 * j + 32];
            let (s0, s1) = (bytes[2 * j], bytes[2 * j + 1]);
            for (i, &b) in q.iter().enumerate() {
                let (l, h) = (b & 0xf, b >> 4);
                out.hi[j][i] = l * (s0 >> 3);
                out.lo[j][i] = l * (s0 & 7);
                out.hi[j][32 + i] = h * (s1 >> 3);
                out.lo[j][32 + i] = h * (s1 & 7);
            }
        }
        for (m, &b) in out.mins.iter_mut().zip(&bytes[8..]) {
            *m = i16::from(b);
        }
        out.d = half::f16::from_bits(x.d).to_f32();
        out.dmin = half::f16::from_bits(x.dmin).to_f32();
    }

    fn with_rows<T>(f: impl FnOnce(&mut Vec<Decoded>) -> T) -> T {
        ROWS.with_borrow_mut(f)
    }

    #[allow(unsafe_code)]
    fn packed_dot(row: &[RawQ4K], y: &[RawQ8K]) -> f32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `vnni::packed_rows`, the only caller, asserted that the CPU has
            // every feature `packed_dot` enables.
            unsafe { packed_dot(row, y) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            unreachable!("vnni::q4k is x86-64 only ({}, {})", row.len(), y.len())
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
                "vnni::q4k is x86-64 only ({:?}, {})",
                rows.map(|r| r.len()),
                y.len()
            )
        }
    }
}

/// A block's eight six-bit sub-block scales, then its eight minimums, unpacked as
/// candle's kernel does (its `utmp` shuffle).
pub(super) fn scales_and_mins(x: &RawQ4K) -> [u8; 16] {
    const KMASK1: u32 = 0x3f3f3f3f;
    const KMASK2: u32 = 0x0f0f0f0f;
    const KMASK3: u32 = 0x03030303;
    let word = |i: usize| u32::from_le_bytes(x.scales[4 * i..4 * i + 4].try_into().unwrap());
    let mut utmp = [word(0), word(1), word(2), 0];
    utmp[3] = ((utmp[2] >> 4) & KMASK2) | (((utmp[1] >> 6) & KMASK3) << 4);
    let uaux = utmp[1] & KMASK1;
    utmp[1] = (utmp[2] & KMASK2) | (((utmp[0] >> 6) & KMASK3) << 4);
    utmp[2] = uaux;
    utmp[0] &= KMASK1;
    let mut bytes = [0u8; 16];
    for (chunk, u) in bytes.chunks_exact_mut(4).zip(utmp) {
        chunk.copy_from_slice(&u.to_le_bytes());
    }
    bytes
}

/// The dot products of `R` unpacked rows with one token's blocks, each in candle's
/// order: per block, the integer lane sums (`8 · hi + lo`, the eight lanes of candle's
/// `sumi`; the four of its minimum products) and one `fma` each into the lanes.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni,avx2,fma")]
fn dot<const R: usize>(rows: [&[Decoded]; R], y: &[RawQ8K]) -> [f32; R] {
    use std::arch::x86_64::*;
    let mut acc = [_mm256_setzero_ps(); R];
    let mut acc_m = [_mm_setzero_ps(); R];
    for (b, y) in y.iter().enumerate() {
        let x: [&Decoded; R] = std::array::from_fn(|r| &rows[r][b]);
        // SAFETY: every load reads inside a row's block `b` or the token's block `b`
        // (64, 32 or 16 bytes of arrays of that size or more; `vnni::tokens` checked the
        // lengths, the rows have as many blocks); unaligned loads throughout.
        unsafe {
            let bsums = _mm256_loadu_si256(y.bsums.as_ptr().cast());
            let q8s = _mm_hadd_epi16(
                _mm256_extracti128_si256::<0>(bsums),
                _mm256_extracti128_si256::<1>(bsums),
            );
            let mut h = [_mm512_setzero_si512(); R];
            let mut l = [_mm512_setzero_si512(); R];
            for j in 0..4 {
                let q8 = _mm512_loadu_si512(y.qs[64 * j..].as_ptr().cast());
                for r in 0..R {
                    let hi = _mm512_loadu_si512(x[r].hi[j].as_ptr().cast());
                    let lo = _mm512_loadu_si512(x[r].lo[j].as_ptr().cast());
                    h[r] = _mm512_dpbusd_epi32(h[r], hi, q8);
                    l[r] = _mm512_dpbusd_epi32(l[r], lo, q8);
                }
            }
            for r in 0..R {
                let (d, dmin) = (y.d * x[r].d, -y.d * x[r].dmin);
                let mins = _mm_loadu_si128(x[r].mins.as_ptr().cast());
                let prod = _mm_madd_epi16(mins, q8s);
                acc_m[r] = _mm_fmadd_ps(_mm_set1_ps(dmin), _mm_cvtepi32_ps(prod), acc_m[r]);
                let sum = _mm512_add_epi32(_mm512_slli_epi32::<3>(h[r]), l[r]);
                let sumi = _mm256_add_epi32(
                    _mm512_castsi512_si256(sum),
                    _mm512_extracti64x4_epi64::<1>(sum),
                );
                acc[r] = _mm256_fmadd_ps(_mm256_set1_ps(d), _mm256_cvtepi32_ps(sumi), acc[r]);
            }
        }
    }
    std::array::from_fn(|r| {
        // candle's `hsum_float_8(acc)` and its reduction of `acc_m`, in that order.
        let m = _mm_add_ps(acc_m[r], _mm_movehl_ps(acc_m[r], acc_m[r]));
        let m = _mm_add_ss(m, _mm_movehdup_ps(m));
        hsum_float_8(acc[r]) + _mm_cvtss_f32(m)
    })
}

/// One row's dot product with one token straight from the packed blocks (for the
/// few tokens, generation's one, for which unpacking a row does not pay), in candle's
/// order: `row` holds the row's blocks (as many as `y`'s) and may go on with the
/// following rows', which are prefetched. Per 64 values, the 32 packed bytes are loaded into both halves of a vector,
/// low nibbles kept in one half and high nibbles in the other, and `maddubs` pairs
/// them with the token's 64 bytes as candle's two `maddubs` do; `vpdpwssd` multiplies
/// each half by its sub-block's scale and sums the pairs into sixteen lanes, and the
/// two halves added are candle's eight lanes. Nothing saturates (as candle's).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni,avx2,fma")]
pub(super) fn packed_dot(row: &[RawQ4K], y: &[RawQ8K]) -> f32 {
    use std::arch::x86_64::*;
    let m4 = _mm512_set1_epi8(0xf);
    // Shift the upper 32 bytes' words right by 4: their high nibbles.
    let nibbles = _mm512_inserti64x4::<1>(_mm512_setzero_si512(), _mm256_set1_epi16(4));
    // Word `2j` of the scales in the lower half, `2j + 1` in the upper.
    let pick = |j: i16| {
        let (l, h) = (2 * j, 2 * j + 1);
        _mm512_inserti64x4::<1>(
            _mm512_castsi256_si512(_mm256_set1_epi16(l)),
            _mm256_set1_epi16(h),
        )
    };
    let picks = [pick(0), pick(1), pick(2), pick(3)];
    let mut acc = _mm256_setzero_ps();
    let mut acc_m = _mm_setzero_ps();
    for (b, (x, y)) in row.iter().zip(y).enumerate() {
        super::prefetch(row, b + super::PREFETCH);
        let d = y.d * half::f16::from_bits(x.d).to_f32();
        let dmin = -y.d * half::f16::from_bits(x.dmin).to_f32();
        let bytes = scales_and_mins(x);
        // SAFETY: every load reads inside block `x` or `y` (32 of the 128 `qs`, 64 of
        // the 256 `qs`, the 16 `bsums`, the 16 unpacked scale bytes); unaligned loads.
        unsafe {
            let sm = _mm256_cvtepu8_epi16(_mm_loadu_si128(bytes.as_ptr().cast()));
            let bsums = _mm256_loadu_si256(y.bsums.as_ptr().cast());
            let q8s = _mm_hadd_epi16(
                _mm256_extracti128_si256::<0>(bsums),
                _mm256_extracti128_si256::<1>(bsums),
            );
            let prod = _mm_madd_epi16(_mm256_extracti128_si256::<1>(sm), q8s);
            acc_m = _mm_fmadd_ps(_mm_set1_ps(dmin), _mm_cvtepi32_ps(prod), acc_m);
            let scales = _mm512_castsi256_si512(sm);
            let mut sumi = _mm512_setzero_si512();
            for (j, pick) in picks.iter().enumerate() {
                let q4 = _mm512_broadcast_i64x4(_mm256_loadu_si256(x.qs[32 * j..].as_ptr().cast()));
                let q4 = _mm512_and_si512(_mm512_srlv_epi16(q4, nibbles), m4);
                let q8 = _mm512_loadu_si512(y.qs[64 * j..].as_ptr().cast());
                let p16 = _mm512_maddubs_epi16(q4, q8);
                sumi = _mm512_dpwssd_epi32(sumi, _mm512_permutexvar_epi16(*pick, scales), p16);
            }
            let sumi = _mm256_add_epi32(
                _mm512_castsi512_si256(sumi),
                _mm512_extracti64x4_epi64::<1>(sumi),
            );
            acc = _mm256_fmadd_ps(_mm256_set1_ps(d), _mm256_cvtepi32_ps(sumi), acc);
        }
    }
    let m = _mm_add_ps(acc_m, _mm_movehl_ps(acc_m, acc_m));
    let m = _mm_add_ss(m, _mm_movehdup_ps(m));
    hsum_float_8(acc) + _mm_cvtss_f32(m)
}

#[cfg(test)]
mod tests {
    use super::super::available;
    use super::super::tests::{as_raw_mut, blocks, uniform};
    use super::*;
    use candle_core::quantized::k_quants::BlockQ8K;
    use rand::{Rng, SeedableRng};

    /// Random weights and activations of `n` blocks, quantized by candle.
    fn random(n: usize, seed: u64) -> (Vec<BlockQ4K>, Vec<BlockQ8K>) {
        (
            blocks(&uniform(n, 0.05, seed)),
            blocks(&uniform(n, 3.0, seed + 1000)),
        )
    }

    /// Checks every row of `w` (rows of `blocks`) against candle's kernel.
    fn check(w: &[BlockQ4K], blocks: usize, xs: &[Vec<BlockQ8K>]) {
        super::super::tests::check::<Decoded>(w, blocks, xs);
    }

    #[test]
    fn equals_candles_kernel_bit_for_bit_on_random_blocks() {
        if !available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        for (n, seed) in [(1, 1), (6, 2), (35, 3)] {
            let w: Vec<BlockQ4K> = blocks(&uniform(6 * n, 0.05, seed));
            let xs: Vec<Vec<BlockQ8K>> = (0..6).map(|t| random(n, seed * 10 + t).1).collect();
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
        let (mut w, mut x) = random(4, 9);
        for (i, b) in as_raw_mut::<_, RawQ4K>(&mut w).iter_mut().enumerate() {
            b.scales = [0xff; 12];
            b.qs = [if i % 2 == 0 { 0xff } else { 0x0f }; QK_K / 2];
            b.d = half::f16::from_f32(rng.random_range(-2.0..2.0)).to_bits();
            b.dmin = half::f16::from_f32(-1.5).to_bits();
        }
        for (i, b) in as_raw_mut::<_, RawQ8K>(&mut x).iter_mut().enumerate() {
            b.qs = [if i % 2 == 0 { -128 } else { 127 }; QK_K];
            b.bsums = [if i % 2 == 0 { -2048 } else { 2032 }; 16];
            b.d = rng.random_range(-10.0..10.0);
        }
        // As one row of four blocks, and as four rows of one block (dotted together).
        let singles: Vec<Vec<BlockQ8K>> = x.chunks(1).map(|b| b.to_vec()).collect();
        check(&w, 1, &singles);
        check(&w, 4, &[x]);
    }
}
