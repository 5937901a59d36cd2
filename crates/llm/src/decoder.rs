//! A quantized decoder-only transformer (the GGUF `qwen2` and `llama` architectures)
//! whose key/value cache can be cut back to a prefix (so that a prompt can start from
//! the prefix it shares with the prompt before, see [`crate::reuse`]; candle's
//! `quantized_qwen2` and `quantized_llama` can only start again at position 0), and
//! whose matrix products read each weight row once per prompt rather than once per
//! prompt token.
//!
//! The two architectures differ only in Qwen2's query, key and value biases and in the
//! rotary embedding: Qwen2 rotates the two halves of a head (candle's `rope`), Llama's
//! GGUF files pairs of neighbours (`rope_i`).
//!
//! candle's `quantized_qwen2` multiplies a prompt of `m` tokens by a quantized weight
//! matrix one token at a time, reading the whole matrix (about 1 GB for the 1.5B model)
//! for every token. [`TiledMatMul`] computes the same dot products — candle's own
//! `vec_dot` kernels on the same quantized activations, so every output value is
//! bit-identical — in tiles of weight rows × tokens, so that a tile of weights is read
//! from memory once and reused from cache for every token (about 11 % less time per
//! prompt here: the dot products themselves are the bigger cost). The rest of the model (norms,
//! rotary embeddings, grouped-query attention, SiLU MLP, tied output embedding) uses
//! the same candle operations in the same order as `quantized_qwen2` and
//! `quantized_llama`; the tests `tiled_qwen2_matches_candle_bit_for_bit` and
//! `llama_decoder_matches_candle_bit_for_bit` check the log-probabilities against them.

use candle_core::quantized::k_quants::{
    BlockQ2K, BlockQ3K, BlockQ4K, BlockQ4_0, BlockQ4_1, BlockQ5K, BlockQ5_0, BlockQ5_1, BlockQ6K,
    BlockQ8K, BlockQ8_0, GgmlType,
};
use candle_core::quantized::{gguf_file, GgmlDType, QMatMul, QStorage, QTensor};
use candle_core::{CpuStorage, DType, Device, IndexOp, Layout, Module, Result, Shape, Tensor};
use candle_transformers::quantized_nn::RmsNorm;
use candle_transformers::utils::repeat_kv;
use quant_kernels as kernels;
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;

/// Weight rows per tile: a tile of the widest matrix (8960 columns of Q4_K) is
/// 16 × 5 kB, which stays in L2 while every token of a block passes over it.
const TILE_ROWS: usize = 16;
/// Tokens per tile, so that a block of quantized activations (128 × 10 kB at most)
/// stays in L2 beside the weight tile, and a row unpacked for the VNNI kernels serves
/// a whole prompt of up to 128 tokens (7 % less time on a 227-token LGBU prompt than
/// with 32 here, the same bits).
const TILE_TOKENS: usize = 128;

/// A quantized matrix product `x · Wᵀ` evaluated tile by tile (see the module docs).
#[derive(Clone)]
pub struct TiledMatMul {
    weight: Arc<QTensor>,
}

impl TiledMatMul {
    /// Wraps a quantized weight of shape (out, in).
    pub fn new(weight: QTensor) -> TiledMatMul {
        TiledMatMul::shared(Arc::new(weight))
    }

    /// Wraps a quantized weight of shape (out, in) that something else also holds.
    pub fn shared(weight: Arc<QTensor>) -> TiledMatMul {
        TiledMatMul { weight }
    }

    fn tiled<T: kernels::PlainBlock>(
        &self,
        (m, k, n): (usize, usize, usize),
        lhs: &[f32],
        (quantize, kernel): (Quantizer<T>, Kernel<T>),
    ) -> Result<Vec<f32>> {
        let blocks = k.div_ceil(T::BLCK_SIZE);
        let weights = typed_blocks::<T>(&self.weight, n * blocks)?;
        let mut quant = vec![T::VecDotType::zeros(); m * blocks];
        for (row, out) in lhs.chunks_exact(k).zip(quant.chunks_exact_mut(blocks)) {
            quantize(row, out);
        }
        let rows = match kernel {
            Kernel::Rows(rows) => rows,
            Kernel::Whole(product) => return Ok(product(weights, blocks, &quant)),
        };
        // Column-major tiles (one weight row's outputs for every token together), so
        // that the parallel loop owns disjoint slices; transposed at the end.
        let mut by_col = vec![0f32; n * m];
        by_rows(weights, blocks, &quant, &mut by_col, rows);
        Ok(transposed(&by_col, m, n))
    }
}

