//! candle's quantized dot products with AVX-512 VNNI and AMX, bit for bit.
//!
//! candle's AVX2 kernels (`k_quants::avx::vec_dot_q4k_q8k`, `vec_dot_q6k_q8k`) unpack
//! a weight block's packed values and scales again for every token. The kernels here
//! unpack weight rows once for a tile of tokens and then dot four rows at a time with
//! each token, with `vpdpbusd` (`q4k`) or `vpdpwssd` (`q6k`); the activations are
//! quantized to Q8_K first by `q8k`, candle's scalar quantization vectorized. Their
//! integer lane sums are exact and group the same products into the same eight lanes
//! as candle's, and the
//! floating-point part — the block scales' products, one `fma` per block into the
//! lanes, the same horizontal sums — is candle's, operation for operation, so every
//! output equals candle's to the bit (tested on random and extreme blocks here, and on
//! the whole model by `llm`'s `tiled_qwen2_matches_candle_bit_for_bit`).
//!
//! They are used where the CPU has AVX-512 VNNI and `COCOTAMP_KERNELS` is not `candle`
//! (`COCOTAMP_KERNELS=candle` runs candle's kernels, for comparisons: the bits are the
//! same either way). Where the CPU also has AMX-INT8, `amx` computes the same lane
//! sums on tiles instead, 16 rows × 16 tokens at a time (`COCOTAMP_KERNELS=vnni` keeps
//! to the kernels here).
//!
//! This crate holds all of the workspace's `unsafe` code (intrinsics, AMX tiles,
//! candle's blocks read as their layouts). Its interface is safe: the functions below
//! check the CPU and every shape (block counts, output sizes) and panic on a mismatch
//! rather than read or write out of bounds, so `llm` itself forbids `unsafe`.

use candle_core::quantized::k_quants::{
    BlockQ2K, BlockQ3K, BlockQ4K, BlockQ4_0, BlockQ4_1, BlockQ5K, BlockQ5_0, BlockQ5_1, BlockQ6K,
    BlockQ8K, BlockQ8_0, BlockQ8_1, GgmlType,
};

mod amx;
mod q4_1;
mod q4k;
mod q6k;
mod q8k;

/// A row kernel: consecutive weight rows (of `blocks` blocks each) times the quantized
/// activations of several tokens, row `r`'s products going to `out[r · stride ..]`.
pub type RowKernel<T> = fn(&[T], usize, &[&[<T as GgmlType>::VecDotType]], &mut [f32], usize);

/// Whether the VNNI kernels can run here: the CPU has AVX-512 VNNI and
/// `COCOTAMP_KERNELS` does not ask for candle's.
pub fn vnni_available() -> bool {
    available()
}

/// Whether the AMX whole-product kernels can run here (AMX-INT8, the tile data granted
/// by Linux, and `COCOTAMP_KERNELS` unset, `amx` or `auto`).
pub fn amx_available() -> bool {
    amx::available()
}

/// Quantizes one token's activations to Q8_K, as candle's `BlockQ8K::from_float`, bit
/// for bit (vectorized where [`vnni_available`]).
pub fn q8k_quantize(xs: &[f32], ys: &mut [BlockQ8K]) {
    q8k::from_float(xs, ys);
}

/// Quantizes one token's activations to Q8_1 for [`q4_1_product`], as candle does.
pub fn q8_1_quantize(xs: &[f32], ys: &mut [BlockQ8_1]) {
    q4_1::quantize(xs, ys);
}

/// `out[r · stride + i]` = row `r` of the Q4_K weights `w` dotted with token `xs[i]`,
/// each row unpacked once for all the tokens. Panics where [`vnni_available`] is false
/// or the shapes disagree.
pub fn q4k_rows(w: &[BlockQ4K], blocks: usize, xs: &[&[BlockQ8K]], out: &mut [f32], stride: usize) {
    dot_rows::<Q4K>(w, blocks, xs, out, stride);
}

/// As [`q4k_rows`], straight from the packed blocks (for one or a few tokens).
pub fn q4k_packed_rows(
    w: &[BlockQ4K],
    blocks: usize,
    xs: &[&[BlockQ8K]],
    out: &mut [f32],
    stride: usize,
) {
    packed_rows::<Q4K>(w, blocks, xs, out, stride);
}

