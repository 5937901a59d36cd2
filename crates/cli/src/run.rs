//! `cocotamp run`: one episode of the CoCo-TAMP agent in a generated household, with
//! a readable trace, a JSON-lines record and a final top-down image.

use crate::exit;
use crate::llm::BackendArgs;
use crate::pool::ModelPool;
use agent::executive::{
    run_episode_with, Advice as BeliefAdvice, Consultation, EpisodeParams, EpisodeRecord, Hooks,
    Priors,
};
use anyhow::{Context, Result};
use clap::Args;
use llm::prior::PriorParams;
use llm::LanguageModel;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;
use world::{Household, Housekeep};

/// Where the initial belief comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PriorSource {
    /// Uniform over rooms and surfaces.
    Uniform,
    /// The language model's answers, read the backend's default way (`auto`): letter
    /// MCQA for servers and embedded models of 500 MB or more, cloze for smaller ones.
    Llm,
    /// The language model's answers, read by cloze: each option's likelihood as the
    /// end of a sentence ("… a toaster in the kitchen is usually found on the counter.").
    LlmCloze,
    /// The Housekeep placement probabilities: an upper bound, not a method.
    Oracle,
    /// The household generator's own odds: each surface weighted by the chance that
    /// one of its draws picks the target's class, its room by the sum (uniform for
    /// randomized placements). What any prior could know here; not a method.
    Posterior,
}

/// A method: data, not a code path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Method {
    /// Its name in the paper's tables.
    pub name: String,
    /// Initial belief.
    pub prior: PriorSource,
    /// Whether co-detections update the belief.
    pub colocation: bool,
    /// Whether the language model updates the room and surface beliefs after each look
    /// (LGBU, the seed's appendix J) instead of Bayes' rule.
    #[serde(default)]
    pub lgbu: bool,
}

impl Method {
    /// Whether the method asks a language model anything.
    pub fn needs_llm(&self) -> bool {
        self.llm_prior() || self.colocation || self.lgbu
    }

    /// Whether the initial belief comes from the language model.
    pub fn llm_prior(&self) -> bool {
        matches!(self.prior, PriorSource::Llm | PriorSource::LlmCloze)
    }
}

/// The methods `--method` accepts.
pub fn methods() -> Vec<Method> {
    let m = |name: &str, prior, colocation, lgbu| Method {
        name: name.into(),
        prior,
        colocation,
        lgbu,
    };
    vec![
        m("baseline", PriorSource::Uniform, false, false),
        m("co-model", PriorSource::Uniform, true, false),
        m("mcqa", PriorSource::Llm, false, false),
        m("mcqa+co-model", PriorSource::Llm, true, false),
        m("lgbu", PriorSource::Uniform, false, true),
        m("mcqa+lgbu", PriorSource::Llm, false, true),
        m("cloze", PriorSource::LlmCloze, false, false),
        m("cloze+co-model", PriorSource::LlmCloze, true, false),
        m("cloze+lgbu", PriorSource::LlmCloze, false, true),
        m("oracle", PriorSource::Oracle, false, false),
        m("oracle+co-model", PriorSource::Oracle, true, false),
        m("oracle-posterior", PriorSource::Posterior, false, false),
    ]
}

pub fn parse_method(s: &str) -> Result<Method, String> {
    let all = methods();
    all.iter().find(|m| m.name == s).cloned().ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|m| m.name.as_str()).collect();
        format!("unknown method `{s}`: expected one of {}", names.join(", "))
    })
}

/// Arguments of `cocotamp run`.
#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    generate: crate::household::GenerateArgs,
    /// A scripted household instead of a generated one: appendix-k (the seed's
    /// real-world experiment: fetch the apple hidden behind two boxes on the kitchen
    /// table to the coffee table).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(world::scenario::SCENARIOS))]
    scenario: Option<String>,
    /// The method.
    #[arg(long, default_value = "mcqa+co-model", value_parser = parse_method)]
    method: Method,
    /// Seed of the episode (belief, samplers, detector noise).
    #[arg(long, default_value_t = 0)]
    episode_seed: u64,
    /// Append the episode record (one JSON line) to this file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Draw the final state and the robot's path (PNG or SVG).
    #[arg(long)]
    render: Option<PathBuf>,
    /// Replan cap (default: the setup's, 100 realistic, 300 paper).
    #[arg(long)]
    max_replans: Option<usize>,
    /// Pose particles per surface kept in each step's belief (for `cocotamp view`).
    #[arg(long, default_value_t = 40)]
    snapshot_particles: usize,
    /// Change an episode parameter, by its name in the record (repeatable), e.g.
    /// `--set belief.detect_cost_base=10 --set sim.robot.linear_speed=0.5`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    backend: BackendArgs,
}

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

