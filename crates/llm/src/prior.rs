//! Priors from a model. MCQA (the CoCo-TAMP paper's appendix B): the probability of each option
//! letter at the next token, p(o) ∝ max(p_letter(o), floor). Small models favour a
//! letter position, so the question can be asked over cyclic rotations of the option
//! list (r rotations shift it by ⌊k·n/r⌋, k < r, so that every position is visited
//! when r = n) and each option's floored, normalised probability averaged over them
//! (rotation debiasing; 1 rotation is the paper's single question). Cloze: the
//! log-likelihood of each option completing a sentence, softmax-normalised over the
//! options, then floored the same way.

use crate::prompts::{self, letter};
use crate::{Chat, LanguageModel, LlmError};
use serde::{Deserialize, Serialize};

/// How a prior is read from a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PriorMethod {
    /// Letter MCQA (the paper's method; the default for HTTP backends).
    #[default]
    Mcqa,
    /// Option likelihood in a cloze sentence.
    Cloze,
}

impl std::str::FromStr for PriorMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mcqa" => Ok(PriorMethod::Mcqa),
            "cloze" => Ok(PriorMethod::Cloze),
            _ => Err(format!("prior method `{s}`: expected mcqa or cloze")),
        }
    }
}

/// Parameters of a prior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PriorParams {
    /// MCQA or cloze.
    pub method: PriorMethod,
    /// Cyclic rotations of the options averaged (MCQA; at most the option count;
    /// 0 means all).
    pub rotations: usize,
    /// Floor on each option's probability before normalising.
    pub floor: f64,
}

impl Default for PriorParams {
    fn default() -> Self {
        PriorParams {
            method: PriorMethod::Mcqa,
            rotations: 0,
            floor: 0.01,
        }
    }
}

/// A prior over options, with what went into it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prior {
    /// The options, in the order asked.
    pub options: Vec<String>,
    /// Probabilities, summing to 1.
    pub probs: Vec<f64>,
    /// The first question's floored, normalised probabilities (no debiasing).
    pub raw: Vec<f64>,
    /// Letter position chosen most likely, per rotation.
    pub argmax_positions: Vec<usize>,
}

impl Prior {
    /// Index of the most likely option.
    pub fn best(&self) -> usize {
        argmax(&self.probs)
    }
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len())
        .max_by(|&a, &b| v[a].total_cmp(&v[b]).then(b.cmp(&a)))
        .unwrap_or(0)
}

/// Floors and normalises.
pub fn floor_normalise(p: &[f64], floor: f64) -> Vec<f64> {
    let f: Vec<f64> = p.iter().map(|&x| x.max(floor)).collect();
    let total: f64 = f.iter().sum();
    f.iter().map(|x| x / total).collect()
}

/// Asks an MCQA question made by `ask` (from an option order) over rotations.
pub fn mcqa(
    model: &mut dyn LanguageModel,
    options: &[String],
    params: &PriorParams,
    ask: &dyn Fn(&[String]) -> Chat,
) -> Result<Prior, LlmError> {
    let n = options.len();
    let rotations = if params.rotations == 0 {
        n
    } else {
        params.rotations.min(n)
    };
    let letters: Vec<String> = (0..n).map(letter).collect();
    let mut sum = vec![0.0; n];
    let mut raw = Vec::new();
    let mut positions = Vec::new();
    for r in 0..rotations {
        // Shifts spread evenly over the list: all n when rotations = n.
        let shift = r * n / rotations;
        let order: Vec<usize> = (0..n).map(|k| (k + shift) % n).collect();
        let shown: Vec<String> = order.iter().map(|&i| options[i].clone()).collect();
        let lp = model.next_token_logprobs(&ask(&shown), &letters)?;
        let p: Vec<f64> = lp.iter().map(|x| x.exp()).collect();
        positions.push(argmax(&p));
        let p = floor_normalise(&p, params.floor);
        for (pos, &i) in order.iter().enumerate() {
            sum[i] += p[pos];
        }
        if r == 0 {
            raw = p;
        }
    }
    Ok(Prior {
        options: options.to_vec(),
        probs: sum.iter().map(|s| s / rotations as f64).collect(),
        raw,
        argmax_positions: positions,
    })
}

/// A cloze prior: softmax of the continuations' log-likelihoods, floored.
pub fn cloze(
    model: &mut dyn LanguageModel,
    options: &[String],
    params: &PriorParams,
    chat: &Chat,
    continuations: &[String],
) -> Result<Prior, LlmError> {
    let lp = model.continuation_logprobs(chat, continuations)?;
    let m = lp.iter().copied().fold(f64::MIN, f64::max);
    let e: Vec<f64> = lp.iter().map(|x| (x - m).exp()).collect();
    let total: f64 = e.iter().sum();
    let p = floor_normalise(
        &e.iter().map(|x| x / total).collect::<Vec<_>>(),
        params.floor,
    );
    Ok(Prior {
        options: options.to_vec(),
        raw: p.clone(),
        argmax_positions: vec![argmax(&p)],
        probs: p,
    })
}