/// As [`q4k_rows`], for Q6_K weights.
pub fn q6k_rows(w: &[BlockQ6K], blocks: usize, xs: &[&[BlockQ8K]], out: &mut [f32], stride: usize) {
    dot_rows::<Q6K>(w, blocks, xs, out, stride);
}

/// As [`q4k_packed_rows`], for Q6_K weights.
pub fn q6k_packed_rows(
    w: &[BlockQ6K],
    blocks: usize,
    xs: &[&[BlockQ8K]],
    out: &mut [f32],
    stride: usize,
) {
    packed_rows::<Q6K>(w, blocks, xs, out, stride);
}

/// The row-major product (`[t · n + r]`) of the `n` Q4_K weight rows of `w` (`blocks`
/// blocks each) and every token of `quant`, on AMX tiles. Panics where
/// [`amx_available`] is false or the shapes disagree.
pub fn q4k_amx_product(w: &[BlockQ4K], blocks: usize, quant: &[BlockQ8K]) -> Vec<f32> {
    whole(w, blocks, quant, amx::q4k_product)
}

/// As [`q4k_amx_product`], for Q6_K weights.
pub fn q6k_amx_product(w: &[BlockQ6K], blocks: usize, quant: &[BlockQ8K]) -> Vec<f32> {
    whole(w, blocks, quant, amx::q6k_product)
}

/// As [`q4k_amx_product`], for Q4_1 weights and Q8_1 activations, with VNNI. Panics
/// where [`vnni_available`] is false or the shapes disagree.
pub fn q4_1_product(w: &[BlockQ4_1], blocks: usize, quant: &[BlockQ8_1]) -> Vec<f32> {
    whole(w, blocks, quant, q4_1::product)
}

/// A whole-product kernel: weights, blocks per row, tokens, and the row-major output,
/// every element of which it writes.
type WholeKernel<T, Y> = fn(&[T], usize, &[Y], &mut [std::mem::MaybeUninit<f32>]);

/// A product of this crate's whole-product kernels, each of which checks its shapes and
/// writes every element of its output.
#[allow(unsafe_code)]
fn whole<T, Y>(w: &[T], blocks: usize, quant: &[Y], product: WholeKernel<T, Y>) -> Vec<f32> {
    assert!(
        blocks > 0 && w.len().is_multiple_of(blocks) && quant.len().is_multiple_of(blocks),
        "weights and tokens are not whole rows of {blocks} blocks"
    );
    let len = quant.len() / blocks * (w.len() / blocks);
    let mut dst: Vec<f32> = Vec::with_capacity(len);
    product(w, blocks, quant, &mut dst.spare_capacity_mut()[..len]);
    // SAFETY: `product` is one of this crate's whole-product kernels, which write every
    // element of an output of this size (or panic first).
    unsafe { dst.set_len(len) };
    dst
}

/// candle's block types, whose every bit pattern is a valid block (plain integers and
/// half floats, `#[repr(C)]`): the only types [`blocks_of`] reads.
pub trait PlainBlock: GgmlType + sealed::Sealed {}

mod sealed {
    /// Only this crate names candle's block types as plain.
    pub trait Sealed {}
}

macro_rules! plain_blocks {
    ($($t:ty),*) => {$(
        impl sealed::Sealed for $t {}
        impl PlainBlock for $t {}
    )*};
}

plain_blocks!(
    BlockQ2K, BlockQ3K, BlockQ4K, BlockQ4_0, BlockQ4_1, BlockQ5K, BlockQ5_0, BlockQ5_1, BlockQ6K,
    BlockQ8K, BlockQ8_0
);

/// `bytes` as `count` blocks of `T`, if they are exactly that many and aligned for
/// `T` (a GGUF weight's storage as candle holds it).
#[allow(unsafe_code)]
pub fn blocks_of<T: PlainBlock>(bytes: &[u8], count: usize) -> Option<&[T]> {
    let ptr = bytes.as_ptr();
    let fits = count.checked_mul(std::mem::size_of::<T>()) == Some(bytes.len())
        && (ptr as usize).is_multiple_of(std::mem::align_of::<T>());
    // SAFETY: the bytes are exactly `count` blocks long and aligned for `T`, and every
    // bit pattern is a valid `T` (`PlainBlock`, sealed to candle's block types).
    fits.then(|| unsafe { std::slice::from_raw_parts(ptr.cast::<T>(), count) })
}

