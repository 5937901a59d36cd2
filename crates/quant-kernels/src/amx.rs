//! candle's Q4_K and Q6_K dot products with AMX tiles, bit for bit.
//!
//! candle's kernels sum a block's products in eight integer lanes — lane `k` holds
//! values `32c + 4k .. 32c + 4k + 4` of every chunk `c` of 32 — and then add
//! `d · lane` into eight float lanes, one `fma` per block. The integer lane sums are
//! exact, so any grouping of the same products gives them; here an AMX `tdpbusd`
//! (`tdpbssd`) computes lane `k` of a block for 16 weight rows × 16 tokens at once,
//! from a weight tile of the lane's 32 values per row and a token tile of the
//! matching 32 bytes per token. A weight value does not fit a byte, so each row is
//! unpacked into two byte planes (`value = 2^shift · high + low`, [`Planes`]) and the
//! lane sum is `2^shift · high_sum + low_sum`. The floating-point part is candle's,
//! operation for operation, vectorized over 16 tokens: the same products of scales,
//! the same `fma` per block and lane, the same horizontal sums.
//!
//! Used where the CPU has AMX-INT8 (and AVX-512 VNNI), the kernel lets this process
//! use the tiles, and `COCOTAMP_KERNELS` is neither `candle` nor `vnni`.

pub(crate) mod q4k;
pub(crate) mod q6k;

use super::{RawQ8K, QK_K};
use candle_core::quantized::k_quants::{BlockQ4K, BlockQ6K, BlockQ8K};
use rayon::prelude::*;
use std::cell::RefCell;
use std::mem::MaybeUninit;

/// Weight rows per tile (the rows of an AMX tile).
const ROWS: usize = 16;
/// Tokens per tile (its columns).
const TOKENS: usize = 16;
/// candle's integer lanes per block.
const LANES: usize = 8;
/// Bytes of one lane of a row (or a token) in a block: four from each chunk of 32.
const LANE_BYTES: usize = QK_K / LANES;

/// Whether AMX-INT8 can be used here: the CPU has it and AVX-512 VNNI, Linux lets
/// this process use the tile data, and `COCOTAMP_KERNELS` does not ask for other
/// kernels.
pub(crate) fn available() -> bool {
    static USABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *USABLE.get_or_init(|| {
        super::wanted() == super::Kernels::Fastest
            && super::available()
            && cpu_has()
            && tiles_permitted()
    })
}

