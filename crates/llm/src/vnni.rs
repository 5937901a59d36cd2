//! candle's K-quant dot products with AVX-512 VNNI, bit for bit.
//!
//! candle's AVX2 kernels (`k_quants::avx::vec_dot_q4k_q8k`, `vec_dot_q6k_q8k`) unpack
//! a weight block's packed values and scales again for every token. The kernels here
//! unpack a weight row once for a tile of tokens and then dot it with four tokens at a
//! time, with `vpdpbusd` ([`q4k`]) or `vpdpwssd` ([`q6k`]). Their integer lane sums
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

/// `out[i] = dot(xs[i])` for tokens of `blocks` blocks each, four at a time where
/// there are four left (`dot4`), else one (`dot1`).
fn by_fours<'a>(
    blocks: usize,
    xs: &[&'a [BlockQ8K]],
    out: &mut [f32],
    dot4: impl Fn([&'a [RawQ8K]; 4]) -> [f32; 4],
    dot1: impl Fn([&'a [RawQ8K]; 1]) -> [f32; 1],
) {
    let token = |x: &'a [BlockQ8K]| -> &'a [RawQ8K] {
        assert_eq!(x.len(), blocks, "token and weight rows differ in length");
        raw_tokens(x)
    };
    let mut i = 0;
    while i < xs.len() {
        if xs.len() - i >= 4 {
            let four: [&[RawQ8K]; 4] = std::array::from_fn(|k| token(xs[i + k]));
            out[i..i + 4].copy_from_slice(&dot4(four));
            i += 4;
        } else {
            out[i] = dot1([token(xs[i])])[0];
            i += 1;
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