/// Values per block.
const QK_K: usize = 256;

/// candle's `BlockQ8K` (`#[repr(C)]`): scale, 256 signed bytes, sums of 16.
#[repr(C)]
pub(crate) struct RawQ8K {
    d: f32,
    qs: [i8; QK_K],
    bsums: [i16; QK_K / 16],
}

/// The kernels `COCOTAMP_KERNELS` asks for.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Kernels {
    /// The fastest this CPU has (unset, `amx` or `auto`).
    Fastest,
    /// These, not AMX (`vnni`).
    Vnni,
    /// candle's own (`candle`).
    Candle,
}

/// What `COCOTAMP_KERNELS` asks for, read once; any other value is reported on
/// standard error and the fastest kernels are used (the bits are the same).
pub(crate) fn wanted() -> Kernels {
    static WANTED: std::sync::OnceLock<Kernels> = std::sync::OnceLock::new();
    *WANTED.get_or_init(|| {
        let value = std::env::var("COCOTAMP_KERNELS").unwrap_or_default();
        parse_kernels(&value).unwrap_or_else(|| {
            eprintln!(
                "warning: COCOTAMP_KERNELS={value:?} is none of `amx`, `vnni`, `candle`; \
                 using the fastest kernels this CPU has"
            );
            Kernels::Fastest
        })
    })
}

/// A `COCOTAMP_KERNELS` value, if it is one.
fn parse_kernels(value: &str) -> Option<Kernels> {
    match value {
        "" | "amx" | "auto" => Some(Kernels::Fastest),
        "vnni" => Some(Kernels::Vnni),
        "candle" => Some(Kernels::Candle),
        _ => None,
    }
}

/// Whether this CPU has the instructions the kernels need, and `COCOTAMP_KERNELS` does
/// not ask for candle's.
pub(crate) fn available() -> bool {
    wanted() != Kernels::Candle && cpu_has()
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

/// candle's blocks `x` as `R`, their layout (sizes and alignments checked here).
///
/// # Safety
/// `R` must be `#[repr(C)]` with exactly the fields of `T` (itself `#[repr(C)]`) in the
/// same order, each valid for every bit pattern.
#[allow(unsafe_code)]
unsafe fn as_layout<T, R>(x: &[T]) -> &[R] {
    const {
        assert!(
            std::mem::size_of::<T>() == std::mem::size_of::<R>()
                && std::mem::align_of::<T>() == std::mem::align_of::<R>()
        )
    };
    // SAFETY: the caller's promise, and the sizes and alignments agree.
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast(), x.len()) }
}