/// Whether the CPU reports AMX-TILE and AMX-INT8 (CPUID leaf 7, EDX bits 24 and 25).
#[allow(unsafe_code, unused_unsafe)]
fn cpu_has() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: CPUID leaf 7 exists on every CPU with AVX-512 (checked first); the
        // block is for toolchains older than the one where `__cpuid_count` became safe.
        let edx = unsafe { std::arch::x86_64::__cpuid_count(7, 0) }.edx;
        edx & (1 << 24) != 0 && edx & (1 << 25) != 0
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Asks Linux for the tile data state (`arch_prctl(ARCH_REQ_XCOMP_PERM,
/// XFEATURE_XTILEDATA)`), which every process must do before its first tile
/// instruction; false where it refuses or elsewhere.
#[allow(unsafe_code)]
fn tiles_permitted() -> bool {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    {
        const ARCH_REQ_XCOMP_PERM: i64 = 0x1023;
        const XFEATURE_XTILEDATA: i64 = 18;
        const SYS_ARCH_PRCTL: i64 = 158;
        let ret: i64;
        // SAFETY: the `arch_prctl` system call with two integer arguments; it reads and
        // writes no memory of ours. `syscall` clobbers rcx and r11.
        unsafe {
            std::arch::asm!(
                "syscall",
                inlateout("rax") SYS_ARCH_PRCTL => ret,
                in("rdi") ARCH_REQ_XCOMP_PERM,
                in("rsi") XFEATURE_XTILEDATA,
                lateout("rcx") _,
                lateout("r11") _,
                options(nostack),
            );
        }
        ret == 0
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    {
        false
    }
}

/// One block of [`ROWS`] weight rows unpacked for the tiles: per lane, each row's 32
/// values of the lane in two byte planes, and the rows' scales.
#[repr(C, align(64))]
#[derive(Clone)]
struct RowBlock {
    /// `high[k][r]`: lane `k` of row `r`, the high parts (chunk `c`'s four values at
    /// `4c ..`).
    high: [[[u8; LANE_BYTES]; ROWS]; LANES],
    /// The low parts, likewise.
    low: [[[u8; LANE_BYTES]; ROWS]; LANES],
    /// Each row's block scale.
    d: [f32; ROWS],
    /// Each row's block minimum scale (Q4_K).
    dmin: [f32; ROWS],
    /// Each row's minimums in pairs, `mins[2p] | mins[2p + 1] << 16`, for candle's four
    /// minimum lanes (Q4_K).
    mins: [[i32; ROWS]; 4],
}

impl Default for RowBlock {
    fn default() -> RowBlock {
        RowBlock {
            high: [[[0; LANE_BYTES]; ROWS]; LANES],
            low: [[[0; LANE_BYTES]; ROWS]; LANES],
            d: [0.0; ROWS],
            dmin: [0.0; ROWS],
            mins: [[0; ROWS]; 4],
        }
    }
}

/// One block of [`TOKENS`] tokens packed for the tiles.
#[repr(C, align(64))]
#[derive(Clone)]
struct TokenBlock {
    /// `lanes[k][c][4n + i]`: byte `32c + 4k + i` of token `n` (a tile of lane `k`, its
    /// rows the chunks `c`).
    lanes: [[[i8; 4 * TOKENS]; QK_K / 32]; LANES],
    /// Each token's scale.
    d: [f32; TOKENS],
    /// Its negation (candle multiplies `-y.d` by the minimum scale).
    neg_d: [f32; TOKENS],
    /// candle's `q8s` (sums of 32) in pairs `q8s[2p] | q8s[2p + 1] << 16`, per lane
    /// `p` of the minimum products.
    sums: [[i32; TOKENS]; 4],
}

impl Default for TokenBlock {
    fn default() -> TokenBlock {
        TokenBlock {
            lanes: [[[0; 4 * TOKENS]; QK_K / 32]; LANES],
            d: [0.0; TOKENS],
            neg_d: [0.0; TOKENS],
            sums: [[0; TOKENS]; 4],
        }
    }
}

/// A weight type whose rows unpack into two byte planes.
trait Planes: Sync {
    /// candle's block.
    type Block: Sync;
    /// `value = high << SHIFT + low`.
    const SHIFT: i64;
    /// Whether the high plane is signed (`tdpbssd`) rather than unsigned (`tdpbusd`).
    const SIGNED: bool;
    /// Whether the type has minimums (candle's second sum, Q4_K).
    const MINS: bool;
    /// Unpacks block `x` as row `r` of `out`.
    fn unpack(x: &Self::Block, r: usize, out: &mut RowBlock);
}

thread_local! {
    /// The row tile being dotted, unpacked (one per rayon worker).
    static ROW_TILE: RefCell<Vec<RowBlock>> = const { RefCell::new(Vec::new()) };
}

/// `dst[t · n + r] = vec_dot(row r of w, token t of quant)` for `n` weight rows of
/// `blocks` blocks and `m` tokens (every element written), equal to candle's `vec_dot`
/// to the bit. Only call where [`available`] is true.
pub(crate) fn q4k_product(
    w: &[BlockQ4K],
    blocks: usize,
    quant: &[BlockQ8K],
    dst: &mut [MaybeUninit<f32>],
) {
    product::<q4k::Q4K>(w, blocks, quant, dst);
}

/// As [`q4k_product`], for Q6_K weights.
pub(crate) fn q6k_product(
    w: &[BlockQ6K],
    blocks: usize,
    quant: &[BlockQ8K],
    dst: &mut [MaybeUninit<f32>],
) {
    product::<q6k::Q6K>(w, blocks, quant, dst);
}

/// Where a row tile writes its outputs: `ptr[t · n + first + r]` for its `rows` rows
/// and the `m` tokens.
#[derive(Clone, Copy)]
struct Out {
    ptr: *mut MaybeUninit<f32>,
    m: usize,
    n: usize,
    first: usize,
    rows: usize,
}

impl Out {
    /// The same output, for rows `first .. first + rows`.
    fn rows(self, first: usize, rows: usize) -> Out {
        Out {
            first,
            rows,
            ..self
        }
    }
}

// SAFETY: an `Out` is only a place to write; `product` gives each row tile its own
// rows of one `&mut` slice, which outlives the parallel loop.
#[allow(unsafe_code)]
unsafe impl Send for Out {}
#[allow(unsafe_code)]
unsafe impl Sync for Out {}

/// A row tile's working memory, kept per thread (zeroing it for every tile cost 5 %
/// of a prompt): the accumulators of two token tiles, and one lane's tile sums.
#[cfg(target_arch = "x86_64")]
struct Scratch {
    acc: [Acc; 2],
    sums: Sums,
}

#[cfg(target_arch = "x86_64")]
thread_local! {
    static SCRATCH: RefCell<Option<Box<Scratch>>> = const { RefCell::new(None) };
}

/// The product of rows of `P` and tokens: tokens packed once, then tiles of
/// [`ROWS`] rows in parallel, each unpacked once for every token.
fn product<P: Planes>(
    w: &[P::Block],
    blocks: usize,
    quant: &[BlockQ8K],
    dst: &mut [MaybeUninit<f32>],
) {
    assert!(available(), "an AMX kernel without AMX");
    assert!(blocks > 0 && w.len().is_multiple_of(blocks) && quant.len().is_multiple_of(blocks));
    let (m, n) = (quant.len() / blocks, w.len() / blocks);
    assert_eq!(dst.len(), n * m, "output size");
    if m == 0 {
        return;
    }
    let tokens = pack_tokens(super::raw_tokens(quant), blocks, m);
    let base = Out {
        ptr: dst.as_mut_ptr(),
        m,
        n,
        first: 0,
        rows: 0,
    };
    w.par_chunks(ROWS * blocks)
        .enumerate()
        .for_each(|(tile, rows)| {
            let out = base.rows(tile * ROWS, rows.len() / blocks);
            ROW_TILE.with_borrow_mut(|unpacked| {
                unpack_rows::<P>(rows, blocks, unpacked);
                #[cfg(target_arch = "x86_64")]
                SCRATCH.with_borrow_mut(|scratch| {
                    let scratch = scratch.get_or_insert_with(Box::default);
                    // SAFETY: `available` checked every feature `row_tile` enables,
                    // and that this process may use the tiles; `out` is `dst`'s rows
                    // of this tile alone (tiles are consecutive runs of `ROWS` rows).
                    #[allow(unsafe_code)]
                    unsafe {
                        row_tile::<P>(unpacked, &tokens, blocks, scratch, out)
                    };
                })
            })
        });
}

#[cfg(target_arch = "x86_64")]
impl Default for Scratch {
    fn default() -> Scratch {
        // SAFETY: all-zero bits are a valid `__m512` (sixteen zero floats).
        #[allow(unsafe_code)]
        let zero: std::arch::x86_64::__m512 = unsafe { std::mem::zeroed() };
        let acc = || Acc {
            lanes: [[zero; LANES]; ROWS],
            mins: [[zero; 4]; ROWS],
        };
        Scratch {
            acc: [acc(), acc()],
            sums: Sums([[[0; TOKENS]; ROWS]; 4]),
        }
    }
}

/// Unpacks up to [`ROWS`] rows (`blocks` each) into `tile`, zeroing missing rows.
fn unpack_rows<P: Planes>(rows: &[P::Block], blocks: usize, tile: &mut Vec<RowBlock>) {
    tile.resize(blocks, RowBlock::default());
    let count = rows.len() / blocks;
    if count < ROWS {
        tile.fill(RowBlock::default());
    }
    for (r, row) in rows.chunks_exact(blocks).enumerate() {
        for (b, (x, out)) in row.iter().zip(tile.iter_mut()).enumerate() {
            super::prefetch(rows, r * blocks + b + super::PREFETCH);
            P::unpack(x, r, out);
        }
    }
}

/// Row `r` of a plane from its eight chunks of 32 bytes: lane `k` takes bytes
/// `4k .. 4k + 4` of every chunk (an 8 × 8 transpose of four-byte words).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn store_lanes(
    chunks: [std::arch::x86_64::__m256i; 8],
    r: usize,
    plane: &mut [[[u8; LANE_BYTES]; ROWS]; LANES],
) {
    use std::arch::x86_64::*;
    // u[4h + i]: words i and i + 4 of chunks 4h .. 4h + 4.
    let u = interleave(
        chunks,
        |a, b| (_mm256_unpacklo_epi32(a, b), _mm256_unpackhi_epi32(a, b)),
        |a, b| (_mm256_unpacklo_epi64(a, b), _mm256_unpackhi_epi64(a, b)),
    );
    for k in 0..4 {
        let lo = _mm256_permute2x128_si256::<0x20>(u[k], u[4 + k]);
        let hi = _mm256_permute2x128_si256::<0x31>(u[k], u[4 + k]);
        // SAFETY: 32-byte stores into rows of 32 bytes.
        unsafe {
            _mm256_storeu_si256(plane[k][r].as_mut_ptr().cast(), lo);
            _mm256_storeu_si256(plane[k + 4][r].as_mut_ptr().cast(), hi);
        }
    }
}

