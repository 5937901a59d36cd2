//! candle's Q4_1 × Q8_1 dot product with AVX-512 VNNI, bit for bit.
//!
//! candle has only a scalar Q4_1 kernel (`vec_dot_unopt`): per block of 32 values the
//! exact integer sum of nibble × byte products, then
//! `sumf += sumi · x.d · y.d + x.m · y.s` in that order, block after block. Here each
//! weight row is unpacked once per product (32 nibbles as bytes, the scales as floats)
//! and the tokens are packed 16 at a time so that one `vpdpbusd` with a broadcast
//! four-value word of the row adds its products for 16 tokens at once; the integer
//! sums are exact whatever their grouping, and the floating-point part is candle's,
//! operation for operation, on 16 tokens per vector. The activations' quantization
//! to Q8_1 ([`quantize`], also scalar in candle) is vectorized the same way, bit for
//! bit.

use super::{as_layout, PREFETCH};
use candle_core::quantized::k_quants::{BlockQ4_1, BlockQ8_1, GgmlType};
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// Values per block.
const QK: usize = 32;
/// Tokens per vector.
const TOKENS: usize = 16;
/// Weight rows given to one parallel task.
const TILE_ROWS: usize = 16;
/// Rows dotted together, so that their sums are independent chains.
const ROW_GROUP: usize = 4;

/// candle's `BlockQ4_1` (`#[repr(C)]`): scale, minimum, 16 bytes of two nibbles
/// (value `j` in the low nibble of byte `j`, value `j + 16` in its high nibble).
#[repr(C)]
struct RawQ4_1 {
    d: u16,
    m: u16,
    qs: [u8; QK / 2],
}

/// candle's `BlockQ8_1` (`#[repr(C)]`): scale, `d ·` the sum of the values, 32 bytes.
#[repr(C)]
struct RawQ8_1 {
    d: u16,
    s: u16,
    qs: [i8; QK],
}

const _: () = assert!(
    size_of::<BlockQ8_1>() == size_of::<RawQ8_1>()
        && align_of::<BlockQ8_1>() == align_of::<RawQ8_1>()
);

/// One block of a weight row unpacked: word `i` holds values `4i .. 4i + 4`.
#[derive(Clone, Copy, Default)]
#[repr(C, align(64))]
struct RowBlock {
    q: [i32; QK / 4],
    d: f32,
    m: f32,
}

/// One block of [`TOKENS`] tokens packed: `lanes[i][4t ..]` holds bytes `4i .. 4i + 4`
/// of token `t`; each token's `d` and `s` as floats.
#[derive(Clone)]
#[repr(C, align(64))]
struct TokenBlock {
    lanes: [[i8; 4 * TOKENS]; QK / 4],
    d: [f32; TOKENS],
    s: [f32; TOKENS],
}

impl Default for TokenBlock {
    fn default() -> TokenBlock {
        TokenBlock {
            lanes: [[0; 4 * TOKENS]; QK / 4],
            d: [0.0; TOKENS],
            s: [0.0; TOKENS],
        }
    }
}

/// Where the product is written: `ptr[t · n + r]`.
#[derive(Clone, Copy)]
struct Out {
    ptr: *mut MaybeUninit<f32>,
    m: usize,
    n: usize,
}

// SAFETY: an `Out` is only a place to write; `product` gives each task its own rows
// of one `&mut` slice, which outlives the parallel loop.
#[allow(unsafe_code)]
unsafe impl Send for Out {}
#[allow(unsafe_code)]
unsafe impl Sync for Out {}

