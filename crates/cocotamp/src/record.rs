//! The record of one episode, as written to a study's `episodes.jsonl`.

use crate::advice::Advice;
use crate::episode::Played;
use crate::method::Method;
use agent::executive::{EpisodeParams, EpisodeRecord};
use serde::Serialize;
use world::Household;

/// The record written for each episode.
#[derive(Serialize)]
pub struct Line<'a> {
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
