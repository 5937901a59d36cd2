//! Initial beliefs and co-location strengths: from a language model, from the
//! Housekeep data (the oracle) or from the household generator's odds.

use crate::Error;
use agent::executive::Priors;
use llm::prior::PriorParams;
use llm::LanguageModel;
use std::collections::BTreeMap;
use world::{Household, Housekeep};

/// The target's priors over the household's rooms and each room's surfaces, read by
/// `method`.
pub(crate) fn llm_priors(
    h: &Household,
    m: &mut dyn LanguageModel,
    method: llm::prior::PriorMethod,
) -> Result<Priors, Error> {
    let params = PriorParams {
        method,
        ..PriorParams::default()
    };
    let rooms: Vec<String> = h.rooms.iter().map(|r| r.name.clone()).collect();
    let target = h.target_class();
    let room = llm::prior::room_prior(m, target, &rooms, &params)?;
    let mut surfaces = Vec::new();
    for r in &h.rooms {
        let kinds: Vec<String> = r.surfaces.iter().map(|s| s.kind.clone()).collect();
        surfaces.push(llm::prior::surface_prior(m, target, &r.name, &kinds, &params)?.probs);
    }
    Ok(Priors {
        rooms: room.probs,
        surfaces,
    })
}

/// `f(room, receptacle)` for every surface of `h`, room by room.
fn per_surface(h: &Household, f: impl Fn(&str, &str) -> f64) -> Vec<Vec<f64>> {
    h.rooms
        .iter()
        .map(|r| r.surfaces.iter().map(|s| f(&r.name, &s.kind)).collect())
        .collect()
}

/// The generator's odds of the target's place: per surface the probability that one
/// draw of `Housekeep::object_distribution` there picks the target's class, relative
/// to the house's most likely surface and floored at 0.01; per room their sum.
pub fn posterior(h: &Household) -> Priors {
    if h.params.placement == world::Placement::Randomized {
        return Priors::uniform(h);
    }
    let data = Housekeep::embedded_with(h.params.values);
    let draw = per_surface(h, |room, kind| {
        data.object_distribution(room, kind)
            .iter()
            .find(|(o, _)| *o == h.target_class())
            .map_or(0.0, |(_, p)| *p)
    });
    let best = draw.iter().flatten().copied().fold(0.0, f64::max);
    let surfaces: Vec<Vec<f64>> = draw
        .iter()
        .map(|v| v.iter().map(|p| (p / best).max(0.01)).collect())
        .collect();
    let rooms = surfaces.iter().map(|v| v.iter().sum()).collect();
    Priors { rooms, surfaces }
}

/// Housekeep's placement values of the target: per surface v(room, receptacle,
/// target) (0 where dropped), floored at 0.01; per room their maximum.
pub fn oracle(h: &Household) -> Priors {
    let data = Housekeep::embedded_with(h.params.values);
    let surfaces = per_surface(h, |room, kind| {
        data.entry(room, kind, h.target_class())
            .map_or(0.0, |e| e.value)
            .max(0.01)
    });
    let rooms = surfaces
        .iter()
        .map(|v| v.iter().copied().fold(0.0, f64::max))
        .collect();
    Priors { rooms, surfaces }
}

/// Co-location strengths of the household's other objects with the target, by
/// object name: cosine of their types' description embeddings, mapped by the
/// belief's similarity map (its same-class value for another instance of the
/// target's type).
pub(crate) fn similarities(
    h: &Household,
    m: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
    offset: f64,
) -> Result<BTreeMap<String, f64>, Error> {
    let names: Vec<&str> = h
        .rooms
        .iter()
        .flat_map(|r| r.surfaces.iter().flat_map(|s| &s.objects))
        .map(|o| o.name.as_str())
        .collect();
    let mut classes: Vec<&str> = names.iter().map(|n| world::class_of(n)).collect();
    classes.sort_unstable();
    classes.dedup();
    let target = h.target_class();
    let mut texts = vec![describe(m, target)?];
    for c in &classes {
        texts.push(describe(m, c)?);
    }
    let v = embedder.embed(&texts)?;
    let map = belief::SimilarityMap {
        offset,
        ..belief::SimilarityMap::default()
    };
    let strength: BTreeMap<&str, f64> = classes
        .iter()
        .enumerate()
        .map(|(i, c)| {
            (
                *c,
                map.strength(llm::cosine(&v[0], &v[i + 1]), *c == target),
            )
        })
        .collect();
    Ok(names
        .iter()
        .map(|n| (n.to_string(), strength[world::class_of(n)]))
        .collect())
}

/// Housekeep object types whose descriptions calibrate an embedder: every
/// `CALIBRATION_STRIDE`-th in name order (30 of the 270).
const CALIBRATION_STRIDE: usize = 9;

/// The authors' offset, which belongs to their embedder.
const NOMIC_OFFSET: f64 = 0.57;

/// The co-location calibration of `embedder`: the authors' 0.57 for
/// nomic-embed-text; for any other, the mean cosine between the descriptions of
/// distinct object types (every ninth Housekeep type), so that an average pair of
/// objects neither attracts nor repels. Nothing of the households' placements is used.
/// `progress` is told (described, of) after each description.
pub fn calibrate(
    m: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<experiments::Colocation, Error> {
    let id = embedder.model_id();
    if id.contains("nomic-embed-text") {
        return Ok(experiments::Colocation {
            embedder: id,
            offset: NOMIC_OFFSET,
        });
    }
    let data = Housekeep::embedded();
    let objects: Vec<_> = data
        .objects()
        .into_iter()
        .step_by(CALIBRATION_STRIDE)
        .collect();
    let mut texts = Vec::new();
    for o in &objects {
        texts.push(describe(m, o)?);
        progress(texts.len(), objects.len());
    }
    let v = embedder.embed(&texts)?;
    let (mut sum, mut pairs) = (0.0, 0usize);
    for i in 0..v.len() {
        for j in i + 1..v.len() {
            sum += llm::cosine(&v[i], &v[j]);
            pairs += 1;
        }
    }
    if pairs == 0 {
        return Err(Error::Calibration("no object types to compare".into()));
    }
    // Rounded so that the study file shows what the records use.
    let offset = (sum / pairs as f64 * 1e4).round() / 1e4;
    Ok(experiments::Colocation {
        embedder: id,
        offset,
    })
}

/// The description of a class (greedy, 96 tokens).
pub fn describe(m: &mut dyn LanguageModel, object: &str) -> Result<String, Error> {
    Ok(m.generate(
        &llm::prompts::description(object),
        &llm::Generation::default(),
    )?
    .trim()
    .to_string())
}
