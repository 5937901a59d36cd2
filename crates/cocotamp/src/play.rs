//! One episode from a plain request, as `cocotamp run` plays it: for callers that are
//! not the command line (the Python bindings).

use crate::{advise, base_params, episode, BackendSpec, Error, Line, Method, ModelPool, Settings};
use crate::{Advice, PriorReading};
use agent::Setup;
use world::{Household, Housekeep, Layout, Placement};

/// What to play.
#[derive(Clone, Debug)]
pub struct Request {
    /// The setup.
    pub setup: Setup,
    /// Rooms and surfaces.
    pub layout: Layout,
    /// The household's seed.
    pub seed: u64,
    /// The episode's seed.
    pub episode_seed: u64,
    /// The method.
    pub method: Method,
    /// Replan cap (none: the setup's).
    pub max_replans: Option<usize>,
    /// Episode parameters changed (`--set`).
    pub overrides: experiments::Overrides,
    /// The language model, for methods that ask one.
    pub backend: BackendSpec,
}

/// The household of `setup`, `layout` and `seed` (commonsense placements).
pub fn household(setup: Setup, layout: Layout, seed: u64) -> Result<Household, Error> {
    generate(setup, layout, seed, Placement::Commonsense)
}

/// The household of `setup`, `layout` and `seed` with `placement`.
pub(crate) fn generate(
    setup: Setup,
    layout: Layout,
    seed: u64,
    placement: Placement,
) -> Result<Household, Error> {
    let params = setup.generation(layout, seed, placement);
    Household::generate(&Housekeep::embedded(), &params)
        .map_err(|e| Error::Household(e.to_string()))
}

/// Plays `r` and returns its record (as `episodes.jsonl` holds it).
pub fn play(r: &Request) -> Result<serde_json::Value, Error> {
    let h = household(r.setup, r.layout, r.seed)?;
    let base = base_params(r.setup, &r.overrides)?;
    let (advice, pool) = if r.method.needs_llm() {
        let mut model = r.backend.language_model()?;
        let mut embedder = r.backend.embedder()?;
        let reading = r.backend.resolve(PriorReading::Auto);
        let a = advise(
            &h,
            &[&r.method],
            reading,
            model.as_mut(),
            embedder.as_mut(),
            None,
        )?;
        (a, Some(ModelPool::one(model)))
    } else {
        (Advice::default(), None)
    };
    let settings = Settings {
        seed: r.episode_seed,
        max_replans: r.max_replans.unwrap_or(r.setup.max_replans()),
        snapshot_particles: 0,
        base,
    };
    let played = episode(&h, &r.method, &settings, &advice, pool.as_ref());
    let line = Line::new(&h, r.setup, None, &r.method, &advice, &played);
    Ok(serde_json::to_value(&line).expect("records serialise"))
}