/// The tokens' blocks in tiles of [`TOKENS`] (the last padded with zeros):
/// `[group · blocks + b]`.
fn pack_tokens(quant: &[RawQ8K], blocks: usize, m: usize) -> Vec<TokenBlock> {
    let groups = m.div_ceil(TOKENS);
    let mut packed = vec![TokenBlock::default(); groups * blocks];
    for (t, token) in quant.chunks_exact(blocks).enumerate() {
        let (g, n) = (t / TOKENS, t % TOKENS);
        for (y, out) in token.iter().zip(&mut packed[g * blocks..]) {
            for (k, lane) in out.lanes.iter_mut().enumerate() {
                for (c, row) in lane.iter_mut().enumerate() {
                    let from = 32 * c + 4 * k;
                    row[4 * n..4 * n + 4].copy_from_slice(&y.qs[from..from + 4]);
                }
            }
            out.d[n] = y.d;
            out.neg_d[n] = -y.d;
            for (p, sums) in out.sums.iter_mut().enumerate() {
                let pair = |q: usize| y.bsums[2 * q].wrapping_add(y.bsums[2 * q + 1]);
                sums[n] = i32::from(pair(2 * p) as u16) | (i32::from(pair(2 * p + 1)) << 16);
            }
        }
    }
    packed
}