/// The row-major `m × n` transpose of `by_col` (`n × m`), a tile of [`TILE_ROWS`]
/// columns at a time, so that each token's outputs are written as runs.
fn transposed(by_col: &[f32], m: usize, n: usize) -> Vec<f32> {
    let mut dst = vec![0f32; m * n];
    for (tile, cols) in by_col.chunks(TILE_ROWS * m).enumerate() {
        let first = tile * TILE_ROWS;
        for (t, run) in dst.chunks_exact_mut(n).enumerate() {
            for (k, d) in run[first..first + cols.len() / m].iter_mut().enumerate() {
                *d = cols[k * m + t];
            }
        }
    }
    dst
}

/// `by_col[r · m + t]`, row `r`'s product with token `t`, tile by tile: [`TILE_ROWS`]
/// rows in parallel, [`TILE_TOKENS`] tokens at a time.
fn by_rows<T: GgmlType>(
    weights: &[T],
    blocks: usize,
    quant: &[T::VecDotType],
    by_col: &mut [f32],
    kernel: RowKernel<T>,
) {
    let m = quant.len() / blocks;
    by_col
        .par_chunks_mut(TILE_ROWS * m)
        .enumerate()
        .for_each(|(tile, out)| {
            let first = tile * TILE_ROWS;
            let cols = out.len() / m;
            for t0 in (0..m).step_by(TILE_TOKENS) {
                let t1 = (t0 + TILE_TOKENS).min(m);
                let xs: Vec<&[T::VecDotType]> = (t0..t1)
                    .map(|t| &quant[t * blocks..(t + 1) * blocks])
                    .collect();
                let w = &weights[first * blocks..(first + cols) * blocks];
                kernel(w, blocks, &xs, &mut out[t0..], m);
            }
        });
}

/// How a product's dot products are computed: by a row kernel over tiles
/// ([`by_rows`]), or by a kernel that takes the whole product ([`WholeKernel`]).
enum Kernel<T: GgmlType> {
    Rows(RowKernel<T>),
    Whole(WholeKernel<T>),
}

/// A kernel of a whole product: the weights, their blocks per row and every token's
/// quantized activations to the row-major output (`[t · n + r]`).
type WholeKernel<T> = fn(&[T], usize, &[<T as GgmlType>::VecDotType]) -> Vec<f32>;

use kernels::RowKernel;

/// candle's `vec_dot`, row by row and token by token.
fn candle_row<T: GgmlType>(
    w: &[T],
    blocks: usize,
    xs: &[&[T::VecDotType]],
    out: &mut [f32],
    stride: usize,
) {
    for (r, row) in w.chunks_exact(blocks).enumerate() {
        for (x, o) in xs.iter().zip(&mut out[r * stride..]) {
            *o = T::vec_dot(blocks * T::BLCK_SIZE, row, x);
        }
    }
}

/// Tokens from which unpacking a weight row once for all of them (`quant_kernels`)
/// pays: fewer (generation's one) are dotted straight from the packed blocks.
const VNNI_MIN_TOKENS: usize = 4;

/// Quantizes one token's activations for a weight type's dot products.
type Quantizer<T> = fn(&[f32], &mut [<T as GgmlType>::VecDotType]);

/// The K-quant kernels (activations quantized to Q8_K) for `m` tokens: the AVX-512
/// VNNI ones where the CPU has them (the same bits as candle's, tested: `packed` below
/// [`VNNI_MIN_TOKENS`] tokens, `rows` from there on, or `whole` where the CPU also
/// has AMX), else candle's.
fn k_kernels<T: GgmlType<VecDotType = BlockQ8K>>(
    m: usize,
    [packed, rows]: [RowKernel<T>; 2],
    whole: WholeKernel<T>,
) -> (Quantizer<T>, Kernel<T>) {
    if !kernels::vnni_available() {
        (BlockQ8K::from_float, Kernel::Rows(candle_row::<T>))
    } else if m < VNNI_MIN_TOKENS {
        (kernels::q8k_quantize, Kernel::Rows(packed))
    } else if kernels::amx_available() {
        (kernels::q8k_quantize, Kernel::Whole(whole))
    } else {
        (kernels::q8k_quantize, Kernel::Rows(rows))
    }
}

