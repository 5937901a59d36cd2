//! One episode of a method in a household: its parameters, its initial belief, its
//! hooks into the language model, and what it gives back.

use crate::advice::Advice;
use crate::method::{Method, PriorSource};
use crate::pool::ModelPool;
use crate::priors::{oracle, posterior};
use agent::executive::{
    run_episode_with, Advice as BeliefAdvice, Consultation, EpisodeParams, EpisodeRecord, Hooks,
    Priors,
};
use agent::AdviceError;
use llm::LanguageModel;
use std::time::Instant;
use world::Household;

/// The episode parameters a caller chooses.
pub struct Settings {
    /// The episode's seed.
    pub seed: u64,
    /// Replan cap.
    pub max_replans: usize,
    /// Particles per surface kept in the belief snapshots.
    pub snapshot_particles: usize,
    /// The other parameters (the defaults with a study's overrides): seed, replan cap,
    /// snapshots and the method's co-location switch are set on top of them.
    pub base: EpisodeParams,
}

/// Episode parameters that overrides may not change: the study's and the method's
/// (`sim.seed` is derived from `seed`).
pub const RESERVED: [&str; 5] = [
    "seed",
    "max_replans",
    "snapshot_particles",
    "belief.colocation",
    "sim.seed",
];

/// The episode parameters of `setup` with `overrides`, checked
/// ([`EpisodeParams::validate`]).
pub fn base_params(
    setup: agent::Setup,
    overrides: &experiments::Overrides,
) -> Result<EpisodeParams, crate::Error> {
    let p: EpisodeParams = overrides.apply(&setup.episode(), &RESERVED)?;
    p.validate()?;
    Ok(p)
}

/// One episode played.
pub struct Played {
    /// Its parameters.
    pub params: EpisodeParams,
    /// What happened.
    pub record: EpisodeRecord,
    /// The world at the end.
    pub end: Household,
    /// What LGBU asked during the episode: the model's id and the seconds it took
    /// (none for the other methods).
    pub lgbu: Option<(String, f64)>,
}

/// Runs one episode of `method` in `h` with `advice` (and `model` for LGBU).
pub fn episode(
    h: &Household,
    method: &Method,
    settings: &Settings,
    advice: &Advice,
    model: Option<&ModelPool>,
) -> Played {
    episode_watched(h, method, settings, advice, model, None)
}

/// [`episode`], calling `on_step` with each step as soon as its replan is over.
pub fn episode_watched(
    h: &Household,
    method: &Method,
    settings: &Settings,
    advice: &Advice,
    model: Option<&ModelPool>,
    on_step: Option<&mut dyn FnMut(&agent::executive::StepRecord)>,
) -> Played {
    let priors = initial_belief(h, method, advice);
    let mut params = EpisodeParams {
        seed: settings.seed,
        max_replans: settings.max_replans,
        snapshot_particles: settings.snapshot_particles,
        ..settings.base.clone()
    };
    params.belief.colocation = method.colocation;
    let f = |c: &str| advice.strength.get(c).copied().unwrap_or(0.0);
    let (mut asked, mut id) = (0.0, String::new());
    let mut ask = |c: &Consultation| -> Result<BeliefAdvice, AdviceError> {
        let pool = model.ok_or("LGBU needs a language model")?;
        let t = Instant::now();
        let answer = pool.with(|m| {
            id = m.model_id();
            lgbu(m, c)
        });
        asked += t.elapsed().as_secs_f64();
        Ok(answer??)
    };
    let hooks = Hooks {
        strength: method.colocation.then_some(&f as &dyn Fn(&str) -> f64),
        advisor: if method.lgbu { Some(&mut ask) } else { None },
        // Rebuilt rather than moved so that the hook's trait object coerces to the
        // shorter lifetime of the other hooks (`Option` does not coerce).
        on_step: match on_step {
            Some(f) => Some(f),
            None => None,
        },
    };
    let (record, end) = run_episode_with(h, &priors, &params, hooks);
    let lgbu = method.lgbu.then(|| {
        let id = (!id.is_empty()).then_some(id);
        (
            id.or_else(|| advice.model.clone()).unwrap_or_default(),
            asked,
        )
    });
    Played {
        params,
        record,
        end,
        lgbu,
    }
}

/// The room and surface priors `method` starts from in `h`; `advice` holds the
/// language model's priors its `prior` needs (computed by [`crate::advise`]).
pub fn initial_belief(h: &Household, method: &Method, advice: &Advice) -> Priors {
    match method.prior {
        PriorSource::Uniform => Priors::uniform(h),
        PriorSource::Oracle => oracle(h),
        PriorSource::Posterior => posterior(h),
        PriorSource::Llm => advice.priors.clone().expect("LLM priors computed"),
        PriorSource::LlmCloze => advice.cloze_priors.clone().expect("cloze priors computed"),
    }
}

