//! The record of one episode, as written to a study's `episodes.jsonl`.

use crate::advice::Advice;
use crate::episode::Played;
use crate::method::Method;
use agent::executive::{EpisodeParams, EpisodeRecord};
use serde::{Deserialize, Serialize};
use world::Household;

/// The record format written now. 1: records before session 21, which have no
/// `schema` field (they read as 1, with the fields added since at their defaults).
pub const SCHEMA: u32 = 2;

/// The record written for each episode.
#[derive(Serialize)]
pub struct Line<'a> {
    /// The record format ([`SCHEMA`]).
    pub schema: u32,
    /// The code version and the commit it was built from.
    pub version: &'a str,
    /// The scripted household played, if not a generated one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<&'a str>,
    /// The setup (absent: realistic, as in records before session 18).
    #[serde(skip_serializing_if = "agent::Setup::is_realistic")]
    pub setup: agent::Setup,
    /// How the household was generated.
    pub household: &'a world::GenerationParams,
    /// The object to fetch.
    pub target: &'a str,
    /// Where it goes.
    pub goal_surface: &'a str,
    /// The method.
    pub method: &'a Method,
    /// Every parameter of the episode.
    pub episode: &'a EpisodeParams,
    /// Seconds spent asking the language model for the priors and co-location
    /// strengths, before the episode (as measured: cached answers take almost none).
    pub llm_time: f64,
    /// Seconds LGBU spent asking the language model during the episode (LGBU methods
    /// only; records from before session 9 lack it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lgbu_time: Option<f64>,
    /// The language model's id, when one was asked (before session 9, LGBU episodes
    /// without an LLM prior left it empty; the study's `llm` names the model).
    pub llm_model: Option<String>,
    /// The co-location model's embedder and offset (co-model methods, since
    /// session 18).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colocation: Option<experiments::Colocation>,
    /// The outcome.
    pub result: &'a EpisodeRecord,
}

impl<'a> Line<'a> {
    /// The record of episode `played` of `method` in `h`.
    pub fn new(
        h: &'a Household,
        setup: agent::Setup,
        scenario: Option<&'a str>,
        method: &'a Method,
        advice: &Advice,
        played: &'a Played,
    ) -> Self {
        let lgbu = played.lgbu.as_ref();
        Line {
            schema: SCHEMA,
            version: concat!(env!("CARGO_PKG_VERSION"), " ", env!("COCOTAMP_COMMIT")),
            scenario,
            setup,
            household: &h.params,
            target: &h.target,
            goal_surface: &h.goal_surface,
            method,
            episode: &played.params,
            llm_time: advice.llm_time,
            lgbu_time: lgbu.map(|(_, t)| *t),
            llm_model: lgbu
                .map(|(id, _)| id.clone())
                .or_else(|| advice.model.clone()),
            colocation: advice.colocation.clone(),
            result: &played.record,
        }
    }
}

/// An episode record read back: [`Line`]'s fields, owned, and the study's `job` when
/// it came from a results folder. Older records read too: without `schema` (1), with
/// the fields added since at their defaults (the behaviour before they existed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The record format.
    #[serde(default = "first_schema")]
    pub schema: u32,
    /// The code version and commit (absent in the oldest records).
    #[serde(default)]
    pub version: String,
    /// The scripted household played, if not a generated one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The setup.
    #[serde(default, skip_serializing_if = "agent::Setup::is_realistic")]
    pub setup: agent::Setup,
    /// How the household was generated.
    pub household: world::GenerationParams,
    /// The object to fetch.
    pub target: String,
    /// Where it goes.
    pub goal_surface: String,
    /// The method.
    pub method: Method,
    /// Every parameter of the episode.
    pub episode: EpisodeParams,
    /// Seconds asking the model before the episode.
    #[serde(default)]
    pub llm_time: f64,
    /// Seconds LGBU asked the model during the episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lgbu_time: Option<f64>,
    /// The language model's id.
    #[serde(default)]
    pub llm_model: Option<String>,
    /// The co-location model's embedder and offset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colocation: Option<experiments::Colocation>,
    /// The study's job, for records of a results folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job: Option<experiments::Job>,
    /// The outcome.
    pub result: EpisodeRecord,
}

fn first_schema() -> u32 {
    1
}

/// Why a line is not a record this build can read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Not JSON, or a field of the wrong type.
    #[error("not an episode record")]
    Malformed(#[from] serde_json::Error),
    /// A record format newer than this build's.
    #[error("record format {0} is newer than this build reads ({SCHEMA}): update cocotamp")]
    Newer(u32),
}

impl Record {
    /// Reads one line of an `episodes.jsonl`.
    pub fn parse(line: &str) -> Result<Record, RecordError> {
        let r: Record = serde_json::from_str(line)?;
        if r.schema > SCHEMA {
            return Err(RecordError::Newer(r.schema));
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed(study: &str) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../studies")
            .join(study)
            .join("episodes.jsonl");
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn every_committed_record_reads_as_schema_one() {
        let mut n = 0;
        for study in ["paper-bayes", "paper-lgbu"] {
            for line in committed(study).lines() {
                let r = Record::parse(line).unwrap_or_else(|e| panic!("{study}: {e}"));
                assert_eq!(r.schema, 1);
                assert!(r.job.is_some() && r.result.replans <= r.episode.max_replans);
                n += 1;
            }
        }
        assert_eq!(n, 1800);
    }

    #[test]
    fn the_study_reads_the_same_outcome_as_the_application() {
        for line in committed("paper-lgbu").lines().take(50) {
            let r = Record::parse(line).unwrap();
            let s = experiments::Summary::of(&serde_json::from_str(line).unwrap()).unwrap();
            assert_eq!(s.job, r.job);
            assert_eq!(s.result.success, r.result.success);
            assert_eq!(s.result.replans, Some(r.result.replans as f64));
            assert_eq!(s.result.planning_time, Some(r.result.planning_time));
            let b = s.result.initial_belief.unwrap();
            assert_eq!(b.rooms.len(), r.household.layout.rooms);
        }
    }

    #[test]
    fn a_record_round_trips_and_a_newer_one_is_refused() {
        let line = committed("paper-bayes").lines().next().unwrap().to_string();
        let r = Record::parse(&line).unwrap();
        let again = Record::parse(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(again, r);
        let mut v: serde_json::Value = serde_json::from_str(&line).unwrap();
        v["schema"] = serde_json::json!(SCHEMA + 1);
        assert!(matches!(
            Record::parse(&v.to_string()),
            Err(RecordError::Newer(_))
        ));
        assert!(matches!(
            Record::parse("{\"result\": 3}"),
            Err(RecordError::Malformed(_))
        ));
    }
}
