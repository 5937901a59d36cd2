//! candle's `BlockQ8K::from_float` (the activations' quantization before every K-quant
//! product, a scalar loop in candle) with AVX-512, bit for bit.
//!
//! Per block of 256: the first value of largest magnitude (`max`), `iscale = −128 /
//! max`, each value `round(iscale · x)` (half away from zero, as `f32::round`) capped
//! at 127, the sums of sixteen, `d = 1 / iscale`. Rounding half away from zero is
//! built from truncation: `x − trunc(x)` is exact, so comparing it with one half
//! decides exactly as `round` does. Blocks holding an infinity or a NaN go to candle's
//! own code, whose comparisons treat them in their own way.

use super::{cpu_has, RawQ8K, QK_K};
use candle_core::quantized::k_quants::{BlockQ8K, GgmlType};

/// Quantizes `xs` (`ys.len()` blocks of 256) as candle's `BlockQ8K::from_float` does.
/// Only call where [`super::available`] is true.
pub(crate) fn from_float(xs: &[f32], ys: &mut [BlockQ8K]) {
    assert!(cpu_has(), "vnni::q8k::from_float without AVX-512");
    assert_eq!(
        xs.len(),
        ys.len() * QK_K,
        "values and blocks differ in length"
    );
    for (x, y) in xs.chunks_exact(QK_K).zip(ys.chunks_exact_mut(1)) {
        if !quantized_checked(x.try_into().expect("a block"), raw_mut(&mut y[0])) {
            BlockQ8K::from_float(x, y);
        }
    }
}

/// A candle block as its layout.
#[allow(unsafe_code)]
fn raw_mut(b: &mut BlockQ8K) -> &mut RawQ8K {
    // SAFETY: `BlockQ8K` is `#[repr(C)]` with exactly `RawQ8K`'s fields (size and
    // alignment asserted in the parent module); every bit pattern is valid for both.
    unsafe { &mut *std::ptr::from_mut(b).cast::<RawQ8K>() }
}

/// [`quantized`] behind the feature check done in [`from_float`].
#[allow(unsafe_code)]
fn quantized_checked(x: &[f32; QK_K], y: &mut RawQ8K) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `from_float` asserted that the CPU has every feature `quantized`
        // enables.
        unsafe { quantized(x, y) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        unreachable!("vnni::q8k is x86-64 only ({}, {})", x.len(), y.d)
    }
}

/// Quantizes one block into `y`, or returns false (leaving `y` alone) if it holds a
/// value that is not finite.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw")]
fn quantized(x: &[f32; QK_K], y: &mut RawQ8K) -> bool {
    use std::arch::x86_64::*;
    // SAFETY: every load and store is of 16 values inside `x` or 16 bytes inside
    // `y.qs` (offsets 16c for c < 16); unaligned throughout.
    let load = |c: usize| unsafe { _mm512_loadu_ps(x[16 * c..].as_ptr()) };
    let mut amax = _mm512_setzero_ps();
    for c in 0..QK_K / 16 {
        let a = _mm512_abs_ps(load(c));
        if _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, _mm512_set1_ps(f32::INFINITY)) != 0xffff {
            return false;
        }
        amax = _mm512_max_ps(amax, a);
    }
    let amax = _mm512_reduce_max_ps(amax);
    if amax == 0.0 {
        // candle sets the scale and the values, and leaves the sums as they were.
        y.d = 0.0;
        y.qs.fill(0);
        return true;
    }
    let first = (0..QK_K / 16)
        .find_map(|c| {
            let a = _mm512_abs_ps(load(c));
            let hits = _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(a, _mm512_set1_ps(amax));
            (hits != 0).then(|| 16 * c + hits.trailing_zeros() as usize)
        })
        .expect("the largest magnitude is in the block");
    let iscale = -128f32 / x[first];
    let (half, one, cap) = (
        _mm512_set1_ps(0.5),
        _mm512_set1_ps(1.0),
        _mm512_set1_ps(127.0),
    );
    let sign = _mm512_set1_epi32(i32::MIN);
    for c in 0..QK_K / 16 {
        let v = _mm512_mul_ps(_mm512_set1_ps(iscale), load(c));
        let t = _mm512_roundscale_ps::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(v);
        let away = _mm512_cmp_ps_mask::<_CMP_GE_OQ>(_mm512_abs_ps(_mm512_sub_ps(v, t)), half);
        let step = _mm512_castsi512_ps(_mm512_or_si512(
            _mm512_castps_si512(one),
            _mm512_and_si512(_mm512_castps_si512(v), sign),
        ));
        let r = _mm512_min_ps(_mm512_mask_add_ps(t, away, t, step), cap);
        // Saturating, as `as i8` is (−∞ after an infinite `iscale` gives −128).
        let q = _mm512_cvtsepi32_epi8(_mm512_cvtps_epi32(r));
        // SAFETY: as above.
        unsafe { _mm_storeu_si128(y.qs[16 * c..].as_mut_ptr().cast(), q) };
        y.bsums[c] = _mm512_reduce_add_epi32(_mm512_cvtepi8_epi32(q)) as i16;
    }
    y.d = 1.0 / iscale;
    true
}