/// `dst[t · n + r] = vec_dot(row r of w, token t of quant)` for `n` weight rows of
/// `blocks` blocks and `m` tokens (every element written), equal to candle's
/// `vec_dot` to the bit. Only call where [`super::available`] is true.
#[allow(unsafe_code)]
pub(crate) fn product(
    w: &[BlockQ4_1],
    blocks: usize,
    quant: &[BlockQ8_1],
    dst: &mut [MaybeUninit<f32>],
) {
    assert!(super::cpu_has(), "a VNNI kernel without AVX-512 VNNI");
    assert!(blocks > 0 && w.len().is_multiple_of(blocks) && quant.len().is_multiple_of(blocks));
    let (m, n) = (quant.len() / blocks, w.len() / blocks);
    assert_eq!(dst.len(), n * m, "output size");
    // SAFETY: `RawQ4_1` and `RawQ8_1` are candle's `#[repr(C)]` blocks' fields in
    // order, plain integers.
    let (w, quant): (&[RawQ4_1], &[RawQ8_1]) = unsafe { (as_layout(w), as_layout(quant)) };
    let tokens = pack_tokens(quant, blocks, m);
    let out = Out {
        ptr: dst.as_mut_ptr(),
        m,
        n,
    };
    w.par_chunks(TILE_ROWS * blocks)
        .enumerate()
        .for_each(|(tile, rows)| {
            let unpacked = unpack_rows(rows);
            // SAFETY: `cpu_has` was checked; the tile's rows `tile · TILE_ROWS ..` of
            // `dst` are written by this task alone.
            unsafe { row_tile(&unpacked, blocks, &tokens, tile * TILE_ROWS, out) };
        });
}

/// The tokens' blocks in groups of [`TOKENS`] (the last padded with zeros):
/// `[group · blocks + b]`.
fn pack_tokens(quant: &[RawQ8_1], blocks: usize, m: usize) -> Vec<TokenBlock> {
    let mut packed = vec![TokenBlock::default(); m.div_ceil(TOKENS) * blocks];
    for (t, token) in quant.chunks_exact(blocks).enumerate() {
        let (g, k) = (t / TOKENS, t % TOKENS);
        for (y, out) in token.iter().zip(&mut packed[g * blocks..]) {
            for (i, lane) in out.lanes.iter_mut().enumerate() {
                lane[4 * k..4 * k + 4].copy_from_slice(&y.qs[4 * i..4 * i + 4]);
            }
            out.d[k] = half::f16::from_bits(y.d).to_f32();
            out.s[k] = half::f16::from_bits(y.s).to_f32();
        }
    }
    packed
}

/// The rows' blocks unpacked, in the same order.
fn unpack_rows(rows: &[RawQ4_1]) -> Vec<RowBlock> {
    let mut out = Vec::with_capacity(rows.len());
    for (i, x) in rows.iter().enumerate() {
        super::prefetch(rows, i + PREFETCH);
        let mut values = [0u8; QK];
        for (j, &b) in x.qs.iter().enumerate() {
            values[j] = b & 0x0f;
            values[j + QK / 2] = b >> 4;
        }
        out.push(RowBlock {
            q: std::array::from_fn(|i| {
                i32::from_le_bytes(values[4 * i..4 * i + 4].try_into().expect("4 bytes"))
            }),
            d: half::f16::from_bits(x.d).to_f32(),
            m: half::f16::from_bits(x.m).to_f32(),
        });
    }
    out
}

/// Every token's products with the unpacked rows `rows` (of `blocks` blocks), rows
/// `first ..` of `out`.
///
/// # Safety
/// The CPU must have AVX-512 F, BW and VNNI; rows `first .. first + rows.len() /
/// blocks` of `out` must be written by no one else meanwhile.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
unsafe fn row_tile(
    rows: &[RowBlock],
    blocks: usize,
    tokens: &[TokenBlock],
    first: usize,
    out: Out,
) {
    let count = rows.len() / blocks;
    let row = |r: usize| &rows[r * blocks..(r + 1) * blocks];
    for (g, ys) in tokens.chunks_exact(blocks).enumerate() {
        let mut sums = [[0f32; TOKENS]; TILE_ROWS];
        let mut r = 0;
        while r + ROW_GROUP <= count {
            let dots = dots::<ROW_GROUP>(std::array::from_fn(|j| row(r + j)), ys);
            sums[r..r + ROW_GROUP].copy_from_slice(&dots);
            r += ROW_GROUP;
        }
        for (r, s) in sums.iter_mut().enumerate().take(count).skip(r) {
            *s = dots::<1>([row(r)], ys)[0];
        }
        for t in 0..TOKENS.min(out.m - g * TOKENS) {
            let at = (g * TOKENS + t) * out.n + first;
            for (r, s) in sums[..count].iter().enumerate() {
                // SAFETY: token `g · TOKENS + t < m`, row `first + r < n` of this
                // task's rows (the caller's promise).
                unsafe { out.ptr.add(at + r).write(MaybeUninit::new(s[t])) };
            }
        }
    }
}