/// p(surface | room, object) over `surfaces`.
pub fn surface_prior(
    model: &mut dyn LanguageModel,
    object: &str,
    room: &str,
    surfaces: &[String],
    params: &PriorParams,
) -> Result<Prior, LlmError> {
    match params.method {
        PriorMethod::Mcqa => mcqa(model, surfaces, params, &|s| {
            prompts::surface_question(object, room, s)
        }),
        PriorMethod::Cloze => {
            let (chat, conts) = prompts::surface_cloze(object, room, surfaces);
            cloze(model, surfaces, params, &chat, &conts)
        }
    }
}

/// p(room | object) over `rooms`.
pub fn room_prior(
    model: &mut dyn LanguageModel,
    object: &str,
    rooms: &[String],
    params: &PriorParams,
) -> Result<Prior, LlmError> {
    match params.method {
        PriorMethod::Mcqa => mcqa(model, rooms, params, &|r| prompts::room_question(object, r)),
        PriorMethod::Cloze => {
            let (chat, conts) = prompts::room_cloze(object, rooms);
            cloze(model, rooms, params, &chat, &conts)
        }
    }
}

/// Appendix G: probability that the class is spread throughout a house.
pub fn spread_probability(model: &mut dyn LanguageModel, object: &str) -> Result<f64, LlmError> {
    let lp =
        model.next_token_logprobs(&prompts::toggler(object), &prompts::toggler_candidates())?;
    let (t, f) = (lp[0].exp(), lp[1].exp());
    if t + f <= 0.0 || !(t + f).is_finite() {
        return Err(LlmError::BadAnswer {
            prompt_id: format!("toggler:{object}"),
            message: "neither True nor False has any probability".into(),
        });
    }
    Ok(t / (t + f))
}

/// Appendix J: the LLM's updated belief over `obs.options`.
pub fn lgbu(
    model: &mut dyn LanguageModel,
    obs: &prompts::LgbuObservation,
    floor: f64,
) -> Result<Vec<f64>, LlmError> {
    let letters: Vec<String> = (0..obs.options.len()).map(letter).collect();
    let lp = model.next_token_logprobs(&prompts::lgbu(obs), &letters)?;
    Ok(floor_normalise(
        &lp.iter().map(|x| x.exp()).collect::<Vec<_>>(),
        floor,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Generation;

    /// Always prefers the first letter, and slightly the option called "counter": a
    /// position-biased fake model inside a unit test of debiasing.
    struct Biased;

    impl LanguageModel for Biased {
        fn model_id(&self) -> String {
            "biased".into()
        }
        fn next_token_logprobs(&mut self, chat: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok((0..c.len())
                .map(|i| {
                    let line = format!("({}) counter", letter(i));
                    let bonus = if chat.user.contains(&line) { 0.3 } else { 0.0 };
                    let first = if i == 0 { 0.6 } else { 0.1 / c.len() as f64 };
                    ((first + bonus) / 2.0_f64).ln()
                })
                .collect())
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(c.iter().map(|s| -(s.len() as f64)).collect())
        }
        fn generate(&mut self, _: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(String::new())
        }
    }

    #[test]
    fn rotation_debiasing_recovers_the_option_from_the_position_bias() {
        let opts: Vec<String> = ["sink", "counter", "shelf", "table"]
            .map(String::from)
            .to_vec();
        let one = PriorParams {
            rotations: 1,
            ..PriorParams::default()
        };
        let raw = surface_prior(&mut Biased, "toaster", "kitchen", &opts, &one).unwrap();
        assert_eq!(raw.best(), 0, "one question: the first letter wins");
        let all = surface_prior(
            &mut Biased,
            "toaster",
            "kitchen",
            &opts,
            &PriorParams::default(),
        )
        .unwrap();
        assert_eq!(all.best(), 1, "debiased: counter");
        assert!((all.probs.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(all.argmax_positions, vec![0, 0, 0, 0]);
        assert_eq!(all.raw, raw.probs);
    }

    #[test]
    fn fewer_rotations_are_spread_over_the_list() {
        let opts: Vec<String> = (0..8).map(|i| format!("o{i}")).collect();
        let two = PriorParams {
            rotations: 2,
            ..PriorParams::default()
        };
        let p = surface_prior(&mut Biased, "x", "y", &opts, &two).unwrap();
        // The first letter's favourite was o0, then o4.
        let mut top: Vec<usize> = (0..8).collect();
        top.sort_by(|&a, &b| p.probs[b].total_cmp(&p.probs[a]));
        let mut first_two = top[..2].to_vec();
        first_two.sort_unstable();
        assert_eq!(first_two, vec![0, 4]);
    }

    #[test]
    fn floors_and_cloze() {
        let p = floor_normalise(&[0.0, 0.5, 0.5], 0.01);
        assert!((p[0] - 0.01 / 1.01).abs() < 1e-12);
        let opts: Vec<String> = ["sofa", "bed"].map(String::from).to_vec();
        let cl = PriorParams {
            method: PriorMethod::Cloze,
            ..PriorParams::default()
        };
        let pr = room_prior(&mut Biased, "pillow", &opts, &cl).unwrap();
        // " bed." is shorter than " sofa." by one character: e^1 more likely.
        assert!((pr.probs[1] / pr.probs[0] - 1f64.exp()).abs() < 1e-9);
    }
}