/// LGBU (the CoCo-TAMP paper's appendix J): the model's new beliefs over the rooms and over the
/// inspected room's surfaces, from the letter probabilities (floor 0.01).
fn lgbu(m: &mut dyn LanguageModel, c: &Consultation) -> Result<BeliefAdvice, llm::LlmError> {
    let (room, surface) = (&c.rooms[c.room].0, &c.surfaces[c.surface].0);
    let ask = |belief: &[(String, f64)]| llm::prompts::LgbuObservation {
        object: c.target.clone(),
        belief: belief.to_vec(),
        location: format!("{surface} in the {room}"),
        visibility: c.visibility,
        found: false,
        co_detected: c.co_detected.clone(),
        options: belief.iter().map(|(n, _)| n.clone()).collect(),
    };
    Ok(BeliefAdvice {
        rooms: llm::prior::lgbu(m, &ask(&c.rooms), 0.01)?,
        surfaces: llm::prior::lgbu(m, &ask(&c.surfaces), 0.01)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::advise;
    use crate::backend::{BackendSpec, PriorReading};
    use crate::method::parse_method;
    use llm::{Chat, Generation, LlmError};
    use world::Housekeep;

    /// Indifferent between option letters, sure of the first continuation in cloze
    /// sentences: a fake model inside a unit test of how priors reach methods.
    struct FlatLetters;

    impl LanguageModel for FlatLetters {
        fn model_id(&self) -> String {
            "flat-letters".into()
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![(1.0 / c.len() as f64).ln(); c.len()])
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok((0..c.len())
                .map(|i| if i == 0 { 0.0 } else { -10.0 })
                .collect())
        }
        fn generate(&mut self, _: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(String::new())
        }
    }

    #[test]
    fn the_posterior_prior_follows_the_generators_odds() {
        let data = Housekeep::embedded();
        let params = world::GenerationParams::new(world::Layout::parse("6/12").unwrap(), 5);
        let h = Household::generate(&data, &params).unwrap();
        let p = initial_belief(
            &h,
            &parse_method("oracle-posterior").unwrap(),
            &Advice::default(),
        );
        let (i, j) = h.place_of(&h.target).unwrap();
        let odds = |r: usize, s: usize| {
            let room = &h.rooms[r];
            data.object_distribution(&room.name, &room.surfaces[s].kind)
                .iter()
                .find(|(o, _)| *o == h.target)
                .map_or(0.0, |x| x.1)
        };
        // The target was drawn on its surface, so its odds there are positive.
        assert!(odds(i, j) > 0.0);
        for (r, room) in h.rooms.iter().enumerate() {
            assert!((p.rooms[r] - p.surfaces[r].iter().sum::<f64>()).abs() < 1e-12);
            for s in 0..room.surfaces.len() {
                // Surfaces compare by their odds (above the floor).
                if odds(r, s) > odds(i, j) {
                    assert!(p.surfaces[r][s] > p.surfaces[i][j]);
                }
            }
        }
        let random = world::GenerationParams {
            placement: world::Placement::Randomized,
            ..params
        };
        let h = Household::generate(&data, &random).unwrap();
        let p = initial_belief(
            &h,
            &parse_method("oracle-posterior").unwrap(),
            &Advice::default(),
        );
        assert_eq!(p.rooms, Priors::uniform(&h).rooms);
    }

    #[test]
    fn cloze_methods_start_from_the_cloze_prior_and_mcqa_from_the_letters() {
        let params = world::GenerationParams::new(world::Layout::parse("4/8").unwrap(), 3);
        let h = Household::generate(&Housekeep::embedded(), &params).unwrap();
        // A server backend: `auto` reads MCQA without looking at a file.
        let backend = BackendSpec {
            server: Some("http://127.0.0.1:9".into()),
            ..BackendSpec::default()
        };
        let reading = backend.resolve(PriorReading::Auto);
        let (mcqa, cloze) = (
            parse_method("mcqa").unwrap(),
            parse_method("cloze").unwrap(),
        );
        struct NoEmbedder;
        impl llm::Embedder for NoEmbedder {
            fn model_id(&self) -> String {
                "none".into()
            }
            fn embed(&mut self, _: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
                Err(LlmError::Unsupported {
                    backend: "none".into(),
                    what: "embed".into(),
                })
            }
        }
        let advice = advise(
            &h,
            &[&mcqa, &cloze],
            reading,
            &mut FlatLetters,
            &mut NoEmbedder,
            None,
        )
        .unwrap();
        let letters = initial_belief(&h, &mcqa, &advice);
        let sure = initial_belief(&h, &cloze, &advice);
        let n = h.rooms.len() as f64;
        assert!(
            letters.rooms.iter().all(|p| (p - 1.0 / n).abs() < 1e-9),
            "{:?}",
            letters.rooms
        );
        assert!(sure.rooms[0] > 0.9, "{:?}", sure.rooms);
        assert!(
            sure.surfaces.iter().all(|s| s[0] > s[1]),
            "{:?}",
            sure.surfaces
        );
        assert!(cloze.needs_llm() && cloze.llm_prior());
        assert!(!parse_method("cloze+lgbu").unwrap().colocation);
        // Only what the methods need is asked.
        let only = advise(
            &h,
            &[&mcqa],
            reading,
            &mut FlatLetters,
            &mut NoEmbedder,
            None,
        );
        let only = only.unwrap();
        assert!(only.priors.is_some() && only.cloze_priors.is_none());
    }
}
