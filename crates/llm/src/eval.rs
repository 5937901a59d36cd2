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
    /// Mean probability the debiased MCQA prior puts on the right option: how much a
    /// planner is told, where `debiased_correct` only says which option is ranked first.
    #[serde(default)]
    pub debiased_mass: f64,
    /// Mean probability the cloze prior puts on the right option.
    #[serde(default)]
    pub cloze_mass: Option<f64>,
    /// How often each letter was the raw answer (A first).
    pub raw_letters: Vec<usize>,
}

impl std::fmt::Display for EvalReport {
    /// One line: raw, debiased and cloze accuracy, the raw letters' counts and the
    /// mean probability on the right option.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.questions;
        let pct = |k: usize| 100.0 * k as f64 / n.max(1) as f64;
        let letters: Vec<String> = self
            .raw_letters
            .iter()
            .enumerate()
            .map(|(i, k)| format!("{}:{k}", crate::prompts::letter(i)))
            .collect();
        let cloze = self
            .cloze_correct
            .map_or("-".into(), |c| format!("{c}/{n} ({:.0} %)", pct(c)));
        let cloze_mass = self.cloze_mass.map_or("-".into(), |m| format!("{m:.2}"));
        write!(
            f,
            "raw {}/{n} ({:.0} %)  debiased {}/{n} ({:.0} %)  cloze {cloze}  raw letters {}  mean p(right): debiased {:.2}, cloze {cloze_mass}",
            self.raw_correct,
            pct(self.raw_correct),
            self.debiased_correct,
            pct(self.debiased_correct),
            letters.join(" "),
            self.debiased_mass,
        )
    }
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
        cloze_mass: with_cloze.then_some(0.0),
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
        r.debiased_mass += p.probs[q.answer];
        if let (Some(c), Some(mass)) = (r.cloze_correct.as_mut(), r.cloze_mass.as_mut()) {
            let p = ask(model, q, &cloze)?;
            *c += usize::from(p.best() == q.answer);
            *mass += p.probs[q.answer];
        }
        progress(i + 1);
    }
    let n = questions.len().max(1) as f64;
    r.debiased_mass /= n;
    if let Some(m) = r.cloze_mass.as_mut() {
        *m /= n;
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Chat, Generation};

    #[test]
    fn a_report_reads_as_one_line() {
        let r = EvalReport {
            questions: 4,
            raw_correct: 1,
            debiased_correct: 3,
            cloze_correct: None,
            debiased_mass: 0.5,
            cloze_mass: None,
            raw_letters: vec![4, 0, 0, 0],
        };
        assert_eq!(
            r.to_string(),
            "raw 1/4 (25 %)  debiased 3/4 (75 %)  cloze -  raw letters A:4 B:0 C:0 D:0  mean p(right): debiased 0.50, cloze -"
        );
        let with_cloze = EvalReport {
            cloze_correct: Some(2),
            cloze_mass: Some(0.25),
            ..r
        };
        assert!(with_cloze.to_string().contains("cloze 2/4 (50 %)"));
        assert!(with_cloze.to_string().ends_with("cloze 0.25"));
    }

    /// Indifferent between letters, sure of " counter." in a cloze sentence: a fake
    /// model inside a unit test of the evaluation's bookkeeping.
    struct KnowsCounters;

    impl LanguageModel for KnowsCounters {
        fn model_id(&self) -> String {
            "knows-counters".into()
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![(0.5 / c.len() as f64).ln(); c.len()])
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(c.iter()
                .map(|s| if s.contains("counter") { -0.1 } else { -8.0 })
                .collect())
        }
        fn generate(&mut self, _: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(String::new())
        }
    }

    #[test]
    fn flat_letters_carry_no_mass_and_a_sure_cloze_carries_nearly_all() {
        let q = |answer: usize| {
            let mut options: Vec<String> = ["sink", "shelf", "table"].map(String::from).to_vec();
            options.insert(answer, "counter".into());
            Question {
                object: "toaster".into(),
                room: Some("kitchen".into()),
                options,
                answer,
            }
        };
        let qs = [q(1), q(3)];
        let mut seen = Vec::new();
        let r = evaluate(&mut KnowsCounters, &qs, 0, true, &mut |i| seen.push(i)).unwrap();
        assert_eq!(seen, [1, 2]);
        assert_eq!(r.questions, 2);
        assert!((r.debiased_mass - 0.25).abs() < 1e-9, "{}", r.debiased_mass);
        assert_eq!(r.cloze_correct, Some(2));
        assert!(r.cloze_mass.unwrap() > 0.95, "{:?}", r.cloze_mass);
        let without = evaluate(&mut KnowsCounters, &qs, 0, false, &mut |_| {}).unwrap();
        assert_eq!((without.cloze_correct, without.cloze_mass), (None, None));
    }
}