/// Without x86-64 there is no AVX-512: [`product`] refuses to run first.
#[cfg(not(target_arch = "x86_64"))]
#[allow(unsafe_code)]
unsafe fn row_tile(_: &[RowBlock], _: usize, _: &[TokenBlock], _: usize, _: Out) {
    unreachable!("no AVX-512 here")
}

/// candle's dot products of `R` rows with the 16 tokens of `ys`, per row a vector
/// over the tokens.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
fn dots<const R: usize>(rows: [&[RowBlock]; R], ys: &[TokenBlock]) -> [[f32; TOKENS]; R] {
    use std::arch::x86_64::*;
    let mut acc = [_mm512_setzero_ps(); R];
    for (b, y) in ys.iter().enumerate() {
        // SAFETY: aligned loads of whole 64-byte rows of a `repr(align(64))` struct.
        let (lanes, yd, ys) = unsafe {
            (
                std::array::from_fn::<_, { QK / 4 }, _>(|i| {
                    _mm512_load_si512(y.lanes[i].as_ptr().cast())
                }),
                _mm512_load_ps(y.d.as_ptr()),
                _mm512_load_ps(y.s.as_ptr()),
            )
        };
        for (a, row) in acc.iter_mut().zip(rows) {
            let x = &row[b];
            // Two chains of four, added: the integer sum is exact either way.
            let (mut s0, mut s1) = (_mm512_setzero_si512(), _mm512_setzero_si512());
            for i in 0..QK / 8 {
                s0 = _mm512_dpbusd_epi32(s0, _mm512_set1_epi32(x.q[i]), lanes[i]);
                let k = i + QK / 8;
                s1 = _mm512_dpbusd_epi32(s1, _mm512_set1_epi32(x.q[k]), lanes[k]);
            }
            let sumi = _mm512_cvtepi32_ps(_mm512_add_epi32(s0, s1));
            let t1 = _mm512_mul_ps(_mm512_mul_ps(sumi, _mm512_set1_ps(x.d)), yd);
            let t2 = _mm512_mul_ps(_mm512_set1_ps(x.m), ys);
            *a = _mm512_add_ps(*a, _mm512_add_ps(t1, t2));
        }
    }
    acc.map(|a| {
        let mut v = [0f32; TOKENS];
        // SAFETY: a 64-byte store into 16 floats.
        unsafe { _mm512_storeu_ps(v.as_mut_ptr(), a) };
        v
    })
}

/// Quantizes `xs` (`ys.len()` blocks of 32) as candle's `BlockQ8_1::from_float`
/// does: per block the largest magnitude `amax`, `d = amax / 127`, each value
/// `round(x / d)` (half away from zero, by truncation as in [`super::q8k`]) as a byte,
/// and `s = f16(sum) · f16(d)`. Blocks holding a value that is not finite, or so small
/// that `1 / d` is not, go to candle's own code. Only call where
/// [`super::available`] is true.
#[allow(unsafe_code)]
pub(crate) fn quantize(xs: &[f32], ys: &mut [BlockQ8_1]) {
    assert!(super::cpu_has(), "vnni::q4_1::quantize without AVX-512");
    assert_eq!(
        xs.len(),
        ys.len() * QK,
        "values and blocks differ in length"
    );
    for (x, y) in xs.chunks_exact(QK).zip(ys.chunks_exact_mut(1)) {
        // SAFETY: `RawQ8_1` is the layout of candle's `#[repr(C)]` block (its size and
        // alignment asserted at the top of this module), plain integers; `cpu_has` was checked.
        let done = unsafe {
            let raw: &mut RawQ8_1 = &mut *std::ptr::from_mut(&mut y[0]).cast::<RawQ8_1>();
            quantized(x.try_into().expect("a block"), raw)
        };
        if !done {
            BlockQ8_1::from_float(x, y);
        }
    }
}