/// The tile configuration: tiles 0–3 the sums (16 rows × 16 `i32`), 4–5 a lane's
/// weight planes (16 rows × 32 bytes), 6–7 two token tiles (8 rows × 64 bytes).
#[repr(C, align(64))]
struct TileConfig {
    palette: u8,
    start_row: u8,
    reserved: [u8; 14],
    colsb: [u16; 16],
    rows: [u8; 16],
}

const CONFIG: TileConfig = {
    let mut c = TileConfig {
        palette: 1,
        start_row: 0,
        reserved: [0; 14],
        colsb: [0; 16],
        rows: [0; 16],
    };
    let mut t = 0;
    while t < 8 {
        let (rows, colsb) = match t {
            0..=3 => (ROWS, 4 * TOKENS),
            4 | 5 => (ROWS, LANE_BYTES),
            _ => (LANE_BYTES / 4, 4 * TOKENS),
        };
        c.rows[t] = rows as u8;
        c.colsb[t] = colsb as u16;
        t += 1;
    }
    c
};

/// The sums of one lane of one block for up to two token tiles: `[2g]` the high
/// plane's, `[2g + 1]` the low plane's, of token tile `g`.
#[repr(C, align(64))]
struct Sums([[[i32; TOKENS]; ROWS]; 4]);

/// The float accumulators of [`ROWS`] rows × [`TOKENS`] tokens: candle's eight lanes
/// and four minimum lanes, each a vector over the tokens.
#[cfg(target_arch = "x86_64")]
struct Acc {
    lanes: [[std::arch::x86_64::__m512; LANES]; ROWS],
    mins: [[std::arch::x86_64::__m512; 4]; ROWS],
}

