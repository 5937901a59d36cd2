//! The embedded backend: a GGUF model (Qwen2 or Llama) run in-process on the CPU by
//! [`crate::decoder`] (candle's operations, our quantized products), with the
//! tokenizer built from the file's own metadata (or a `tokenizer.json` beside it) and
//! the file's own chat template.
//!
//! candle was chosen over llama.cpp bindings because it is pure Rust (no C++ build,
//! no AMX crash); BENCHMARKS.md compares the two on the same file.

use crate::decoder::{Arch, Decoder, KvCache};
use crate::reuse::PromptCache;
use crate::template::ChatTemplate;
use crate::tokenizer::{self, meta_str, meta_u32};
use crate::{Chat, Generation, LanguageModel, LlmError};
use candle_core::quantized::gguf_file;
use candle_core::{Device, Tensor};
use rand::{Rng, SeedableRng};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};
use tokenizers::Tokenizer;

/// A GGUF model on the CPU.
pub struct EmbeddedModel {
    weights: Decoder,
    tokenizer: Tokenizer,
    template: ChatTemplate,
    stop: Vec<u32>,
    name: String,
    sha256: String,
    pool: rayon::ThreadPool,
    device: Device,
    /// The tokens whose keys and values the model holds.
    cache: PromptCache,
    /// Earlier prompts' keys and values, most recent first (see [`PARKED`]).
    parked: Vec<(PromptCache, KvCache)>,
}

/// Earlier prompts whose keys and values are kept besides the model's own, so that a
/// prompt can start from whichever of them shares the longest reusable prefix with it
/// (LGBU asks two kinds of question by turns, each sharing more with the one of its
/// kind before). About 60 kB per token each for Qwen2.5-1.5B.
const PARKED: usize = 3;

/// Options of [`EmbeddedModel::load`].
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// CPU threads (on two shared cores one thread was fastest here).
    pub threads: usize,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { threads: 1 }
    }
}

impl EmbeddedModel {
    /// Loads a GGUF file (qwen2 or llama architecture).
    pub fn load(path: &Path, options: &LoadOptions) -> Result<EmbeddedModel, LlmError> {
        let err = |message: String| LlmError::Model {
            model: path.display().to_string(),
            message,
        };
        if !path.exists() {
            return Err(LlmError::MissingModel {
                path: path.display().to_string(),
                fetch: "scripts/fetch-models".into(),
            });
        }
        tracing::info!(path = %path.display(), "loading the language model");
        let mut file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
        let len = file.metadata().map_err(|e| err(e.to_string()))?.len();
        crate::gguf_check::check_header(&mut file, len)
            .map_err(|e| err(format!("not a usable GGUF file: {e}")))?;
        let ct = gguf_file::Content::read(&mut file)
            .map_err(|e| err(format!("not a GGUF file: {e}")))?;
        crate::gguf_check::check_tensors(&ct, len)
            .map_err(|e| err(format!("not a usable GGUF file: {e}")))?;
        // Hashed (and the hash remembered beside it) only once it is a usable file.
        let sha256 = file_sha256(path).map_err(|e| err(e.to_string()))?;
        let arch = meta_str(&ct, "general.architecture").unwrap_or_default();
        let tokenizer = match sibling_tokenizer(path) {
            Some(t) => {
                Tokenizer::from_file(&t).map_err(|e| err(format!("{}: {e}", t.display())))?
            }
            None => tokenizer::from_gguf(&ct).map_err(err)?,
        };
        let token = |key: &str| {
            meta_u32(&ct, key)
                .and_then(|id| tokenizer.id_to_token(id))
                .unwrap_or_default()
        };
        let (bos, eos) = (
            token("tokenizer.ggml.bos_token_id"),
            token("tokenizer.ggml.eos_token_id"),
        );
        let template =
            ChatTemplate::new(meta_str(&ct, "tokenizer.chat_template"), bos, eos.clone())
                .map_err(err)?;
        let mut stop: Vec<u32> = ["<|im_end|>", "<|endoftext|>", eos.as_str()]
            .iter()
            .filter_map(|t| tokenizer.token_to_id(t))
            .collect();
        stop.dedup();
        let name = meta_str(&ct, "general.name").unwrap_or_else(|| arch.clone());
        let device = Device::Cpu;
        let Some(kind) = Arch::from_name(&arch) else {
            return Err(err(format!(
                "architecture `{arch}` is not supported (qwen2 and llama are)"
            )));
        };
        let weights =
            Decoder::from_gguf(kind, ct, &mut file, &device).map_err(|e| err(e.to_string()))?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(options.threads.max(1))
            .build()
            .map_err(|e| err(e.to_string()))?;
        Ok(EmbeddedModel {
            weights,
            tokenizer,
            template,
            stop,
            name,
            sha256,
            pool,
            device,
            cache: PromptCache::default(),
            parked: Vec::new(),
        })
    }

