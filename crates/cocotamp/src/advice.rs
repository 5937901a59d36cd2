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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::methods;
    use llm::{Chat, Generation, LlmError};

    /// A model that knows where the target is: it answers the letter of whichever
    /// option names the target's true room or surface kind (a tenth as likely for
    /// every other letter), and describes any object in one sentence naming it.
    struct Knowing {
        room: String,
        surface: String,
        asked: usize,
    }

    impl Knowing {
        /// A model that points at `room` and `surface` (empty: at nothing).
        fn of(room: &str, surface: &str) -> Knowing {
            Knowing {
                room: room.into(),
                surface: surface.into(),
                asked: 0,
            }
        }
    }

    /// The advice of `m` (MCQA read by letters, the letter-count embedder) on `h`.
    fn ask(h: &Household, methods: &[&Method], m: &mut Knowing) -> Advice {
        let mcqa = llm::prior::PriorMethod::Mcqa;
        advise(h, methods, mcqa, m, &mut Letters, None).unwrap()
    }

    impl LanguageModel for Knowing {
        fn model_id(&self) -> String {
            "fake:knowing".into()
        }
        fn next_token_logprobs(
            &mut self,
            chat: &Chat,
            letters: &[String],
        ) -> Result<Vec<f64>, LlmError> {
            self.asked += 1;
            let right = chat.user.lines().find_map(|l| {
                let (letter, text) = l.strip_prefix("- (")?.split_once(") ")?;
                let named = text == llm::prompts::words(&self.room)
                    || text == llm::prompts::words(&self.surface);
                named.then(|| letter.to_string())
            });
            Ok(letters
                .iter()
                .map(|l| {
                    if Some(l) == right.as_ref() {
                        0.9f64.ln()
                    } else {
                        0.01f64.ln()
                    }
                })
                .collect())
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![-1.0; c.len()])
        }
        fn generate(&mut self, chat: &Chat, _: &Generation) -> Result<String, LlmError> {
            self.asked += 1;
            Ok(format!("It is {}.", chat.user.len()))
        }
    }

    /// Embeds a text as its letter counts.
    struct Letters;

    impl llm::Embedder for Letters {
        fn model_id(&self) -> String {
            "fake:letters".into()
        }
        fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
            Ok(texts
                .iter()
                .map(|t| {
                    let mut v = vec![0f32; 26];
                    for b in t.bytes().filter(u8::is_ascii_lowercase) {
                        v[(b - b'a') as usize] += 1.0;
                    }
                    v
                })
                .collect())
        }
    }

    fn house() -> Household {
        Household::sample(
            world::Layout {
                rooms: 4,
                surfaces_per_room: 2,
            },
            5,
        )
        .unwrap()
    }

    fn method(name: &str) -> Method {
        methods().into_iter().find(|m| m.name == name).unwrap()
    }

    #[test]
    fn mcqa_advice_puts_the_most_mass_where_the_model_points() {
        let h = house();
        let (ri, si) = h.place_of(&h.target).unwrap();
        let mut m = Knowing::of(&h.rooms[ri].name, &h.rooms[ri].surfaces[si].kind);
        let mcqa = method("mcqa");
        let a = ask(&h, &[&mcqa], &mut m);
        let p = a.priors.expect("an MCQA prior");
        let best = |v: &[f64]| (0..v.len()).max_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap();
        assert_eq!(best(&p.rooms), ri, "{:?}", p.rooms);
        assert_eq!(best(&p.surfaces[ri]), si, "{:?}", p.surfaces[ri]);
        assert!((p.rooms.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(a.strength.is_empty() && a.model.as_deref() == Some("fake:knowing"));
    }

    #[test]
    fn co_model_advice_has_a_finite_strength_per_object_and_its_calibration() {
        let h = house();
        let mut m = Knowing::of("", "");
        let co = method("co-model");
        let a = ask(&h, &[&co], &mut m);
        assert!(a.priors.is_none());
        let c = a.colocation.expect("a calibration");
        assert!(c.offset.is_finite());
        let objects = h
            .rooms
            .iter()
            .flat_map(|r| &r.surfaces)
            .flat_map(|s| &s.objects)
            .count();
        assert!(!a.strength.is_empty() && a.strength.len() <= objects);
        assert!(
            a.strength.values().all(|s| s.is_finite() && s.abs() <= 1.0),
            "{:?}",
            a.strength
        );
    }

    #[test]
    fn methods_without_a_language_model_never_ask_it() {
        let h = house();
        let mut m = Knowing::of("", "");
        let (b, o) = (method("baseline"), method("oracle"));
        let a = ask(&h, &[&b, &o], &mut m);
        assert_eq!(m.asked, 0);
        assert!(a.priors.is_none() && a.strength.is_empty() && a.model.is_none());
    }
}