/// One row tile times every token, two token tiles at a time, into `out`.
///
/// # Safety
/// The CPU must have AMX-INT8 and this process the permission to use it; `out` must
/// be as [`Out`] says, its rows `out.first .. out.first + out.rows` written by no one
/// else meanwhile.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni,avx2,fma")]
unsafe fn row_tile<P: Planes>(
    rows: &[RowBlock],
    tokens: &[TokenBlock],
    blocks: usize,
    scratch: &mut Scratch,
    out: Out,
) {
    // SAFETY: a valid palette-1 configuration (checked sizes: 16 rows of at most 64
    // bytes), loaded before any tile instruction of this thread.
    unsafe { std::arch::asm!("ldtilecfg [{0}]", in(reg) &CONFIG, options(nostack)) };
    let groups = out.m.div_ceil(TOKENS);
    let Scratch { acc, sums } = scratch;
    for g0 in (0..groups).step_by(2) {
        let pair = usize::from(g0 + 1 < groups) + 1;
        for (b, w) in rows.iter().enumerate() {
            let ys: [&TokenBlock; 2] =
                std::array::from_fn(|g| &tokens[(g0 + g.min(pair - 1)) * blocks + b]);
            for k in 0..LANES {
                // SAFETY: the tiles read whole arrays of these structs (16 × 32 and
                // 8 × 64 bytes) and write the four of `sums` (16 × 64 bytes each).
                unsafe { lane_sums::<P>(w, ys, k, pair, sums) };
                fold_lane::<P>(&mut acc[..pair], w, ys, k, sums, b == 0);
            }
            if P::MINS {
                fold_mins(&mut acc[..pair], w, ys, b == 0);
            }
        }
        for (g, a) in acc[..pair].iter().enumerate() {
            // SAFETY: the caller's promise on `out`.
            unsafe { store::<P>(a, (g0 + g) * TOKENS, &out) };
        }
    }
    // SAFETY: releases this thread's tile state (no tile is used after it).
    unsafe { std::arch::asm!("tilerelease", options(nostack)) };
}

/// The tile sums of lane `k` of one block for `pair` token tiles into `sums`.
///
/// # Safety
/// The tiles must be configured as [`CONFIG`].
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
unsafe fn lane_sums<P: Planes>(
    w: &RowBlock,
    ys: [&TokenBlock; 2],
    k: usize,
    pair: usize,
    sums: &mut Sums,
) {
    use std::arch::asm;
    let (high, low) = (w.high[k].as_ptr(), w.low[k].as_ptr());
    let (y0, y1) = (ys[0].lanes[k].as_ptr(), ys[1].lanes[k].as_ptr());
    let c = sums.0.as_mut_ptr();
    macro_rules! two {
        ($high:literal) => {
            // SAFETY: the caller's configuration; every address is an array of the
            // size the tile reads or writes (see `row_tile`).
            unsafe {
                asm!(
                    "tileloadd tmm4, [{h} + {s32}*1]",
                    "tileloadd tmm5, [{l} + {s32}*1]",
                    "tileloadd tmm6, [{y0} + {s64}*1]",
                    "tileloadd tmm7, [{y1} + {s64}*1]",
                    "tilezero tmm0",
                    "tilezero tmm1",
                    "tilezero tmm2",
                    "tilezero tmm3",
                    concat!($high, " tmm0, tmm4, tmm6"),
                    "tdpbusd tmm1, tmm5, tmm6",
                    concat!($high, " tmm2, tmm4, tmm7"),
                    "tdpbusd tmm3, tmm5, tmm7",
                    "tilestored [{c} + {s64}*1], tmm0",
                    "tilestored [{c} + {s64}*1 + 1024], tmm1",
                    "tilestored [{c} + {s64}*1 + 2048], tmm2",
                    "tilestored [{c} + {s64}*1 + 3072], tmm3",
                    h = in(reg) high, l = in(reg) low, y0 = in(reg) y0, y1 = in(reg) y1,
                    c = in(reg) c, s32 = in(reg) LANE_BYTES, s64 = in(reg) 4 * TOKENS,
                    options(nostack),
                )
            }
        };
    }
    macro_rules! one {
        ($high:literal) => {
            // SAFETY: as `two`.
            unsafe {
                asm!(
                    "tileloadd tmm4, [{h} + {s32}*1]",
                    "tileloadd tmm5, [{l} + {s32}*1]",
                    "tileloadd tmm6, [{y0} + {s64}*1]",
                    "tilezero tmm0",
                    "tilezero tmm1",
                    concat!($high, " tmm0, tmm4, tmm6"),
                    "tdpbusd tmm1, tmm5, tmm6",
                    "tilestored [{c} + {s64}*1], tmm0",
                    "tilestored [{c} + {s64}*1 + 1024], tmm1",
                    h = in(reg) high, l = in(reg) low, y0 = in(reg) y0,
                    c = in(reg) c, s32 = in(reg) LANE_BYTES, s64 = in(reg) 4 * TOKENS,
                    options(nostack),
                )
            }
        };
    }
    match (pair, P::SIGNED) {
        (2, false) => two!("tdpbusd"),
        (2, true) => two!("tdpbssd"),
        (_, false) => one!("tdpbusd"),
        (_, true) => one!("tdpbssd"),
    }
}

