//! Q4_K rows as two byte planes: each nibble times its sub-block's six-bit scale,
//! split `scale = 8 · (scale >> 3) + (scale & 7)` as the VNNI kernel unpacks it
//! ([`super::super::q4k`]), so that both products are bytes (≤ 15 · 7) and a lane's
//! sum is `8 · high + low`.

use super::super::q4k::Decoded;
use super::super::Unpacked;
use super::{Planes, RowBlock, LANES};
use candle_core::quantized::k_quants::BlockQ4K;

/// Q4_K weights for [`super::product`].
pub(super) struct Q4K;

impl Planes for Q4K {
    type Block = BlockQ4K;
    const SHIFT: i64 = 3;
    const SIGNED: bool = false;
    const MINS: bool = true;

    fn unpack(x: &BlockQ4K, r: usize, out: &mut RowBlock) {
        let mut d = Decoded::default();
        Decoded::decode(&Decoded::raw(std::slice::from_ref(x))[0], &mut d);
        // The VNNI layout holds chunk `c` (values 32c ..) at `[c / 2][32 · (c % 2) ..]`.
        for c in 0..8 {
            let (j, at) = (c / 2, 32 * (c % 2));
            for k in 0..LANES {
                let from = at + 4 * k;
                out.high[k][r][4 * c..4 * c + 4].copy_from_slice(&d.hi[j][from..from + 4]);
                out.low[k][r][4 * c..4 * c + 4].copy_from_slice(&d.lo[j][from..from + 4]);
            }
        }
        for p in 0..4 {
            let (a, b) = (d.mins[2 * p] as u16, d.mins[2 * p + 1] as u16);
            out.mins[p][r] = i32::from(a) | (i32::from(b) << 16);
        }
        out.d[r] = d.d;
        out.dmin[r] = d.dmin;
    }
}
