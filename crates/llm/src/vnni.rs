//! candle's K-quant dot products with AVX-512 VNNI, bit for bit.
//!
//! candle's AVX2 kernels (`k_quants::avx::vec_dot_q4k_q8k`, `vec_dot_q6k_q8k`) unpack
//! a weight block's packed values and scales again for every token. The kernels here
//! unpack weight rows once for a tile of tokens and then dot four rows at a time with
//! each token, with `vpdpbusd` ([`q4k`]) or `vpdpwssd` ([`q6k`]); the activations are
//! quantized to Q8_K first by [`q8k`], candle's scalar quantization vectorized. Their integer lane sums
//! are exact and group the same products into the same eight lanes as candle's, and the
//! floating-point part — the block scales' products, one `fma` per block into the
//! lanes, the same horizontal sums — is candle's, operation for operation, so every
//! output equals candle's to the bit (tested on random and extreme blocks, and on the
//! whole model by `tiled_qwen2_matches_candle_bit_for_bit`).
//!
//! They are used where the CPU has AVX-512 VNNI and `COCOTAMP_KERNELS` is not `candle`
//! (`COCOTAMP_KERNELS=candle` runs candle's kernels, for comparisons: the bits are the
//! same either way).

pub(crate) mod q4k;
pub(crate) mod q6k;
pub(crate) mod q8k;

use candle_core::quantized::k_quants::BlockQ8K;

/// Values per block.
const QK_K: usize = 256;

/// candle's `BlockQ8K` (`#[repr(C)]`): scale, 256 signed bytes, sums of 16.
#[repr(C)]
struct RawQ8K {
    d: f32,
    qs: [i8; QK_K],
    bsums: [i16; QK_K / 16],
}

const _: () = assert!(
    std::mem::size_of::<RawQ8K>() == std::mem::size_of::<BlockQ8K>()
        && std::mem::align_of::<RawQ8K>() == std::mem::align_of::<BlockQ8K>()
);

/// Whether this CPU has the instructions the kernels need, and `COCOTAMP_KERNELS` does
/// not ask for candle's.
pub(crate) fn available() -> bool {
    static WANTED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WANTED.get_or_init(|| std::env::var("COCOTAMP_KERNELS").as_deref() != Ok("candle"))
        && cpu_has()
}

/// Whether this CPU has the instructions the kernels need.
fn cpu_has() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512vnni")
            && is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// candle's activation blocks as their layout.
#[allow(unsafe_code)]
fn raw_tokens(x: &[BlockQ8K]) -> &[RawQ8K] {
    // SAFETY: `BlockQ8K` is `#[repr(C)]` with exactly these fields (size and alignment
    // asserted above); every bit pattern is valid for the raw layout.
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast(), x.len()) }
}

/// The tokens' blocks as their layout, each checked to have `blocks` blocks.
fn tokens<'a>(blocks: usize, xs: &[&'a [BlockQ8K]]) -> Vec<&'a [RawQ8K]> {
    xs.iter()
        .map(|x| {
            assert_eq!(x.len(), blocks, "token and weight rows differ in length");
            raw_tokens(x)
        })
        .collect()
}

/// Weight rows dotted together with each token: a token's bytes are read once for
/// all of them, and their accumulators stay in registers.
const ROW_GROUP: usize = 4;

/// `out[r · stride + i] = dot(row r, ys[i])` for consecutive weight rows `w` of
/// `blocks` blocks each: rows unpacked by `decode` into `rows`, [`ROW_GROUP`] at a time
/// (`group`), the last few one by one (`one`).
#[allow(clippy::too_many_arguments)]
fn dot_rows_by_groups<W, D: Default + Clone>(
    (w, blocks): (&[W], usize),
    ys: &[&[RawQ8K]],
    (out, stride): (&mut [f32], usize),
    rows: &mut Vec<D>,
    decode: impl Fn(&W, &mut D),
    group: impl Fn([&[D]; ROW_GROUP], &[RawQ8K]) -> [f32; ROW_GROUP],
    one: impl Fn(&[D], &[RawQ8K]) -> f32,
) {
    rows.resize(ROW_GROUP * blocks, D::default());
    for (g, raw) in w.chunks(ROW_GROUP * blocks).enumerate() {
        for (x, d) in raw.iter().zip(rows.iter_mut()) {
            decode(x, d);
        }
        let out = &mut out[ROW_GROUP * g * stride..];
        if raw.len() == ROW_GROUP * blocks {
            let some: [&[D]; ROW_GROUP] =
                std::array::from_fn(|r| &rows[r * blocks..(r + 1) * blocks]);
            for (i, y) in ys.iter().enumerate() {
                for (r, v) in group(some, y).into_iter().enumerate() {
                    out[r * stride + i] = v;
                }
            }
        } else {
            for (r, row) in rows[..raw.len()].chunks_exact(blocks).enumerate() {
                for (i, y) in ys.iter().enumerate() {
                    out[r * stride + i] = one(row, y);
                }
            }
        }
    }
}

/// candle's `hsum_float_8`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn hsum_float_8(x: std::arch::x86_64::__m256) -> f32 {
    use std::arch::x86_64::*;
    let hi = _mm256_extractf128_ps::<1>(x);
    let s = _mm_add_ps(hi, _mm256_castps256_ps128(x));
    let s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    let s = _mm_add_ss(s, _mm_movehdup_ps(s));
    _mm_cvtss_f32(s)
}

#[cfg(test)]
mod tests {
    use candle_core::quantized::k_quants::GgmlType;
    use rand::{Rng, SeedableRng};

    /// `values` quantized by candle.
    pub(super) fn blocks<T: GgmlType>(values: &[f32]) -> Vec<T> {
        let mut b = vec![T::zeros(); values.len() / super::QK_K];
        T::from_float(values, &mut b);
        b
    }

    /// `n` blocks of uniform values in ±`scale`.
    pub(super) fn uniform(n: usize, scale: f32, seed: u64) -> Vec<f32> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n * super::QK_K)
            .map(|_| rng.random_range(-1.0..1.0f32) * scale)
            .collect()
    }

    /// Reinterprets candle blocks as their raw layout, to set fields directly.
    #[allow(unsafe_code)]
    pub(super) fn as_raw_mut<T, R>(b: &mut [T]) -> &mut [R] {
        assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<R>());
        // SAFETY: only called with a candle block type and its raw layout.
        unsafe { std::slice::from_raw_parts_mut(b.as_mut_ptr().cast(), b.len()) }
    }
}
