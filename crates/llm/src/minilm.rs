//! Sentence embeddings with all-MiniLM-L6-v2 (BERT, mean pooling over the attention
//! mask, L2-normalised), from `model.safetensors`, `config.json` and `tokenizer.json`
//! in one folder, on candle.

use crate::{Embedder, LlmError};
use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::bert::{BertModel, Config};
use std::path::Path;
use tokenizers::{PaddingParams, Tokenizer, TruncationParams};

/// The MiniLM embedder.
pub struct MiniLm {
    model: BertModel,
    tokenizer: Tokenizer,
    id: String,
    device: Device,
}

impl MiniLm {
    /// Loads the model folder (`models/all-MiniLM-L6-v2` after `scripts/fetch-models`).
    pub fn load(dir: &Path) -> Result<MiniLm, LlmError> {
        let weights = dir.join("model.safetensors");
        if !weights.exists() {
            return Err(LlmError::MissingModel {
                path: weights.display().to_string(),
                fetch: "scripts/fetch-models minilm".into(),
            });
        }
        let err = |m: String| LlmError::Model {
            model: dir.display().to_string(),
            message: m,
        };
        let config: Config = serde_json::from_str(
            &std::fs::read_to_string(dir.join("config.json")).map_err(|e| err(e.to_string()))?,
        )
        .map_err(|e| err(format!("config.json: {e}")))?;
        let mut tokenizer =
            Tokenizer::from_file(dir.join("tokenizer.json")).map_err(|e| err(e.to_string()))?;
        tokenizer.with_padding(Some(PaddingParams::default()));
        tokenizer
            .with_truncation(Some(TruncationParams {
                max_length: 256,
                ..TruncationParams::default()
            }))
            .map_err(|e| err(e.to_string()))?;
        let device = Device::Cpu;
        // Read into memory rather than mapped: this crate forbids unsafe code.
        let bytes = std::fs::read(&weights).map_err(|e| err(e.to_string()))?;
        let vb = VarBuilder::from_buffered_safetensors(bytes, DType::F32, &device)
            .map_err(|e| err(e.to_string()))?;
        let model = BertModel::load(vb, &config).map_err(|e| err(e.to_string()))?;
        let sha = crate::embedded::file_sha256(&weights).map_err(|e| err(e.to_string()))?;
        Ok(MiniLm {
            model,
            tokenizer,
            id: format!("minilm:sha256:{sha}"),
            device,
        })
    }

    fn run(&self, texts: &[String]) -> candle_core::Result<Vec<Vec<f32>>> {
        let enc = self
            .tokenizer
            .encode_batch(texts.to_vec(), true)
            .map_err(candle_core::Error::msg)?;
        let ids: Vec<Tensor> = enc
            .iter()
            .map(|e| Tensor::new(e.get_ids(), &self.device))
            .collect::<Result<_, _>>()?;
        let mask: Vec<Tensor> = enc
            .iter()
            .map(|e| Tensor::new(e.get_attention_mask(), &self.device))
            .collect::<Result<_, _>>()?;
        let ids = Tensor::stack(&ids, 0)?;
        let mask = Tensor::stack(&mask, 0)?;
        let types = ids.zeros_like()?;
        let out = self.model.forward(&ids, &types, Some(&mask))?;
        let m = mask.to_dtype(DType::F32)?.unsqueeze(2)?;
        let summed = out.broadcast_mul(&m)?.sum(1)?;
        let counts = m.sum(1)?;
        let mean = summed.broadcast_div(&counts)?;
        let norm = mean.sqr()?.sum_keepdim(1)?.sqrt()?;
        mean.broadcast_div(&norm)?.to_vec2::<f32>()
    }
}

impl Embedder for MiniLm {
    fn model_id(&self) -> String {
        self.id.clone()
    }

    fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
        if texts.is_empty() {
            return Ok(Vec::new());
        }
        self.run(texts).map_err(|e| LlmError::Model {
            model: self.id.clone(),
            message: e.to_string(),
        })
    }
}