/// candle's `acc = fma(d, lane sum, acc)` for lane `k` of one block, per row and
/// token tile: `d = y.d · x.d`, the sum `high << SHIFT + low`; `acc` is candle's
/// initial zero for the `first` block.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
fn fold_lane<P: Planes>(
    acc: &mut [Acc],
    w: &RowBlock,
    ys: [&TokenBlock; 2],
    k: usize,
    sums: &Sums,
    first: bool,
) {
    use std::arch::x86_64::*;
    // SAFETY: aligned loads of whole 64-byte rows of `sums` and `d` (`repr(align(64))`
    // structs whose rows are 64 bytes); the caller has AVX-512.
    unsafe {
        let shift = _mm_cvtsi64_si128(P::SHIFT);
        for (g, a) in acc.iter_mut().enumerate() {
            let yd = _mm512_load_ps(ys[g].d.as_ptr());
            for r in 0..ROWS {
                let high = _mm512_load_si512(sums.0[2 * g][r].as_ptr().cast());
                let low = _mm512_load_si512(sums.0[2 * g + 1][r].as_ptr().cast());
                let s = _mm512_add_epi32(_mm512_sll_epi32(high, shift), low);
                let d = _mm512_mul_ps(yd, _mm512_set1_ps(w.d[r]));
                accumulate(&mut a.lanes[r][k], d, s, first);
            }
        }
    }
}

/// candle's `acc = fma(d, float(sum), acc)`, from candle's initial zero for the
/// `first` block.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
fn accumulate(
    acc: &mut std::arch::x86_64::__m512,
    d: std::arch::x86_64::__m512,
    sum: std::arch::x86_64::__m512i,
    first: bool,
) {
    use std::arch::x86_64::*;
    // SAFETY: register arithmetic; the callers have AVX-512.
    unsafe {
        let before = if first { _mm512_setzero_ps() } else { *acc };
        *acc = _mm512_fmadd_ps(d, _mm512_cvtepi32_ps(sum), before);
    }
}

/// candle's minimum term of one block: `acc_m = fma(-y.d · x.dmin, madd(mins, q8s),
/// acc_m)`, per row and token tile (`acc_m` zero for the `first` block).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
fn fold_mins(acc: &mut [Acc], w: &RowBlock, ys: [&TokenBlock; 2], first: bool) {
    use std::arch::x86_64::*;
    // SAFETY: aligned loads of whole 64-byte rows; the caller has AVX-512 VNNI.
    unsafe {
        for (g, a) in acc.iter_mut().enumerate() {
            let neg = _mm512_load_ps(ys[g].neg_d.as_ptr());
            let sums: [__m512i; 4] =
                std::array::from_fn(|p| _mm512_load_si512(ys[g].sums[p].as_ptr().cast()));
            for r in 0..ROWS {
                let dmin = _mm512_mul_ps(neg, _mm512_set1_ps(w.dmin[r]));
                for (p, s) in sums.iter().enumerate() {
                    let mins = _mm512_set1_epi32(w.mins[p][r]);
                    let prod = _mm512_dpwssd_epi32(_mm512_setzero_si512(), *s, mins);
                    accumulate(&mut a.mins[r][p], dmin, prod, first);
                }
            }
        }
    }
}

