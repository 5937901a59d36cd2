//! Accuracy of a model's priors on a multiple-choice question set: letter MCQA in one
//! pass (raw, the paper's method) and after rotation debiasing, cloze scoring, and the
//! histogram of the letters the raw questions picked (position bias).

use crate::prior::{self, PriorMethod, PriorParams};
use crate::{LanguageModel, LlmError};
use serde::{Deserialize, Serialize};

/// A question with a known answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Question {
    /// The object asked about.
    pub object: String,
    /// For a surface question, the room; none for a room question.
    pub room: Option<String>,
    /// The options, in the order shown.
    pub options: Vec<String>,
    /// Index of the right option.
    pub answer: usize,
}

/// Results of [`evaluate`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Questions asked.
    pub questions: usize,
    /// Right in one pass.
    pub raw_correct: usize,
    /// Right after rotation debiasing.
    pub debiased_correct: usize,
    /// Right by cloze scoring (none when the backend cannot score continuations).
    pub cloze_correct: Option<usize>,
    /// How often each letter was the raw answer (A first).
    pub raw_letters: Vec<usize>,
}

fn ask(
    model: &mut dyn LanguageModel,
    q: &Question,
    params: &PriorParams,
) -> Result<prior::Prior, LlmError> {
    match &q.room {
        Some(room) => prior::surface_prior(model, &q.object, room, &q.options, params),
        None => prior::room_prior(model, &q.object, &q.options, params),
    }
}

/// Asks every question; `rotations` as in [`PriorParams`]; `progress` is called after
/// each question.
pub fn evaluate(
    model: &mut dyn LanguageModel,
    questions: &[Question],
    rotations: usize,
    with_cloze: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<EvalReport, LlmError> {
    let width = questions.iter().map(|q| q.options.len()).max().unwrap_or(0);
    let mut r = EvalReport {
        questions: questions.len(),
        raw_letters: vec![0; width],
        cloze_correct: with_cloze.then_some(0),
        ..EvalReport::default()
    };
    let mcqa = PriorParams {
        rotations,
        ..PriorParams::default()
    };
    let cloze = PriorParams {
        method: PriorMethod::Cloze,
        ..PriorParams::default()
    };
    for (i, q) in questions.iter().enumerate() {
        let p = ask(model, q, &mcqa)?;
        let raw_best = p.argmax_positions[0];
        r.raw_letters[raw_best] += 1;
        r.raw_correct += usize::from(raw_best == q.answer);
        r.debiased_correct += usize::from(p.best() == q.answer);
        if let Some(c) = r.cloze_correct.as_mut() {
            *c += usize::from(ask(model, q, &cloze)?.best() == q.answer);
        }
        progress(i + 1);
    }
    Ok(r)
}