/// candle's activation blocks as their layout.
#[allow(unsafe_code)]
fn raw_tokens(x: &[BlockQ8K]) -> &[RawQ8K] {
    // SAFETY: `BlockQ8K` is `#[repr(C)]` with exactly `RawQ8K`'s fields.
    unsafe { as_layout(x) }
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

/// A weight type's blocks unpacked for a VNNI kernel.
///
/// # Safety
/// `Raw` must be the layout of `Block`, as [`as_layout`] requires.
#[allow(unsafe_code)]
pub(crate) unsafe trait Unpacked: Default + Clone {
    /// candle's block.
    type Block;
    /// Its layout.
    type Raw;
    /// candle's blocks as their layout.
    fn raw(w: &[Self::Block]) -> &[Self::Raw] {
        // SAFETY: the trait's promise.
        unsafe { as_layout(w) }
    }
    /// Unpacks one block.
    fn decode(x: &Self::Raw, out: &mut Self);
    /// Runs `f` on this thread's buffer of unpacked rows.
    fn with_rows<T>(f: impl FnOnce(&mut Vec<Self>) -> T) -> T;
    /// The dot products of `R` unpacked rows with one token's blocks; only called once
    /// [`cpu_has`] was checked.
    fn dot<const R: usize>(rows: [&[Self]; R], y: &[RawQ8K]) -> [f32; R];
    /// One packed row's dot product with one token's blocks, without unpacking: `row`
    /// starts with the row's blocks (as many as `y`'s), the rest is prefetched; only
    /// called once [`cpu_has`] was checked.
    fn packed_dot(row: &[Self::Raw], y: &[RawQ8K]) -> f32;
}

/// `out[r · stride + i] = vec_dot(row r, xs[i])` for the consecutive weight rows `w` of
/// `blocks` blocks each and the quantized activations of several tokens, equal to
/// candle's `vec_dot` to the bit: rows unpacked [`ROW_GROUP`] at a time and dotted
/// together with each token, the last few one by one. Only call where [`available`]
/// is true.
pub(crate) fn dot_rows<D: Unpacked>(
    w: &[D::Block],
    blocks: usize,
    xs: &[&[BlockQ8K]],
    out: &mut [f32],
    stride: usize,
) {
    assert!(cpu_has(), "a VNNI kernel without AVX-512 VNNI");
    let ys = tokens(blocks, xs);
    D::with_rows(|rows| {
        rows.resize(ROW_GROUP * blocks, D::default());
        for (g, raw) in D::raw(w).chunks(ROW_GROUP * blocks).enumerate() {
            for (x, d) in raw.iter().zip(rows.iter_mut()) {
                D::decode(x, d);
            }
            let out = &mut out[ROW_GROUP * g * stride..];
            if raw.len() == ROW_GROUP * blocks {
                let some: [&[D]; ROW_GROUP] =
                    std::array::from_fn(|r| &rows[r * blocks..(r + 1) * blocks]);
                for (i, y) in ys.iter().enumerate() {
                    for (r, v) in D::dot(some, y).into_iter().enumerate() {
                        out[r * stride + i] = v;
                    }
                }
            } else {
                for (r, row) in rows[..raw.len()].chunks_exact(blocks).enumerate() {
                    for (i, y) in ys.iter().enumerate() {
                        out[r * stride + i] = D::dot([row], y)[0];
                    }
                }
            }
        }
    });
}

/// `out[r · stride + i] = vec_dot(row r, xs[i])` as [`dot_rows`], straight from the
/// packed blocks: for the few tokens (generation's one) for which unpacking a row does
/// not pay. Only call where [`available`] is true.
pub(crate) fn packed_rows<D: Unpacked>(
    w: &[D::Block],
    blocks: usize,
    xs: &[&[BlockQ8K]],
    out: &mut [f32],
    stride: usize,
) {
    assert!(cpu_has(), "a VNNI kernel without AVX-512 VNNI");
    let ys = tokens(blocks, xs);
    let raw = D::raw(w);
    for r in 0..raw.len() / blocks {
        for (i, y) in ys.iter().enumerate() {
            out[r * stride + i] = D::packed_dot(&raw[r * blocks..], y);
        }
    }
}

/// Q4_K blocks unpacked for the kernels (`q4k`): `dot_rows::<Q4K>` and
/// `packed_rows::<Q4K>` are its row kernels.
pub(crate) type Q4K = q4k::Decoded;

/// Q6_K blocks unpacked for the kernels (`q6k`), likewise.
pub(crate) type Q6K = q6k::Decoded;

/// Blocks ahead of the one being read whose bytes are asked for early: the weights
/// stream from memory once per product, and waiting for them was a fifth of the AMX
/// kernels' unpacking and a third of a generated token's time.
pub(crate) const PREFETCH: usize = 8;

/// Asks for block `i` of `blocks` (if there is one) to be brought into the cache.
#[allow(unsafe_code)]
pub(crate) fn prefetch<T>(blocks: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = blocks.get(i) {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p: *const i8 = (x as *const T).cast();
        // SAFETY: a prefetch only hints; it reads nothing and cannot fault. The lines
        // of the block's first byte, the byte 64 on and its last byte are asked for.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(std::mem::size_of::<T>() - 1));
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
    #[test]
    fn blocks_are_read_only_whole_and_aligned() {
        use candle_core::quantized::k_quants::{BlockQ4K, GgmlType};
        let size = std::mem::size_of::<BlockQ4K>();
        let mut b = vec![BlockQ4K::zeros(); 3];
        BlockQ4K::from_float(&uniform(3, 1.0, 7), &mut b);
        // SAFETY (of the test's own view): plain blocks seen as their bytes.
        #[allow(unsafe_code)]
        let bytes: &[u8] = unsafe { std::slice::from_raw_parts(b.as_ptr().cast(), 3 * size) };
        let read = super::blocks_of::<BlockQ4K>(bytes, 3).expect("three whole blocks");
        assert_eq!(read.as_ptr().cast::<u8>(), bytes.as_ptr());
        assert!(
            super::blocks_of::<BlockQ4K>(bytes, 2).is_none(),
            "a block too many"
        );
        assert!(super::blocks_of::<BlockQ4K>(&bytes[..3 * size - 1], 3).is_none());
        assert!(
            super::blocks_of::<BlockQ4K>(bytes, usize::MAX).is_none(),
            "overflow"
        );
        let misaligned = &bytes[1..1 + 2 * size];
        assert!(
            super::blocks_of::<BlockQ4K>(misaligned, 2).is_none(),
            "misaligned"
        );
    }

    #[test]
    fn kernel_choices_are_read_and_others_refused() {
        use super::{parse_kernels, Kernels};
        assert_eq!(parse_kernels(""), Some(Kernels::Fastest));
        assert_eq!(parse_kernels("amx"), Some(Kernels::Fastest));
        assert_eq!(parse_kernels("vnni"), Some(Kernels::Vnni));
        assert_eq!(parse_kernels("candle"), Some(Kernels::Candle));
        assert_eq!(parse_kernels("Candle"), None);
        assert_eq!(parse_kernels("avx2"), None);
    }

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

    /// Checks every row of `w` (rows of `blocks`) against candle's kernel, unpacked
    /// ([`super::dot_rows`]) and straight from the packed blocks
    /// ([`super::packed_rows`]).
    pub(super) fn check<D: super::Unpacked>(
        w: &[D::Block],
        blocks: usize,
        xs: &[Vec<super::BlockQ8K>],
    ) where
        D::Block: GgmlType<VecDotType = super::BlockQ8K>,
    {
        let refs: Vec<&[super::BlockQ8K]> = xs.iter().map(|x| x.as_slice()).collect();
        let stride = xs.len() + 3;
        for kernel in [super::dot_rows::<D>, super::packed_rows::<D>] {
            let mut ours = vec![0f32; stride * w.len() / blocks];
            kernel(w, blocks, &refs, &mut ours, stride);
            for (r, row) in w.chunks_exact(blocks).enumerate() {
                for (i, x) in xs.iter().enumerate() {
                    let (o, theirs) = (
                        ours[r * stride + i],
                        D::Block::vec_dot(blocks * super::QK_K, row, x),
                    );
                    assert_eq!(o.to_bits(), theirs.to_bits(), "{o} vs candle's {theirs}");
                }
            }
        }
    }

    /// A whole-product kernel: `T` rows of some blocks times tokens, row-major out.
    pub(super) type Product<T> =
        fn(&[T], usize, &[<T as GgmlType>::VecDotType], &mut [std::mem::MaybeUninit<f32>]);

    /// Checks every product of `w` (rows of `blocks`) and `xs` by `product` against
    /// candle's `vec_dot`, to the bit.
    pub(super) fn check_product<T: GgmlType>(
        w: &[T],
        blocks: usize,
        xs: &[T::VecDotType],
        product: Product<T>,
    ) {
        let (m, n) = (xs.len() / blocks, w.len() / blocks);
        let mut ours = vec![std::mem::MaybeUninit::new(f32::NAN); n * m];
        product(w, blocks, xs, &mut ours);
        for (r, row) in w.chunks_exact(blocks).enumerate() {
            for (t, x) in xs.chunks_exact(blocks).enumerate() {
                // SAFETY: initialised above (and overwritten by the product).
                #[allow(unsafe_code)]
                let o = unsafe { ours[t * n + r].assume_init() };
                let theirs = T::vec_dot(blocks * T::BLCK_SIZE, row, x);
                assert_eq!(
                    o.to_bits(),
                    theirs.to_bits(),
                    "row {r} token {t}: {o} vs {theirs}"
                );
            }
        }
    }

    /// Reinterprets candle blocks as their raw layout, to set fields directly.
    #[allow(unsafe_code)]
    pub(super) fn as_raw_mut<T, R>(b: &mut [T]) -> &mut [R] {
        assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<R>());
        // SAFETY: only called with a candle block type and its raw layout.
        unsafe { std::slice::from_raw_parts_mut(b.as_mut_ptr().cast(), b.len()) }
    }
}