/// The episode parameters of `setup` with `overrides`.
pub fn base_params(
    setup: agent::Setup,
    overrides: &experiments::Overrides,
) -> Result<EpisodeParams> {
    Ok(overrides.apply(&setup.episode(), &RESERVED)?)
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
    let mut ask = |c: &Consultation| -> Result<BeliefAdvice, String> {
        let pool = model.ok_or("LGBU needs a language model")?;
        let t = Instant::now();
        let answer = pool.with(|m| {
            id = m.model_id();
            lgbu(m, c)
        });
        asked += t.elapsed().as_secs_f64();
        answer?.map_err(|e| e.to_string())
    };
    let hooks = Hooks {
        strength: method.colocation.then_some(&f as &dyn Fn(&str) -> f64),
        advisor: if method.lgbu { Some(&mut ask) } else { None },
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
/// language model's priors its `prior` needs (computed by [`advise`]).
fn initial_belief(h: &Household, method: &Method, advice: &Advice) -> Priors {
    match method.prior {
        PriorSource::Uniform => Priors::uniform(h),
        PriorSource::Oracle => oracle(h),
        PriorSource::Posterior => posterior(h),
        PriorSource::Llm => advice.priors.clone().expect("LLM priors computed"),
        PriorSource::LlmCloze => advice.cloze_priors.clone().expect("cloze priors computed"),
    }
}

/// LGBU (the seed's appendix J): the model's new beliefs over the rooms and over the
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

/// Asks the language model what `methods` need about `h`, with the co-location
/// calibration `colocation` (computed for the embedder if none).
pub fn advise(
    h: &Household,
    methods: &[&Method],
    backend: &BackendArgs,
    model: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
    colocation: Option<&experiments::Colocation>,
) -> Result<Advice> {
    let t = Instant::now();
    let mut advice = Advice::default();
    if methods.iter().any(|m| m.prior == PriorSource::Llm) {
        let reading = backend.resolve(crate::llm::Method::Auto);
        advice.priors = Some(llm_priors(h, model, reading)?);
    }
    if methods.iter().any(|m| m.prior == PriorSource::LlmCloze) {
        advice.cloze_priors = Some(llm_priors(h, model, llm::prior::PriorMethod::Cloze)?);
    }
    if methods.iter().any(|m| m.colocation) {
        let c = match colocation {
            Some(c) => c.clone(),
            None => calibrate(model, embedder)?,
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

/// Runs `cocotamp run`.
pub fn run(args: RunArgs) -> Result<u8> {
    let mut overrides = experiments::Overrides::default();
    for a in &args.set {
        overrides.set(a)?;
    }
    let setup = args.generate.setup;
    let base = base_params(setup, &overrides)?;
    let h = match &args.scenario {
        Some(name) => world::scenario::by_name(name).expect("checked by clap"),
        None => args.generate.generate()?,
    };
    println!(
        "{}: fetch {} to {} with {}",
        match &args.scenario {
            Some(name) => format!("scenario {name}"),
            None => format!("{} seed {}", h.params.layout, h.params.seed),
        },
        h.target,
        h.goal_surface,
        args.method.name
    );
    let (advice, model) = advice_for(&args, &h)?;
    let settings = Settings {
        seed: args.episode_seed,
        max_replans: args.max_replans.unwrap_or(setup.max_replans()),
        snapshot_particles: args.snapshot_particles,
        base,
    };
    let played = episode(&h, &args.method, &settings, &advice, model.as_ref());
    let (r, end) = (&played.record, &played.end);
    print_trace(r);
    if let Some(path) = &args.record {
        let scenario = args.scenario.as_deref();
        let line = Line::new(&h, setup, scenario, &args.method, &advice, &played);
        append_line(path, &line)?;
    }
    if let Some(path) = &args.render {
        draw(end, r, path)?;
    }
    Ok(if r.success {
        exit::OK
    } else {
        exit::EPISODE_FAILED
    })
}

/// The method's advice on `h` and the model its LGBU consults (none for a method
/// without a language model).
fn advice_for(args: &RunArgs, h: &Household) -> Result<(Advice, Option<ModelPool>)> {
    if !args.method.needs_llm() {
        return Ok((Advice::default(), None));
    }
    let mut model = args.backend.language_model()?;
    let mut embedder = args.backend.embedder()?;
    let advice = advise(
        h,
        &[&args.method],
        &args.backend,
        model.as_mut(),
        embedder.as_mut(),
        None,
    )?;
    Ok((advice, Some(ModelPool::one(model))))
}

/// Prints the episode's steps and a summary line.
fn print_trace(r: &EpisodeRecord) {
    for (i, s) in r.steps.iter().enumerate() {
        println!(
            "{:3}. {:9} {}  [{:.1} s]",
            i + 1,
            s.action,
            s.detail,
            s.duration
        );
    }
    println!(
        "{}: {} detects, {} replans, planning {:.2} s, execution {:.0} s (simulated), {:.1} m driven{}",
        if r.success { "success" } else { "failure" },
        r.detects,
        r.replans,
        r.planning_time,
        r.execution_time,
        r.base_distance,
        r.failure.as_deref().map(|f| format!(" — {f}")).unwrap_or_default()
    );
}

/// Appends `line` as one JSON line to the file at `path`.
fn append_line(path: &std::path::Path, line: &Line<'_>) -> Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    writeln!(f, "{}", serde_json::to_string(line)?)?;
    Ok(())
}

/// The target's priors over the household's rooms and each room's surfaces, read by
/// `method`.
fn llm_priors(
    h: &Household,
    m: &mut dyn LanguageModel,
    method: llm::prior::PriorMethod,
) -> Result<Priors> {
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
fn similarities(
    h: &Household,
    m: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
    offset: f64,
) -> Result<BTreeMap<String, f64>> {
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
    let mut texts = vec![crate::llm::describe(m, target)?];
    for c in &classes {
        texts.push(crate::llm::describe(m, c)?);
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
pub fn calibrate(
    m: &mut dyn LanguageModel,
    embedder: &mut dyn llm::Embedder,
) -> Result<experiments::Colocation> {
    let id = embedder.model_id();
    if id.contains("nomic-embed-text") {
        return Ok(experiments::Colocation {
            embedder: id,
            offset: NOMIC_OFFSET,
        });
    }
    let data = Housekeep::embedded();
    let mut texts = Vec::new();
    for o in data.objects().into_iter().step_by(CALIBRATION_STRIDE) {
        texts.push(crate::llm::describe(m, o)?);
    }
    let v = embedder.embed(&texts)?;
    let (mut sum, mut pairs) = (0.0, 0usize);
    for i in 0..v.len() {
        for j in i + 1..v.len() {
            sum += llm::cosine(&v[i], &v[j]);
            pairs += 1;
        }
    }
    anyhow::ensure!(
        pairs > 0,
        "no object types to calibrate the co-location model"
    );
    // Rounded so that the study file shows what the records use.
    let offset = (sum / pairs as f64 * 1e4).round() / 1e4;
    Ok(experiments::Colocation {
        embedder: id,
        offset,
    })
}

/// Draws the final state and the robot's track.
pub fn draw(h: &Household, r: &EpisodeRecord, path: &std::path::Path) -> Result<()> {
    let model = world::RobotModel::default();
    let track = world::Path {
        configs: r
            .track
            .iter()
            .map(|q| world::Config::new(q[0], q[1], q[2]))
            .collect(),
    };
    let end = track
        .configs
        .last()
        .copied()
        .unwrap_or_else(|| h.start_config());
    let overlay = world::render::Overlay {
        robot: Some((end, end.theta, &model)),
        path: Some(&track),
    };
    world::render::render_with(h, &overlay)
        .save(path)
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use llm::{Chat, Generation, LlmError};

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

    #[derive(Parser)]
    struct Backend {
        #[command(flatten)]
        b: BackendArgs,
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
        let backend = Backend::parse_from(["t", "--server", "http://127.0.0.1:9"]).b;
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
            &backend,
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
            &backend,
            &mut FlatLetters,
            &mut NoEmbedder,
            None,
        );
        let only = only.unwrap();
        assert!(only.priors.is_some() && only.cloze_priors.is_none());
    }
}