#[cfg(test)]
mod tests {
    use super::super::available;
    use super::super::tests::uniform;
    use super::*;

    /// The bytes of a block.
    #[allow(unsafe_code)]
    fn bytes(b: &BlockQ8K) -> Vec<u8> {
        // SAFETY: reads the block's own bytes (`#[repr(C)]`, no padding: 4 + 256 + 32).
        unsafe {
            std::slice::from_raw_parts(std::ptr::from_ref(b).cast::<u8>(), size_of::<BlockQ8K>())
        }
        .to_vec()
    }

    fn check(xs: &[f32]) {
        let n = xs.len() / QK_K;
        let (mut ours, mut theirs) = (vec![BlockQ8K::zeros(); n], vec![BlockQ8K::zeros(); n]);
        from_float(xs, &mut ours);
        BlockQ8K::from_float(xs, &mut theirs);
        for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
            assert_eq!(bytes(o), bytes(t), "block {i}");
        }
    }

    #[test]
    fn equals_candles_quantization_bit_for_bit() {
        if !available() {
            eprintln!("skipping: no AVX-512 here");
            return;
        }
        for (n, scale, seed) in [(1, 1.0, 1), (8, 3.0, 2), (6, 1e-3, 3), (4, 1e4, 4)] {
            check(&uniform(n, scale, seed));
        }
    }

    #[test]
    fn equals_candles_quantization_on_ties_zeros_and_repeated_extremes() {
        if !available() {
            eprintln!("skipping: no AVX-512 here");
            return;
        }
        // max = −128 makes iscale 1: every k + 0.5 is a tie, rounded away from zero.
        let mut ties: Vec<f32> = (0..QK_K).map(|i| i as f32 - 127.5).collect();
        ties[0] = -128.0;
        // The largest magnitude twice with both signs: the first one gives the sign.
        let mut both = uniform(1, 1.0, 5);
        (both[7], both[200]) = (2.0, -2.0);
        let mut zero = vec![0.0f32; QK_K];
        zero[3] = -0.0;
        // So small that `iscale` is infinite: zeros become NaN, capped at 127.
        let mut tiny = vec![0.0f32; QK_K];
        tiny[9] = f32::MIN_POSITIVE;
        tiny[10] = -1e-45;
        check(&[ties, both, zero, tiny].concat());
    }

    #[test]
    fn blocks_with_infinities_or_nans_are_candles_too() {
        if !available() {
            eprintln!("skipping: no AVX-512 here");
            return;
        }
        let mut xs = uniform(3, 1.0, 6);
        xs[5] = f32::INFINITY;
        xs[QK_K + 17] = f32::NAN;
        check(&xs);
    }
}