    /// The model's name from its metadata.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The context length its file gives, tokens.
    pub fn context(&self) -> usize {
        self.weights.context()
    }

    /// The prompt's token ids.
    pub fn encode(&self, text: &str) -> Result<Vec<u32>, LlmError> {
        self.tokenizer
            .encode(text, false)
            .map(|e| e.get_ids().to_vec())
            .map_err(|e| self.err(format!("tokenizing: {e}")))
    }

    /// The text of token ids.
    pub fn decode(&self, ids: &[u32]) -> Result<String, LlmError> {
        self.tokenizer
            .decode(ids, true)
            .map_err(|e| self.err(format!("detokenizing: {e}")))
    }

    fn err(&self, message: String) -> LlmError {
        LlmError::Model {
            model: self.name.clone(),
            message,
        }
    }

    /// The token ids of `chat` rendered with the model's chat template.
    pub fn chat_ids(&self, chat: &Chat) -> Result<Vec<u32>, LlmError> {
        let text = self.template.render(chat).map_err(|e| self.err(e))?;
        self.encode(&text)
    }

    /// Log-softmax of the next-token logits after the whole of `prompt`, reusing the
    /// cached keys and values of the longest prefix it shares with the prompt before
    /// (the system prompt, a question's stem before its options) where that gives the
    /// same bits as running it from position 0 (see [`crate::reuse`]; tested), so an
    /// answer never depends on the questions asked before it.
    fn run_prompt(&mut self, prompt: &[u32]) -> Result<Vec<f32>, LlmError> {
        self.choose_cache(prompt);
        let shared = self.cache.reusable_prefix(prompt);
        let reuse = shared > 0;
        if reuse {
            self.weights
                .truncate_cache(shared)
                .map_err(|e| self.err(format!("key/value cache: {e}")))?;
        }
        self.cache.clear();
        let out = if reuse {
            self.forward(&prompt[shared..], shared)?
        } else {
            self.forward(prompt, 0)?
        };
        self.cache
            .ran_prompt(prompt, if reuse { shared } else { 0 });
        Ok(out)
    }

    /// Log-softmax of the next-token logits after one more token.
    fn feed(&mut self, token: u32, pos: usize) -> Result<Vec<f32>, LlmError> {
        let mut cache = std::mem::take(&mut self.cache);
        let out = self.forward(&[token], pos)?;
        cache.ran_token(token);
        self.cache = cache;
        Ok(out)
    }

    /// Log-softmax of the next-token logits after feeding `tokens` at `pos`. The
    /// callers take the cache's record out first and put back what the model then
    /// holds, so that a failed pass leaves nothing to reuse.
    fn forward(&mut self, tokens: &[u32], pos: usize) -> Result<Vec<f32>, LlmError> {
        let device = self.device.clone();
        let weights = &mut self.weights;
        let out = self.pool.install(|| -> candle_core::Result<Vec<f32>> {
            let x = Tensor::new(tokens, &device)?.unsqueeze(0)?;
            let logits = weights.forward(&x, pos)?.squeeze(0)?;
            let logits = logits.to_dtype(candle_core::DType::F32)?;
            candle_nn::ops::log_softmax(&logits, 0)?.to_vec1::<f32>()
        });
        out.map_err(|e| self.err(format!("forward pass: {e}")))
    }