/// The Q4_1 kernels: `quant_kernels`' Q4_1 kernel where the CPU has AVX-512 VNNI (the same bits as
/// candle's scalar kernel, tested), else candle's.
fn q4_1_kernels() -> (Quantizer<BlockQ4_1>, Kernel<BlockQ4_1>) {
    if kernels::vnni_available() {
        (kernels::q8_1_quantize, Kernel::Whole(kernels::q4_1_product))
    } else {
        candle_kernels()
    }
}

/// candle's kernels for weight type `T`.
fn candle_kernels<T: GgmlType>() -> (Quantizer<T>, Kernel<T>) {
    (T::VecDotType::from_float, Kernel::Rows(candle_row::<T>))
}

/// The weight's blocks as a typed slice.
fn typed_blocks<T: kernels::PlainBlock>(weight: &QTensor, count: usize) -> Result<&[T]> {
    let data = match weight.data()? {
        std::borrow::Cow::Borrowed(d) => d,
        std::borrow::Cow::Owned(_) => candle_core::bail!("quantized weight is not on the CPU"),
    };
    match kernels::blocks_of::<T>(data, count) {
        Some(blocks) => Ok(blocks),
        None => candle_core::bail!(
            "quantized weight of {} bytes is not {count} {:?} blocks",
            data.len(),
            T::DTYPE
        ),
    }
}

impl candle_core::CustomOp1 for TiledMatMul {
    fn name(&self) -> &'static str {
        "tiled-qmatmul"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> Result<(CpuStorage, Shape)> {
        let (n, k) = self.weight.shape().dims2()?;
        let mut dims = layout.shape().dims().to_vec();
        if !layout.is_contiguous() || dims.pop() != Some(k) {
            candle_core::bail!("tiled matmul: input {layout:?} is not contiguous (…, {k})");
        }
        dims.push(n);
        let shape = Shape::from(dims);
        let m = shape.elem_count() / n;
        let start = layout.start_offset();
        let lhs = &storage.as_slice::<f32>()?[start..start + m * k];
        let mkn = (m, k, n);
        let dst = match self.weight.dtype() {
            GgmlDType::Q4_0 => self.tiled::<BlockQ4_0>(mkn, lhs, candle_kernels()),
            GgmlDType::Q4_1 => self.tiled::<BlockQ4_1>(mkn, lhs, q4_1_kernels()),
            GgmlDType::Q5_0 => self.tiled::<BlockQ5_0>(mkn, lhs, candle_kernels()),
            GgmlDType::Q5_1 => self.tiled::<BlockQ5_1>(mkn, lhs, candle_kernels()),
            GgmlDType::Q8_0 => self.tiled::<BlockQ8_0>(mkn, lhs, candle_kernels()),
            GgmlDType::Q2K => self.tiled::<BlockQ2K>(mkn, lhs, candle_kernels()),
            GgmlDType::Q3K => self.tiled::<BlockQ3K>(mkn, lhs, candle_kernels()),
            GgmlDType::Q4K => self.tiled::<BlockQ4K>(
                mkn,
                lhs,
                k_kernels(
                    m,
                    [kernels::q4k_packed_rows, kernels::q4k_rows],
                    kernels::q4k_amx_product,
                ),
            ),
            GgmlDType::Q5K => self.tiled::<BlockQ5K>(mkn, lhs, candle_kernels()),
            GgmlDType::Q6K => self.tiled::<BlockQ6K>(
                mkn,
                lhs,
                k_kernels(
                    m,
                    [kernels::q6k_packed_rows, kernels::q6k_rows],
                    kernels::q6k_amx_product,
                ),
            ),
            GgmlDType::Q8K => self.tiled::<BlockQ8K>(mkn, lhs, candle_kernels()),
            other => candle_core::bail!("tiled matmul: {other:?} weights are not tiled"),
        }?;
        Ok((CpuStorage::F32(dst), shape))
    }
}

/// A linear layer without bias: tiled for quantized weights, candle's dense product
/// for float ones.
#[derive(Clone)]
enum Linear {
    Tiled(TiledMatMul),
    Dense(QMatMul),
}

impl Linear {
    fn new(weight: QTensor) -> Result<Linear> {
        Linear::shared(Arc::new(weight))
    }