/// One block of [`quantize`], or false (leaving `y` alone) where candle's code must
/// decide.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw")]
fn quantized(x: &[f32; QK], y: &mut RawQ8_1) -> bool {
    use std::arch::x86_64::*;
    // SAFETY: loads of 16 values at offsets 0 and 16 of `x`.
    let v = unsafe {
        [
            _mm512_loadu_ps(x.as_ptr()),
            _mm512_loadu_ps(x[16..].as_ptr()),
        ]
    };
    let a = v.map(|v| _mm512_abs_ps(v));
    let finite = |a| _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, _mm512_set1_ps(f32::INFINITY));
    if finite(a[0]) & finite(a[1]) != 0xffff {
        return false;
    }
    let amax = _mm512_reduce_max_ps(_mm512_max_ps(a[0], a[1]));
    let d = amax / 127.0;
    let id = if d != 0.0 { 1.0 / d } else { 0.0 };
    if !id.is_finite() {
        return false;
    }
    let (half, one) = (_mm512_set1_ps(0.5), _mm512_set1_ps(1.0));
    let sign = _mm512_set1_epi32(i32::MIN);
    let mut sum = 0;
    for (c, v) in v.into_iter().enumerate() {
        let v = _mm512_mul_ps(v, _mm512_set1_ps(id));
        let t = _mm512_roundscale_ps::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(v);
        let away = _mm512_cmp_ps_mask::<_CMP_GE_OQ>(_mm512_abs_ps(_mm512_sub_ps(v, t)), half);
        let step = _mm512_castsi512_ps(_mm512_or_si512(
            _mm512_castps_si512(one),
            _mm512_and_si512(_mm512_castps_si512(v), sign),
        ));
        let q = _mm512_cvtsepi32_epi8(_mm512_cvtps_epi32(_mm512_mask_add_ps(t, away, t, step)));
        // SAFETY: 16 bytes at offset 16c of the 32 of `y.qs`.
        unsafe { _mm_storeu_si128(y.qs[16 * c..].as_mut_ptr().cast(), q) };
        sum += _mm512_reduce_add_epi32(_mm512_cvtepi8_epi32(q));
    }
    let d = half::f16::from_f32(d);
    y.d = d.to_bits();
    y.s = (half::f16::from_f32(sum as f32) * d).to_bits();
    true
}

/// Without x86-64 there is no AVX-512: [`quantize`] refuses to run first.
#[cfg(not(target_arch = "x86_64"))]
fn quantized(_: &[f32; QK], _: &mut RawQ8_1) -> bool {
    unreachable!("no AVX-512 here")
}

#[cfg(test)]
mod tests {
    use super::super::tests::{as_raw_mut, check_product};
    use super::*;
    use candle_core::quantized::k_quants::GgmlType;
    use rand::{Rng, SeedableRng};