/// candle's final sums (`hsum_float_8(acc)`, plus the minimum lanes' reduction for
/// Q4_K) of the token tile starting at token `t0`, transposed in registers and
/// written as each token's run of [`ROWS`] outputs.
///
/// # Safety
/// As [`row_tile`].
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn store<P: Planes>(a: &Acc, t0: usize, out: &Out) {
    use std::arch::x86_64::*;
    let mut v = [_mm512_setzero_ps(); ROWS];
    for (r, v) in v.iter_mut().enumerate() {
        let x = &a.lanes[r];
        let s: [__m512; 4] = std::array::from_fn(|i| _mm512_add_ps(x[4 + i], x[i]));
        let h = _mm512_add_ps(_mm512_add_ps(s[0], s[2]), _mm512_add_ps(s[1], s[3]));
        *v = if P::MINS {
            let n = &a.mins[r];
            let mm = _mm512_add_ps(_mm512_add_ps(n[0], n[2]), _mm512_add_ps(n[1], n[3]));
            _mm512_add_ps(h, mm)
        } else {
            h
        };
    }
    let by_token = transpose_16(v);
    let mask: __mmask16 = ((1u32 << out.rows) - 1) as u16;
    for (n, t) in by_token.iter().enumerate().take((out.m - t0).min(TOKENS)) {
        // SAFETY: `out.rows ≤ 16` floats of token `t0 + n < m`, in this tile's rows
        // (the caller's promise); a masked store writes no others.
        unsafe {
            let at = out.ptr.add((t0 + n) * out.n + out.first);
            _mm512_mask_storeu_ps(at.cast(), mask, *t);
        }
    }
}

/// The first two steps of a transpose of rows of 32-bit words, within each 128-bit
/// block: rows `2p, 2p + 1` interleaved word by word (`by32`: low halves, high halves),
/// then rows `4h + i/2` and `4h + i/2 + 2` of that by pairs of words (`by64`), so that
/// block `L` of result `4h + i` holds word `4L + i` of rows `4h .. 4h + 4`.
#[inline(always)]
fn interleave<V: Copy, const N: usize>(
    x: [V; N],
    by32: impl Fn(V, V) -> (V, V),
    by64: impl Fn(V, V) -> (V, V),
) -> [V; N] {
    let t = step(x, |i| (2 * (i / 2), 2 * (i / 2) + 1), by32);
    step(
        t,
        |i| (4 * (i / 4) + (i % 4) / 2, 4 * (i / 4) + (i % 4) / 2 + 2),
        by64,
    )
}

/// `[i]`: the low (even `i`) or high (odd) result of `f` on the rows `pick(i)`.
#[inline(always)]
fn step<V: Copy, const N: usize>(
    x: [V; N],
    pick: impl Fn(usize) -> (usize, usize),
    f: impl Fn(V, V) -> (V, V),
) -> [V; N] {
    std::array::from_fn(|i| {
        let (a, b) = pick(i);
        let (lo, hi) = f(x[a], x[b]);
        if i % 2 == 0 {
            lo
        } else {
            hi
        }
    })
}

