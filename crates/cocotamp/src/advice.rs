//! What a language model contributes to an episode, asked before it starts.

use crate::method::{Method, PriorSource};
use crate::priors::{calibrate, llm_priors, similarities};
use crate::Error;
use agent::executive::Priors;
use llm::LanguageModel;
use std::collections::BTreeMap;
use std::time::Instant;
use world::Household;

/// What the language model contributes to an episode: priors and co-location strengths.
#[derive(Clone, Debug, Default)]
pub struct Advice {
    /// MCQA priors (for methods with an LLM prior).
    pub priors: Option<Priors>,
    /// Cloze priors (for methods with an LLM prior read by cloze).
    pub cloze_priors: Option<Priors>,
    /// Co-location strength per object (for methods with the co-model).
    pub strength: BTreeMap<String, f64>,
    /// The co-location calibration used (for methods with the co-model).
    pub colocation: Option<experiments::Colocation>,
    /// Seconds it took.
    pub llm_time: f64,
    /// The model's id.
    pub model: Option<String>,
}

/// Asks the language model what `methods` need about `h`, with the co-location
/// calibration `colocation` (computed for the embedder if none).
///
/// `reading` is how the `mcqa` methods read their prior (the backend's `auto`:
/// [`crate::BackendSpec::resolve`]).
pub fn advise(
    h: &Household,
    methods: &[&Method],
    reading: llm::prior::PriorMethod,
    model: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
    colocation: Option<&experiments::Colocation>,
) -> Result<Advice, Error> {
    let t = Instant::now();
    let mut advice = Advice::default();
    if methods.iter().any(|m| m.prior == PriorSource::Llm) {
        advice.priors = Some(llm_priors(h, model, reading)?);
    }
    if methods.iter().any(|m| m.prior == PriorSource::LlmCloze) {
        advice.cloze_priors = Some(llm_priors(h, model, llm::prior::PriorMethod::Cloze)?);
    }
    if methods.iter().any(|m| m.colocation) {
        let c = match colocation {
            Some(c) => c.clone(),
            None => calibrate(model, embedder, &mut |_, _| {})?,
        };
        advice.strength = similarities(h, model, embedder, c.offset)?;
        advice.colocation = Some(c);
    }
    if methods.iter().any(|m| m.needs_llm()) {
        advice.model = Some(model.model_id());
    }
    advice.llm_time = t.elapsed().as_secs_f64();
    Ok(advice)
}