    fn shared(weight: Arc<QTensor>) -> Result<Linear> {
        Ok(match weight.dtype() {
            GgmlDType::F32 | GgmlDType::F16 | GgmlDType::BF16 => {
                Linear::Dense(QMatMul::from_arc(weight)?)
            }
            _ => Linear::Tiled(TiledMatMul::shared(weight)),
        })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        match self {
            Linear::Tiled(t) => x.apply_op1_no_bwd(t),
            Linear::Dense(d) => d.forward(x),
        }
    }
}

/// The token embedding, kept quantized: a lookup dequantizes the rows of its tokens
/// only (the same bits as dequantizing the whole table, which for Qwen2.5-1.5B would
/// hold 0.9 GB of floats), and a tied output layer shares the weight.
struct TokenEmbedding {
    weight: Arc<QTensor>,
    hidden: usize,
}

impl TokenEmbedding {
    fn new(weight: QTensor) -> Result<TokenEmbedding> {
        let (_, hidden) = weight.shape().dims2()?;
        if !hidden.is_multiple_of(weight.dtype().block_size()) {
            candle_core::bail!("token embedding rows of {hidden} do not fill whole blocks");
        }
        Ok(TokenEmbedding {
            weight: Arc::new(weight),
            hidden,
        })
    }

    /// The embeddings of `ids`, shape `ids.dims()` then the hidden size.
    fn forward(&self, ids: &Tensor) -> Result<Tensor> {
        let mut dims = ids.dims().to_vec();
        dims.push(self.hidden);
        let ids = ids.flatten_all()?.to_vec1::<u32>()?;
        let data = self.weight.data()?;
        let rows = self.weight.shape().dims2()?.0;
        let row = data.len() / rows;
        let mut bytes = Vec::with_capacity(ids.len() * row);
        for &id in &ids {
            let at = id as usize * row;
            match data.get(at..at + row) {
                Some(r) => bytes.extend_from_slice(r),
                None => candle_core::bail!("token {id} is outside the embedding's {rows} rows"),
            }
        }
        let device = self.weight.device();
        // Borrowed: candle 0.9.2's `from_data` copies the blocks out of a borrowed
        // buffer, but reads an owned one after dropping it (candle PR #3493).
        let storage = QStorage::from_data(Cow::Borrowed(&bytes), &device, self.weight.dtype())?;
        QTensor::new(storage, (ids.len(), self.hidden))?
            .dequantize(&device)?
            .reshape(dims)
    }
}

struct Layer {
    wq: Linear,
    wk: Linear,
    wv: Linear,
    wo: Linear,
    biases: Option<[Tensor; 3]>,
    attn_norm: RmsNorm,
    ffn_norm: RmsNorm,
    gate: Linear,
    down: Linear,
    up: Linear,
    kv: Option<(Tensor, Tensor)>,
}

/// Shapes shared by every layer.
struct Dims {
    heads: usize,
    kv_heads: usize,
    head_dim: usize,
}

/// A supported `general.architecture`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arch {
    /// Qwen2: biased query, key and value projections; halves rotated.
    Qwen2,
    /// Llama (and SmolLM2, Mistral without sliding windows…): no biases; neighbours
    /// rotated.
    Llama,
}

impl Arch {
    /// The architecture of a GGUF `general.architecture` value.
    pub fn from_name(name: &str) -> Option<Arch> {
        match name {
            "qwen2" => Some(Arch::Qwen2),
            "llama" => Some(Arch::Llama),
            _ => None,
        }
    }

    /// Its name, the prefix of its metadata keys.
    pub fn name(self) -> &'static str {
        match self {
            Arch::Qwen2 => "qwen2",
            Arch::Llama => "llama",
        }
    }
}

/// The keys and values of every layer, as a model held them.
#[derive(Clone)]
pub struct KvCache(Vec<Option<(Tensor, Tensor)>>);

/// A quantized model with its key/value cache.
pub struct Decoder {
    embed: TokenEmbedding,
    layers: Vec<Layer>,
    norm: RmsNorm,
    output: Linear,
    dims: Dims,
    cos: Tensor,
    sin: Tensor,
    interleaved: bool,
    neg_inf: Tensor,
    masks: HashMap<(usize, usize), Tensor>,
}