    /// Makes the cached prompt with the longest reusable prefix of `prompt` (the
    /// model's own or a parked one) the model's own, and parks the one it held, which
    /// `prompt` is about to overwrite past that prefix.
    fn choose_cache(&mut self, prompt: &[u32]) {
        let own = self.weights.kv_cache();
        let here = self.cache.reusable_prefix(prompt);
        let best = (0..self.parked.len())
            .map(|i| (self.parked[i].0.reusable_prefix(prompt), i))
            .filter(|&(s, _)| s > here)
            .max_by_key(|&(s, i)| (s, std::cmp::Reverse(i)));
        let held = (self.cache.clone(), own);
        if let Some((_, i)) = best {
            let (cache, kv) = self.parked.remove(i);
            self.weights.set_kv_cache(kv);
            self.cache = cache.with_stats(self.cache.stats());
        }
        if !held.0.is_empty() {
            self.parked.insert(0, held);
            self.parked.truncate(PARKED);
        }
    }

    /// Log-probabilities of every next token after `chat`.
    pub fn next_token_distribution(&mut self, chat: &Chat) -> Result<Vec<f32>, LlmError> {
        let prompt = self.chat_ids(chat)?;
        self.run_prompt(&prompt)
    }

    /// Prompt tokens run so far, and how many of them started from the cache.
    pub fn reuse_stats(&self) -> crate::reuse::ReuseStats {
        self.cache.stats()
    }

    /// Forgets the cached prompt, so that the next query runs from position 0.
    pub fn clear_cache(&mut self) {
        self.cache.clear();
        self.parked.clear();
    }

    /// The text of one token.
    pub fn token_text(&self, id: u32) -> String {
        self.tokenizer.decode(&[id], false).unwrap_or_default()
    }

    /// The single token that `text` is, or an error naming it.
    fn single_token(&self, text: &str) -> Result<u32, LlmError> {
        let ids = self.encode(text)?;
        match ids[..] {
            [id] => Ok(id),
            _ => Err(self.err(format!(
                "candidate `{text}` is {} tokens, not one",
                ids.len()
            ))),
        }
    }
}

impl LanguageModel for EmbeddedModel {
    fn model_id(&self) -> String {
        id_of_hash(&self.sha256)
    }

    fn next_token_logprobs(
        &mut self,
        chat: &Chat,
        candidates: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        let ids: Vec<u32> = candidates
            .iter()
            .map(|c| self.single_token(c))
            .collect::<Result<_, _>>()?;
        let prompt = self.chat_ids(chat)?;
        let t = std::time::Instant::now();
        let lp = self.run_prompt(&prompt)?;
        tracing::debug!(
            prompt_tokens = prompt.len(),
            options = ids.len(),
            seconds = t.elapsed().as_secs_f64(),
            "next-token question answered"
        );
        Ok(ids.iter().map(|&i| lp[i as usize] as f64).collect())
    }

    fn continuation_logprobs(
        &mut self,
        chat: &Chat,
        continuations: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        let prompt_text = self.template.render(chat).map_err(|e| self.err(e))?;
        let prompt = self.encode(&prompt_text)?;
        // Tokenize prompt and continuation together so that merges across the
        // boundary match what the model saw in training, and score the tokens past
        // the part shared with the bare prompt. Each continuation's prompt part starts
        // from the keys and values of the one before where that gives the same bits.
        let mut all = Vec::with_capacity(continuations.len());
        for c in continuations {
            let ids = self.encode(&(prompt_text.clone() + c))?;
            let shared = prompt.iter().zip(&ids).take_while(|(a, b)| a == b).count();
            if shared == 0 || shared == ids.len() {
                return Err(self.err(format!("continuation `{c}` adds no tokens")));
            }
            all.push((ids, shared));
        }
        let mut out = Vec::with_capacity(all.len());
        for (ids, shared) in &all {
            let mut lp = self.run_prompt(&ids[..*shared])?;
            let mut total = 0.0;
            for (k, &tok) in ids[*shared..].iter().enumerate() {
                total += lp[tok as usize] as f64;
                if shared + k + 1 < ids.len() {
                    lp = self.feed(tok, shared + k)?;
                }
            }
            out.push(total);
        }
        Ok(out)
    }