    /// `n` values in ±`scale`, quantized by candle.
    fn blocks<T: GgmlType>(n: usize, scale: f32, seed: u64) -> Vec<T> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let v: Vec<f32> = (0..n * QK)
            .map(|_| rng.random_range(-1.0..1.0f32) * scale)
            .collect();
        let mut b = vec![T::zeros(); n];
        T::from_float(&v, &mut b);
        b
    }

    /// Checks [`quantize`] against candle's quantization, byte for byte.
    fn check_quantize(xs: &[f32]) {
        let n = xs.len() / QK;
        let (mut ours, mut theirs) = (vec![BlockQ8_1::zeros(); n], vec![BlockQ8_1::zeros(); n]);
        quantize(xs, &mut ours);
        BlockQ8_1::from_float(xs, &mut theirs);
        let bytes = |b: &BlockQ8_1| {
            // SAFETY: reads the block's own 36 bytes (`#[repr(C)]`, no padding).
            #[allow(unsafe_code)]
            unsafe {
                std::ptr::from_ref(b).cast::<[u8; 36]>().read()
            }
        };
        for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
            assert_eq!(bytes(o), bytes(t), "block {i}");
        }
    }

    #[test]
    fn quantizes_as_candle_does_bit_for_bit() {
        if !super::super::available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut random = |n: usize, scale: f32| -> Vec<f32> {
            (0..n * QK)
                .map(|_| rng.random_range(-1.0..1.0f32) * scale)
                .collect()
        };
        // amax = 127 makes d = 1: every k + 0.5 is a tie, rounded away from zero.
        let mut ties: Vec<f32> = (0..QK).map(|i| i as f32 * 7.0 - 108.5).collect();
        ties[0] = -127.0;
        let zeros = vec![0.0f32; QK];
        let mut signed_zero = vec![0.0f32; QK];
        signed_zero[3] = -0.0;
        // So small that 1 / d is infinite; then an infinity and a NaN.
        let mut tiny = vec![0.0f32; QK];
        tiny[9] = 1e-40;
        let mut odd = random(2, 1.0);
        (odd[5], odd[QK + 17]) = (f32::INFINITY, f32::NAN);
        let xs = [
            random(8, 1.0),
            random(4, 1e-3),
            random(4, 3e4),
            ties,
            zeros,
            signed_zero,
            tiny,
            odd,
        ];
        check_quantize(&xs.concat());
    }

    #[test]
    fn equals_candles_kernel_bit_for_bit_on_random_blocks() {
        if !super::super::available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        // Whole and partial tiles and row groups; one token, partial and whole
        // groups of tokens; few blocks and many.
        for (rows, m, n, seed) in [
            (16, 16, 2, 1),
            (33, 40, 18, 2),
            (7, 1, 4, 3),
            (20, 17, 48, 4),
            (3, 5, 2, 5),
        ] {
            let w = blocks::<BlockQ4_1>(rows * n, 0.05, seed);
            let x = blocks::<BlockQ8_1>(m * n, 3.0, seed + 100);
            check_product(&w, n, &x, product);
        }
    }

    #[test]
    fn equals_candles_kernel_at_the_extremes_of_every_field() {
        if !super::super::available() {
            eprintln!("skipping: no AVX-512 VNNI here");
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut w = blocks::<BlockQ4_1>(24, 0.05, 8);
        for (i, b) in as_raw_mut::<_, RawQ4_1>(&mut w).iter_mut().enumerate() {
            b.qs = [[0xff, 0x0f, 0xf0, 0x00][i % 4]; QK / 2];
            b.d = half::f16::from_f32(rng.random_range(-2.0..2.0)).to_bits();
            b.m = half::f16::from_f32([-65504.0, 65504.0, -1.5, 0.0][i % 4]).to_bits();
        }
        let mut x = blocks::<BlockQ8_1>(18, 3.0, 9);
        for (i, b) in as_raw_mut::<_, RawQ8_1>(&mut x).iter_mut().enumerate() {
            b.qs = [if i % 2 == 0 { -128 } else { 127 }; QK];
            b.d = half::f16::from_f32(rng.random_range(-10.0..10.0)).to_bits();
            b.s = half::f16::from_f32(rng.random_range(-100.0..100.0)).to_bits();
        }
        // 12 rows of two blocks × 9 tokens, and 24 rows of one block × 18 tokens.
        check_product(&w, 2, &x, product);
        check_product(&w, 1, &x, product);
    }
}
