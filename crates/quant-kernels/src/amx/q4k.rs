//! Q4_K rows as two byte planes: each nibble times its sub-block's six-bit scale,
//! split `scale = 8 · (scale >> 3) + (scale & 7)` as the VNNI kernel splits it
//! ([`super::super::q4k`]), so that both products are bytes (≤ 15 · 7) and a lane's
//! sum is `8 · high + low`.

use super::super::q4k::{scales_and_mins, RawQ4K};
use super::super::Unpacked;
use super::{Planes, RowBlock};
use candle_core::quantized::k_quants::BlockQ4K;

/// Q4_K weights for [`super::product`].
pub(super) struct Q4K;

/// `TIMES[s][n] = n · s`: a nibble times a three-bit part of a scale, by `pshufb`.
const TIMES: [[u8; 16]; 8] = {
    let mut t = [[0u8; 16]; 8];
    let mut s = 0;
    while s < 8 {
        let mut n = 0;
        while n < 16 {
            t[s][n] = (s * n) as u8;
            n += 1;
        }
        s += 1;
    }
    t
};

impl Planes for Q4K {
    type Block = BlockQ4K;
    const SHIFT: i64 = 3;
    const SIGNED: bool = false;
    const MINS: bool = true;

    #[allow(unsafe_code)]
    fn unpack(x: &BlockQ4K, r: usize, out: &mut RowBlock) {
        let x = &super::super::q4k::Decoded::raw(std::slice::from_ref(x))[0];
        let bytes = scales_and_mins(x);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: only reached through `amx::product`, which checked AVX-512 (and so
        // AVX2) first.
        unsafe {
            planes(x, &bytes, r, out)
        };
        for p in 0..4 {
            let (a, b) = (u16::from(bytes[8 + 2 * p]), u16::from(bytes[9 + 2 * p]));
            out.mins[p][r] = i32::from(a) | (i32::from(b) << 16);
        }
        out.d[r] = half::f16::from_bits(x.d).to_f32();
        out.dmin[r] = half::f16::from_bits(x.dmin).to_f32();
    }
}

/// Row `r`'s two planes of block `x` (its `scales`, then minimums): chunk `2j` is the low nibbles of bytes
/// `32j ..`, chunk `2j + 1` their high nibbles (candle's `q4l`, `q4h`), each times the
/// two parts of its scale, then transposed into lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn planes(x: &RawQ4K, scales: &[u8; 16], r: usize, out: &mut RowBlock) {
    use std::arch::x86_64::*;
    let m4 = _mm256_set1_epi8(0xf);
    let mut high = [_mm256_setzero_si256(); 8];
    let mut low = [_mm256_setzero_si256(); 8];
    for j in 0..4 {
        // SAFETY: 32 bytes of the 128 nibble bytes, and 16-byte rows of `TIMES`.
        unsafe {
            let q = _mm256_loadu_si256(x.qs[32 * j..].as_ptr().cast());
            let nibbles = [
                _mm256_and_si256(q, m4),
                _mm256_and_si256(_mm256_srli_epi16::<4>(q), m4),
            ];
            for (h, nib) in nibbles.into_iter().enumerate() {
                let (c, s) = (2 * j + h, usize::from(scales[2 * j + h]));
                let times = |part: usize| {
                    _mm256_broadcastsi128_si256(_mm_loadu_si128(TIMES[part].as_ptr().cast()))
                };
                high[c] = _mm256_shuffle_epi8(times(s >> 3), nib);
                low[c] = _mm256_shuffle_epi8(times(s & 7), nib);
            }
        }
    }
    super::store_lanes(high, r, &mut out.high);
    super::store_lanes(low, r, &mut out.low);
}
