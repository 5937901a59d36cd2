//! Q6_K rows as two byte planes: each `(q6 − 32) · scale` (−3968 ..= 4096), as the
//! VNNI kernel unpacks it ([`super::super::q6k`]), split `64 · high + low` with a
//! signed high byte (−62 ..= 64) and an unsigned low one (0 ..= 63).

use super::super::q6k::RawQ6K;
use super::super::Unpacked;
use super::{Planes, RowBlock};
use candle_core::quantized::k_quants::BlockQ6K;

/// Q6_K weights for [`super::product`].
pub(super) struct Q6K;

impl Planes for Q6K {
    type Block = BlockQ6K;
    const SHIFT: i64 = 6;
    const SIGNED: bool = true;
    const MINS: bool = false;

    #[allow(unsafe_code)]
    fn unpack(x: &BlockQ6K, r: usize, out: &mut RowBlock) {
        let x = &super::super::q6k::Decoded::raw(std::slice::from_ref(x))[0];
        #[cfg(target_arch = "x86_64")]
        // SAFETY: only reached through `amx::product`, which checked AVX-512 BW.
        unsafe {
            planes(x, r, out)
        };
        out.d[r] = half::f16::from_bits(x.d).to_f32();
    }
}

/// Row `r`'s two planes of block `x`, read as candle's kernel reads it: for half `j`
/// and chunk `4j + c`, the low (`c < 2`) or high nibble of `ql[64j + 32(c mod 2) ..]`,
/// bits `2c, 2c + 1` of `qh[32j ..]` above it, scale `8j + 2c` for the first sixteen
/// values and `8j + 2c + 1` for the rest; then transposed into lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx2")]
#[allow(unsafe_code)]
fn planes(x: &RawQ6K, r: usize, out: &mut RowBlock) {
    use std::arch::x86_64::*;
    let (m4, m2) = (_mm256_set1_epi8(0xf), _mm256_set1_epi8(3));
    let mut high = [_mm256_setzero_si256(); 8];
    let mut low = [_mm256_setzero_si256(); 8];
    for j in 0..2 {
        // SAFETY: 32-byte loads inside `ql` (128 bytes) and `qh` (64).
        let (q1, q2, qh) = unsafe {
            (
                _mm256_loadu_si256(x.ql[64 * j..].as_ptr().cast()),
                _mm256_loadu_si256(x.ql[64 * j + 32..].as_ptr().cast()),
                _mm256_loadu_si256(x.qh[32 * j..].as_ptr().cast()),
            )
        };
        let nibbles = [
            _mm256_and_si256(q1, m4),
            _mm256_and_si256(q2, m4),
            _mm256_and_si256(_mm256_srli_epi16::<4>(q1), m4),
            _mm256_and_si256(_mm256_srli_epi16::<4>(q2), m4),
        ];
        let bits = [
            qh,
            _mm256_srli_epi16::<2>(qh),
            _mm256_srli_epi16::<4>(qh),
            _mm256_srli_epi16::<6>(qh),
        ];
        for c in 0..4 {
            let top = _mm256_slli_epi16::<4>(_mm256_and_si256(bits[c], m2));
            let q6 = _mm512_cvtepu8_epi16(_mm256_or_si256(nibbles[c], top));
            let (s0, s1) = (x.scales[8 * j + 2 * c], x.scales[8 * j + 2 * c + 1]);
            let scale = _mm512_inserti64x4::<1>(
                _mm512_set1_epi16(i16::from(s0)),
                _mm256_set1_epi16(i16::from(s1)),
            );
            let w = _mm512_mullo_epi16(_mm512_sub_epi16(q6, _mm512_set1_epi16(32)), scale);
            high[4 * j + c] = _mm512_cvtepi16_epi8(_mm512_srai_epi16::<6>(w));
            low[4 * j + c] = _mm512_cvtepi16_epi8(_mm512_and_si512(w, _mm512_set1_epi16(63)));
        }
    }
    super::store_lanes(high, r, &mut out.high);
    super::store_lanes(low, r, &mut out.low);
}