    fn generate(&mut self, chat: &Chat, params: &Generation) -> Result<String, LlmError> {
        Ok(self.complete(chat, params)?.text)
    }
}

impl EmbeddedModel {
    /// Generates a continuation of `chat`, saying whether it ended at a stop token.
    pub fn complete(
        &mut self,
        chat: &Chat,
        params: &Generation,
    ) -> Result<crate::server::Completion, LlmError> {
        let prompt = self.chat_ids(chat)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.seed);
        let mut lp = self.run_prompt(&prompt)?;
        let mut out = Vec::new();
        let mut stopped = false;
        for k in 0..params.max_tokens {
            let tok = pick(&lp, params.temperature, &mut rng);
            if self.stop.contains(&tok) {
                stopped = true;
                break;
            }
            out.push(tok);
            if k + 1 < params.max_tokens {
                lp = self.feed(tok, prompt.len() + k)?;
            }
        }
        Ok(crate::server::Completion {
            text: self.decode(&out)?,
            tokens: out.len(),
            stopped,
        })
    }
}

/// Greedy (temperature 0) or sampled choice from log-probabilities.
fn pick(lp: &[f32], temperature: f64, rng: &mut rand_chacha::ChaCha8Rng) -> u32 {
    if temperature <= 0.0 {
        let mut best = 0;
        for (i, &v) in lp.iter().enumerate() {
            if v > lp[best] {
                best = i;
            }
        }
        return best as u32;
    }
    // Relative to the most likely token, so that a tiny temperature cannot underflow
    // every weight to 0 (the most likely one weighs 1).
    let top = lp.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    let w: Vec<f64> = lp
        .iter()
        .map(|&v| ((v as f64 - top) / temperature).exp())
        .collect();
    let total: f64 = w.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return pick(lp, 0.0, rng);
    }
    let mut u = rng.random_range(0.0..total);
    for (i, x) in w.iter().enumerate() {
        if u < *x {
            return i as u32;
        }
        u -= x;
    }
    (w.len() - 1) as u32
}

fn sibling_tokenizer(path: &Path) -> Option<PathBuf> {
    let t = path.with_file_name("tokenizer.json");
    t.exists().then_some(t)
}

/// The model id (cache key part) of the GGUF file at `path`, without loading it: what
/// [`LanguageModel::model_id`] of the loaded model returns.
pub fn model_id_of(path: &Path) -> std::io::Result<String> {
    Ok(id_of_hash(&file_sha256(path)?))
}

fn id_of_hash(sha256: &str) -> String {
    format!("embedded:sha256:{sha256}")
}

/// SHA-256 of a file, remembered in `<file>.sha256` (with its size and modification
/// time) so that large models are hashed once.
pub fn file_sha256(path: &Path) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    let stamp = format!(
        "{} {}",
        meta.len(),
        meta.modified()?
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    );
    let side = PathBuf::from(format!("{}.sha256", path.display()));
    if let Ok(text) = std::fs::read_to_string(&side) {
        if let Some((hash, s)) = text.trim().split_once(' ') {
            if s == stamp && hash.len() == 64 {
                return Ok(hash.to_string());
            }
        }
    }
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    let hash: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    // Best effort: a read-only models folder just means hashing again next time.
    let _ = std::fs::write(&side, format!("{hash} {stamp}\n"));
    Ok(hash)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_temperature_samples_the_likeliest_token_without_underflow() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let lp = [-30.0, -20.0, f32::NEG_INFINITY, -25.0];
        for t in [1e-3, 1e-9, 0.0] {
            assert_eq!(pick(&lp, t, &mut rng), 1);
        }
        let flat = [(0.5f32).ln(), (0.5f32).ln()];
        let picks: Vec<u32> = (0..64).map(|_| pick(&flat, 1.0, &mut rng)).collect();
        assert!(picks.contains(&0) && picks.contains(&1));
        assert_eq!(pick(&[f32::NAN, f32::NAN], 1.0, &mut rng), 0);
    }
}