impl Layer {
    /// Reads a block's weights (`t` gives its tensors by the name after `blk.N.`).
    fn read(
        arch: Arch,
        eps: f64,
        device: &Device,
        t: &mut dyn FnMut(&str) -> Result<QTensor>,
    ) -> Result<Layer> {
        let biases = match arch {
            Arch::Qwen2 => Some([
                t("attn_q.bias")?.dequantize(device)?,
                t("attn_k.bias")?.dequantize(device)?,
                t("attn_v.bias")?.dequantize(device)?,
            ]),
            Arch::Llama => None,
        };
        Ok(Layer {
            wq: Linear::new(t("attn_q.weight")?)?,
            wk: Linear::new(t("attn_k.weight")?)?,
            wv: Linear::new(t("attn_v.weight")?)?,
            wo: Linear::new(t("attn_output.weight")?)?,
            biases,
            attn_norm: RmsNorm::from_qtensor(t("attn_norm.weight")?, eps)?,
            ffn_norm: RmsNorm::from_qtensor(t("ffn_norm.weight")?, eps)?,
            gate: Linear::new(t("ffn_gate.weight")?)?,
            down: Linear::new(t("ffn_down.weight")?)?,
            up: Linear::new(t("ffn_up.weight")?)?,
            kv: None,
        })
    }
}

/// The largest context whose rotary tables are built (positions beyond it are an
/// error): 128 Ki tokens, 64 MB of tables for heads of 128.
pub const MAX_CONTEXT: usize = 1 << 17;

/// Checks a model's header dimensions before anything is allocated from them: a
/// file with zero heads, an embedding its heads do not divide, or an absurd context
/// is refused rather than divided by zero or allocated.
fn check_dims(
    heads: usize,
    kv_heads: usize,
    hidden: usize,
    blocks: usize,
    context: usize,
    eps: f64,
) -> Result<()> {
    let why = if heads == 0 || kv_heads == 0 || !heads.is_multiple_of(kv_heads) {
        format!("{heads} attention heads and {kv_heads} key-value heads")
    } else if hidden == 0
        || hidden > 1 << 16
        || !hidden.is_multiple_of(heads)
        || !(hidden / heads).is_multiple_of(2)
    {
        format!("an embedding of {hidden} over {heads} heads")
    } else if blocks == 0 || blocks > 1024 {
        format!("{blocks} blocks")
    } else if context == 0 || context > MAX_CONTEXT {
        format!("a context of {context} tokens (at most {MAX_CONTEXT} are supported)")
    } else if !(eps.is_finite() && eps > 0.0) {
        format!("a norm epsilon of {eps}")
    } else {
        return Ok(());
    };
    candle_core::bail!("the model's header gives {why}")
}