/// The transpose of a 16 × 16 matrix of floats held as 16 row vectors.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
#[allow(unsafe_code)]
fn transpose_16(x: [std::arch::x86_64::__m512; 16]) -> [std::arch::x86_64::__m512; 16] {
    use std::arch::x86_64::*;
    let x = x.map(|v| _mm512_castps_si512(v));
    // Pairs of rows interleaved by 32, then by 64 bits; then 128-bit blocks.
    let b = interleave(
        x,
        |p, q| (_mm512_unpacklo_epi32(p, q), _mm512_unpackhi_epi32(p, q)),
        |p, q| (_mm512_unpacklo_epi64(p, q), _mm512_unpackhi_epi64(p, q)),
    );
    // b[4h + i] holds, in 128-bit block L, column 4L + i of rows 4h .. 4h + 4.
    let c: [__m512i; 16] = std::array::from_fn(|i| {
        let (h, i) = (i / 8, i % 8);
        let (p, q) = (b[8 * h + i % 4], b[8 * h + 4 + i % 4]);
        if i < 4 {
            _mm512_shuffle_i32x4::<0x88>(p, q)
        } else {
            _mm512_shuffle_i32x4::<0xdd>(p, q)
        }
    });
    // c[8h + i] (i < 4): blocks 0, 2 of rows 4·2h.. then of rows 4(2h+1)..
    std::array::from_fn(|j| {
        let (l, i) = (j / 4, j % 4);
        let (p, q) = (c[(l % 2) * 4 + i], c[8 + (l % 2) * 4 + i]);
        _mm512_castsi512_ps(if l < 2 {
            _mm512_shuffle_i32x4::<0x88>(p, q)
        } else {
            _mm512_shuffle_i32x4::<0xdd>(p, q)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::super::q4k::RawQ4K;
    use super::super::q6k::RawQ6K;
    use super::super::tests::{as_raw_mut, blocks, check_product, uniform};
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `rows` × `m` random products of `blocks` blocks of both types.
    fn random(rows: usize, m: usize, n: usize, seed: u64) {
        let x: Vec<BlockQ8K> = blocks(&uniform(m * n, 3.0, seed + 1000));
        check_product::<BlockQ4K>(&blocks(&uniform(rows * n, 0.05, seed)), n, &x, q4k_product);
        check_product::<BlockQ6K>(&blocks(&uniform(rows * n, 0.05, seed)), n, &x, q6k_product);
    }

    #[test]
    fn equals_candles_kernels_bit_for_bit_on_random_blocks() {
        if !available() {
            eprintln!("skipping: no AMX here");
            return;
        }
        // Whole and partial row tiles, one, two and an odd number of token tiles
        // with and without a partial one, one block and many.
        for (rows, m, n, seed) in [
            (16, 16, 1, 1),
            (32, 40, 6, 2),
            (20, 5, 3, 3),
            (48, 33, 35, 4),
            (16, 1, 2, 5),
            (17, 64, 2, 6),
        ] {
            random(rows, m, n, seed);
        }
    }

    #[test]
    fn equals_candles_kernels_at_the_extremes_of_every_field() {
        if !available() {
            eprintln!("skipping: no AMX here");
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut x: Vec<BlockQ8K> = blocks(&uniform(18, 3.0, 10));
        for (i, b) in as_raw_mut::<_, RawQ8K>(&mut x).iter_mut().enumerate() {
            b.qs = [if i % 2 == 0 { -128 } else { 127 }; QK_K];
            b.bsums = [if i % 2 == 0 { -2048 } else { 2032 }; 16];
            b.d = rng.random_range(-10.0..10.0);
        }
        let mut w4: Vec<BlockQ4K> = blocks(&uniform(32, 0.05, 9));
        for (i, b) in as_raw_mut::<_, RawQ4K>(&mut w4).iter_mut().enumerate() {
            b.scales = [0xff; 12];
            b.qs = [if i % 2 == 0 { 0xff } else { 0x0f }; QK_K / 2];
            b.d = half::f16::from_f32(rng.random_range(-2.0..2.0)).to_bits();
            b.dmin = half::f16::from_f32(-1.5).to_bits();
        }
        let mut w6: Vec<BlockQ6K> = blocks(&uniform(32, 0.05, 11));
        for (i, b) in as_raw_mut::<_, RawQ6K>(&mut w6).iter_mut().enumerate() {
            let (bits, scale) = [(0xff, -128), (0x00, -128), (0xff, 127), (0x00, 127)][i % 4];
            b.ql = [bits; QK_K / 2];
            b.qh = [bits; QK_K / 4];
            b.scales = [scale; QK_K / 16];
            b.d = half::f16::from_f32(rng.random_range(-2.0..2.0)).to_bits();
        }
        // 32 rows of one block × 18 tokens, and 16 rows of two blocks × 9 tokens.
        check_product::<BlockQ4K>(&w4, 1, &x, q4k_product);
        check_product::<BlockQ4K>(&w4, 2, &x, q4k_product);
        check_product::<BlockQ6K>(&w6, 1, &x, q6k_product);
        check_product::<BlockQ6K>(&w6, 2, &x, q6k_product);
    }
}
