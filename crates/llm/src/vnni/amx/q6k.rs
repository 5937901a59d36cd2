//! Q6_K rows as two byte planes: each `(q6 − 32) · scale` (−3968 ..= 4096), as the
//! VNNI kernel unpacks it ([`super::super::q6k`]), split `64 · high + low` with a
//! signed high byte (−62 ..= 64) and an unsigned low one (0 ..= 63).

use super::super::q6k::Decoded;
use super::super::Unpacked;
use super::{Planes, RowBlock, LANES};
use candle_core::quantized::k_quants::BlockQ6K;

/// Q6_K weights for [`super::product`].
pub(super) struct Q6K;

impl Planes for Q6K {
    type Block = BlockQ6K;
    const SHIFT: i64 = 6;
    const SIGNED: bool = true;
    const MINS: bool = false;

    fn unpack(x: &BlockQ6K, r: usize, out: &mut RowBlock) {
        let mut d = Decoded::default();
        Decoded::decode(&Decoded::raw(std::slice::from_ref(x))[0], &mut d);
        // The VNNI layout holds chunk `c` (values 32c ..) at `w[c]`.
        for (c, chunk) in d.w.iter().enumerate() {
            for k in 0..LANES {
                for i in 0..4 {
                    let v = chunk[4 * k + i];
                    out.high[k][r][4 * c + i] = (v >> 6) as i8 as u8;
                    out.low[k][r][4 * c + i] = (v & 63) as u8;
                }
            }
        }
        out.d[r] = d.d;
    }
}
