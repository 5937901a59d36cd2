//! A vocabulary's answers asked once and kept as one JSON table: each object's prior
//! over rooms and, per room, over its receptacles; its description, its toggler
//! probability (spread throughout a house) and the similarity of every pair of
//! descriptions (`cocotamp llm precompute`). The answers go through the model's cache,
//! so an interrupted run resumes for free.

use crate::{describe, Error};
use llm::prior::PriorParams;
use llm::{Embedder, LanguageModel};
use serde_json::{json, Map, Value};
use world::Housekeep;

/// Called as the table fills: what is being asked, how many done, of how many.
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// The table for `objects` and `rooms` (receptacles from `housekeep`).
pub fn precompute(
    m: &mut dyn LanguageModel,
    e: &mut dyn Embedder,
    housekeep: &Housekeep,
    objects: &[String],
    rooms: &[String],
    params: &PriorParams,
    progress: Progress<'_>,
) -> Result<Value, Error> {
    let mut table = json!({
        "model": m.model_id(),
        "params": params,
        "objects": objects,
        "rooms": rooms,
    });
    table["room_priors"] = room_priors(m, objects, rooms, params, progress)?;
    table["surface_priors"] = surface_priors(m, housekeep, objects, rooms, params, progress)?;
    let mut descriptions = Vec::new();
    let mut toggler = Map::new();
    for (i, o) in objects.iter().enumerate() {
        descriptions.push(describe(m, o)?);
        toggler.insert(o.clone(), llm::prior::spread_probability(m, o)?.into());
        progress("descriptions and toggler", i + 1, objects.len());
    }
    let vectors = e.embed(&descriptions)?;
    let similarity: Vec<Vec<f64>> = vectors
        .iter()
        .map(|x| vectors.iter().map(|y| llm::cosine(x, y)).collect())
        .collect();
    table["embedder"] = e.model_id().into();
    table["descriptions"] = json!(descriptions);
    table["toggler"] = toggler.into();
    table["similarity"] = json!(similarity);
    Ok(table)
}

/// Each object's prior over `rooms`.
fn room_priors(
    m: &mut dyn LanguageModel,
    objects: &[String],
    rooms: &[String],
    params: &PriorParams,
    progress: Progress<'_>,
) -> Result<Value, Error> {
    let mut table = Map::new();
    for (i, o) in objects.iter().enumerate() {
        let p = llm::prior::room_prior(m, o, rooms, params)?;
        table.insert(o.clone(), json!(p.probs));
        progress("room priors", i + 1, objects.len());
    }
    Ok(table.into())
}

/// Per room, its receptacles and each object's prior over them.
fn surface_priors(
    m: &mut dyn LanguageModel,
    h: &Housekeep,
    objects: &[String],
    rooms: &[String],
    params: &PriorParams,
    progress: Progress<'_>,
) -> Result<Value, Error> {
    let mut table = Map::new();
    let pairs: Vec<(&String, &String)> = rooms
        .iter()
        .flat_map(|r| objects.iter().map(move |o| (r, o)))
        .collect();
    for (i, (r, o)) in pairs.iter().enumerate() {
        let recs: Vec<String> = h.receptacles(r).map(String::from).collect();
        let p = llm::prior::surface_prior(m, o, r, &recs, params)?;
        let entry = table
            .entry(r.to_string())
            .or_insert_with(|| json!({"receptacles": recs, "objects": {}}));
        entry["objects"][o.as_str()] = json!(p.probs);
        progress("surface priors", i + 1, pairs.len());
    }
    Ok(table.into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use llm::{Chat, Generation, LlmError};

    /// Prefers the first option; describes an object by its prompt's length.
    struct First;

    impl LanguageModel for First {
        fn model_id(&self) -> String {
            "fake:first".into()
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok((0..c.len())
                .map(|i| if i == 0 { -0.1 } else { -3.0 })
                .collect())
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok((0..c.len()).map(|i| -(i as f64) - 1.0).collect())
        }
        fn generate(&mut self, chat: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(format!("described in {} characters", chat.user.len()))
        }
    }

    /// The length of a text, and one.
    struct Length;

    impl Embedder for Length {
        fn model_id(&self) -> String {
            "fake:length".into()
        }
        fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
            Ok(texts.iter().map(|t| vec![t.len() as f32, 1.0]).collect())
        }
    }

    #[test]
    fn the_table_holds_every_part_for_every_object_and_reports_progress() {
        let h = Housekeep::embedded();
        let objects = vec!["toaster".to_string(), "apple".to_string()];
        let rooms = vec!["kitchen".to_string(), "bathroom".to_string()];
        let mut seen: Vec<(String, usize, usize)> = Vec::new();
        let mut progress = |w: &str, d: usize, t: usize| seen.push((w.to_string(), d, t));
        let params = PriorParams::default();
        let t = precompute(
            &mut First,
            &mut Length,
            &h,
            &objects,
            &rooms,
            &params,
            &mut progress,
        )
        .unwrap();
        assert_eq!(t["model"], "fake:first");
        assert_eq!(t["embedder"], "fake:length");
        for o in &objects {
            let p: Vec<f64> = serde_json::from_value(t["room_priors"][o].clone()).unwrap();
            assert_eq!(p.len(), 2);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{p:?}");
            for r in &rooms {
                let recs = t["surface_priors"][r]["receptacles"]
                    .as_array()
                    .unwrap()
                    .len();
                let q = t["surface_priors"][r]["objects"][o].as_array().unwrap();
                assert_eq!(q.len(), recs);
            }
            assert!(t["toggler"][o].is_number());
        }
        let sim: Vec<Vec<f64>> = serde_json::from_value(t["similarity"].clone()).unwrap();
        assert!((sim[0][0] - 1.0).abs() < 1e-6 && sim.len() == 2);
        assert_eq!(
            seen.last(),
            Some(&("descriptions and toggler".to_string(), 2, 2))
        );
        assert!(seen.contains(&("surface priors".to_string(), 4, 4)));
    }
}