impl Decoder {
    /// Reads a model of architecture `arch` from a GGUF file's content.
    pub fn from_gguf<R: std::io::Seek + std::io::Read>(
        arch: Arch,
        ct: gguf_file::Content,
        reader: &mut R,
        device: &Device,
    ) -> Result<Decoder> {
        let md = |key: &str| {
            let key = format!("{}.{key}", arch.name());
            match ct.metadata.get(&key) {
                Some(v) => Ok(v),
                None => candle_core::bail!("cannot find {key} in metadata"),
            }
        };
        let heads = md("attention.head_count")?.to_u32()? as usize;
        let kv_heads = md("attention.head_count_kv")?.to_u32()? as usize;
        let hidden = md("embedding_length")?.to_u32()? as usize;
        let context = md("context_length")?.to_u32()? as usize;
        let blocks = md("block_count")?.to_u32()? as usize;
        let eps = md("attention.layer_norm_rms_epsilon")?.to_f32()? as f64;
        let base = md("rope.freq_base")
            .and_then(|m| m.to_f32())
            .unwrap_or(10000.0);
        check_dims(heads, kv_heads, hidden, blocks, context, eps)?;
        let head_dim = hidden / heads;
        let rope_dim = match arch {
            Arch::Qwen2 => head_dim,
            Arch::Llama => md("rope.dimension_count")?.to_u32()? as usize,
        };
        if rope_dim == 0 || rope_dim > head_dim || !rope_dim.is_multiple_of(2) {
            candle_core::bail!("rope dimension {rope_dim} for heads of {head_dim}");
        }
        let mut tensor = |name: &str| ct.tensor(reader, name, device);
        let embed = TokenEmbedding::new(tensor("token_embd.weight")?)?;
        if embed.hidden != hidden {
            candle_core::bail!(
                "token embedding rows of {} for a model of {hidden}",
                embed.hidden
            );
        }
        let norm = RmsNorm::from_qtensor(tensor("output_norm.weight")?, eps)?;
        let output = match tensor("output.weight") {
            Ok(w) => Linear::new(w)?,
            Err(_) => Linear::shared(embed.weight.clone())?,
        };
        let layers = (0..blocks)
            .map(|i| {
                Layer::read(arch, eps, device, &mut |part| {
                    tensor(&format!("blk.{i}.{part}"))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let (cos, sin) = rotary_tables(rope_dim, base, context, device)?;
        Ok(Decoder {
            embed,
            layers,
            norm,
            output,
            dims: Dims {
                heads,
                kv_heads,
                head_dim,
            },
            cos,
            sin,
            interleaved: arch == Arch::Llama,
            neg_inf: Tensor::new(f32::NEG_INFINITY, device)?,
            masks: HashMap::new(),
        })
    }

    /// The causal mask of `seq` new tokens after `past` cached ones (1 = hidden).
    fn mask(&mut self, seq: usize, past: usize, device: &Device) -> Result<Tensor> {
        if let Some(m) = self.masks.get(&(seq, past)) {
            return Ok(m.clone());
        }
        let total = past + seq;
        let m: Vec<u8> = (0..seq)
            .flat_map(|i| (0..total).map(move |j| u8::from(j > i + past)))
            .collect();
        let m = Tensor::from_slice(&m, (seq, total), device)?;
        self.masks.insert((seq, past), m.clone());
        Ok(m)
    }

    /// The most positions its rotary tables hold (the file's context length).
    pub fn context(&self) -> usize {
        self.cos.dims()[0]
    }

    /// The cached keys and values (shared, not copied: later passes replace them
    /// rather than write into them).
    pub fn kv_cache(&self) -> KvCache {
        KvCache(self.layers.iter().map(|l| l.kv.clone()).collect())
    }

    /// Makes `kv` (from [`Decoder::kv_cache`]) the cached keys and values.
    pub fn set_kv_cache(&mut self, kv: KvCache) {
        for (layer, kv) in self.layers.iter_mut().zip(kv.0) {
            layer.kv = kv;
        }
    }

    /// Forgets the cached keys and values past the first `len` positions, so that
    /// the next [`Decoder::forward`] at position `len` continues that prefix.
    pub fn truncate_cache(&mut self, len: usize) -> Result<()> {
        for layer in &mut self.layers {
            if let Some((k, v)) = &layer.kv {
                let keep = len.min(k.dim(2)?);
                layer.kv = Some((k.narrow(2, 0, keep)?, v.narrow(2, 0, keep)?));
            }
        }
        Ok(())
    }

    /// Logits of the token after `x` (shape (1, seq)), the first token at position
    /// `pos`; position 0 starts a new sequence, any other continues the cached one.
    pub fn forward(&mut self, x: &Tensor, pos: usize) -> Result<Tensor> {
        let (_, seq) = x.dims2()?;
        let mask = if seq == 1 {
            None
        } else {
            Some(self.mask(seq, pos, x.device())?)
        };
        let mut h = self.embed.forward(x)?;
        let rope = Rope {
            cos: self.cos.narrow(0, pos, seq)?,
            sin: self.sin.narrow(0, pos, seq)?,
            interleaved: self.interleaved,
        };
        for layer in &mut self.layers {
            let residual = &h;
            let x = layer.attn_norm.forward(&h)?;
            let attn = layer.attention(&x, mask.as_ref(), pos, &self.dims, &rope, &self.neg_inf)?;
            let x = (attn + residual)?;
            let residual = &x;
            let y = layer.mlp(&layer.ffn_norm.forward(&x)?)?;
            h = (y + residual)?;
        }
        let x = self.norm.forward(&h)?;
        self.output.forward(&x.i((.., seq - 1, ..))?)
    }
}

/// The rotary tables of the positions being run, and which pairs they rotate.
struct Rope {
    cos: Tensor,
    sin: Tensor,
    interleaved: bool,
}

impl Rope {
    fn apply(&self, x: &Tensor) -> Result<Tensor> {
        let x = x.contiguous()?;
        if self.interleaved {
            candle_nn::rotary_emb::rope_i(&x, &self.cos, &self.sin)
        } else {
            candle_nn::rotary_emb::rope(&x, &self.cos, &self.sin)
        }
    }
}

impl Layer {
    fn mlp(&self, x: &Tensor) -> Result<Tensor> {
        let g = self.gate.forward(x)?;
        let u = self.up.forward(x)?;
        self.down.forward(&(candle_nn::ops::silu(&g)? * u)?)
    }

    fn heads(x: Tensor, b: usize, seq: usize, heads: usize, dim: usize) -> Result<Tensor> {
        x.reshape((b, seq, heads, dim))?
            .transpose(1, 2)?
            .contiguous()
    }

    fn attention(
        &mut self,
        x: &Tensor,
        mask: Option<&Tensor>,
        pos: usize,
        d: &Dims,
        rope: &Rope,
        neg_inf: &Tensor,
    ) -> Result<Tensor> {
        let (b, seq, hidden) = x.dims3()?;
        let (mut q, mut k, mut v) = (
            self.wq.forward(x)?,
            self.wk.forward(x)?,
            self.wv.forward(x)?,
        );
        if let Some([bq, bk, bv]) = &self.biases {
            (q, k, v) = (
                q.broadcast_add(bq)?,
                k.broadcast_add(bk)?,
                v.broadcast_add(bv)?,
            );
        }
        let q = rope.apply(&Self::heads(q, b, seq, d.heads, d.head_dim)?)?;
        let k = rope.apply(&Self::heads(k, b, seq, d.kv_heads, d.head_dim)?)?;
        let v = Self::heads(v, b, seq, d.kv_heads, d.head_dim)?;
        let (k, v) = match (&self.kv, pos) {
            (Some((kc, vc)), p) if p > 0 => {
                (Tensor::cat(&[kc, &k], 2)?, Tensor::cat(&[vc, &v], 2)?)
            }
            _ => (k, v),
        };
        self.kv = Some((k.clone(), v.clone()));
        let k = repeat_kv(k, d.heads / d.kv_heads)?;
        let v = repeat_kv(v, d.heads / d.kv_heads)?;
        let att = (q.matmul(&k.t()?)? / (d.head_dim as f64).sqrt())?;
        let att = match mask {
            None => att,
            Some(m) => {
                let m = m.broadcast_as(att.shape())?;
                m.where_cond(&neg_inf.broadcast_as(att.shape().dims())?, &att)?
            }
        };
        let att = candle_nn::ops::softmax_last_dim(&att)?;
        let y = att.matmul(&v.contiguous()?)?;
        let y = y.transpose(1, 2)?.reshape(&[b, seq, hidden])?;
        self.wo.forward(&y)
    }
}

fn rotary_tables(
    dim: usize,
    base: f32,
    context: usize,
    device: &Device,
) -> Result<(Tensor, Tensor)> {
    let theta: Vec<f32> = (0..dim)
        .step_by(2)
        .map(|i| 1.0 / base.powf(i as f32 / dim as f32))
        .collect();
    let theta = Tensor::new(theta.as_slice(), device)?;
    let angles = Tensor::arange(0, context as u32, device)?
        .to_dtype(DType::F32)?
        .reshape((context, 1))?
        .matmul(&theta.reshape((1, theta.elem_count()))?)?;
    Ok((angles.cos()?, angles.sin()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_embedding_rows_are_the_dequantized_table_rows_bit_for_bit() {
        let dev = Device::Cpu;
        let table = (Tensor::arange(0f32, 7.0 * 512.0, &dev).unwrap() * 0.37)
            .and_then(|t| t.sin()?.reshape((7, 512)))
            .unwrap();
        for dtype in [
            GgmlDType::Q4K,
            GgmlDType::Q6K,
            GgmlDType::Q8_0,
            GgmlDType::F32,
        ] {
            let q = QTensor::quantize(&table, dtype).unwrap();
            let full = q.dequantize(&dev).unwrap();
            let embed = TokenEmbedding::new(q).unwrap();
            let ids = Tensor::new(&[[3u32, 0, 6, 3]], &dev).unwrap();
            let got = embed.forward(&ids).unwrap();
            assert_eq!(got.dims(), [1, 4, 512]);
            let want = full.index_select(&ids.flatten_all().unwrap(), 0).unwrap();
            let bits = |t: &Tensor| -> Vec<u32> {
                let v: Vec<f32> = t.flatten_all().unwrap().to_vec1().unwrap();
                v.into_iter().map(f32::to_bits).collect()
            };
            assert_eq!(bits(&got), bits(&want), "{dtype:?}");
            let outside = Tensor::new(&[[7u32]], &dev).unwrap();
            let e = embed.forward(&outside).unwrap_err().to_string();
            assert!(e.contains("token 7 is outside"), "{e}");
        }
    }
}
