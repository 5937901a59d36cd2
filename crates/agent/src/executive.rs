//! The replanning executive: plan with the stream planner from what
//! the robot believes; execute up to and including the first `detect`; feed the
//! observation to the belief; replan; stop when the target is on the goal surface in
//! the true world (success), when the planner finds no plan (failure), or at the
//! replan cap. A failed command (a collision, an unreachable pick) also ends the
//! plan and triggers a replan. Planning time is measured; execution time is the
//! simulator's clock.

use crate::bindings::{self, Knowledge, TargetState, Val};
use crate::{AdviceError, EpisodeError};
use belief::{BeliefParams, CoDetection, Observation, Region, RoomLayout, TargetBelief};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use streams::{solve_focused, Options, Outcome};
use world::household::OBJECT_SIZE;
use world::{HouseScene, Household, MotionParams, SimParams, Simulator};

/// Initial beliefs: bel(room) and bel(surface | room), as weights in the household's
/// room and surface order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Priors {
    /// Over rooms.
    pub rooms: Vec<f64>,
    /// Over each room's surfaces.
    pub surfaces: Vec<Vec<f64>>,
}

impl Priors {
    /// Uniform priors (the baseline).
    pub fn uniform(h: &Household) -> Priors {
        Priors {
            rooms: vec![1.0; h.rooms.len()],
            surfaces: h
                .rooms
                .iter()
                .map(|r| vec![1.0; r.surfaces.len()])
                .collect(),
        }
    }
}

/// Parameters of an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeParams {
    /// Seed of everything random in the episode.
    pub seed: u64,
    /// Replans before giving up.
    pub max_replans: usize,
    /// Candidate poses offered per surface (the best particles; kept from plan to plan
    /// until the surface is looked at).
    pub candidates: usize,
    /// The belief's parameters.
    pub belief: BeliefParams,
    /// The simulator's parameters (its seed is derived from `seed`).
    pub sim: SimParams,
    /// Base motion planning.
    pub motion: MotionParams,
    /// Seconds per plan.
    pub plan_time_limit: f64,
    /// The classical search of each optimistic plan (a planner preset).
    pub search: String,
    /// Particles per surface kept in each step's belief snapshot (0: none; the room
    /// and surface beliefs are always kept).
    #[serde(default)]
    pub snapshot_particles: usize,
    /// Fault injection: the probability that a call of `inverse-kinematics`,
    /// `inverse-visibility` or `plan-base-motion` fails anyway (0 in studies).
    #[serde(default)]
    pub stream_failure: f64,
    /// Abstraction levels of each plan's searches (the authors drop `AtBConf` at
    /// the first level: detects are chosen by their cost alone, then refined with
    /// the moves; see [`planner::hierarchy`]). Empty: one level.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hierarchy: Vec<planner::Layer>,
    /// Co-location as the authors apply it: each object's factor once, the first
    /// time it is seen, and only for objects that rays from the camera toward the
    /// inspected surface's particles in view meet first. Otherwise every object
    /// seen anywhere counts at every look.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub colocation_once: bool,
    /// The robot starts knowing the walls and surfaces only, as the authors' robot
    /// (`task.known`): an occluder or object becomes known when a look's rays toward
    /// the inspected surface's particles in view meet it first, and views are chosen
    /// around the known ones only (a view blocked by one not yet seen is wasted).
    /// Otherwise every object but the target is known from the start. What a look
    /// sees is the world's either way.
    #[serde(default)]
    pub discover_obstacles: bool,
    /// Added to each surface's detect cost per metre between the robot and the
    /// surface, so that among equally likely surfaces the nearest is looked at
    /// first (0: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub detect_tie_break: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for EpisodeParams {
    fn default() -> Self {
        EpisodeParams {
            seed: 0,
            max_replans: 100,
            candidates: 1,
            belief: BeliefParams {
                particles: belief::ParticleParams {
                    count: 2000,
                    ..belief::ParticleParams::default()
                },
                ..BeliefParams::default()
            },
            sim: SimParams::default(),
            motion: MotionParams::default(),
            plan_time_limit: 30.0,
            search: "astar-ff".into(),
            stream_failure: 0.0,
            snapshot_particles: 0,
            hierarchy: Vec::new(),
            colocation_once: false,
            discover_obstacles: false,
            detect_tie_break: 0.0,
        }
    }
}

/// One executed step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Action name.
    pub action: String,
    /// What it did or saw.
    pub detail: String,
    /// Simulated seconds.
    pub duration: f64,
    /// The robot's configuration after the step (x, y, θ).
    #[serde(default)]
    pub config: [f64; 3],
    /// Points of the episode's track driven so far.
    #[serde(default)]
    pub track_len: usize,
    /// For a detect: the surface looked at and the point the camera aimed at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look: Option<(String, [f64; 3])>,
    /// For a detect: every object seen (the target included when found).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seen: Vec<String>,
    /// For a detect: the co-location factors applied (class, strength).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub factors: Vec<(String, f64)>,
    /// For a detect: the belief after it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub belief: Option<BeliefSnapshot>,
}

/// The target belief at one moment: room and surface probabilities, and a sample of
/// each surface's pose particles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BeliefSnapshot {
    /// bel(room), in the household's room order.
    pub rooms: Vec<f64>,
    /// bel(surface | room), per room.
    pub surfaces: Vec<Vec<f64>>,
    /// Per room, per surface: particles (x, y, weight / mean weight), evenly
    /// subsampled to [`EpisodeParams::snapshot_particles`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub particles: Vec<Vec<Vec<[f32; 3]>>>,
}

/// How an episode went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Whether the target ended on the goal surface.
    pub success: bool,
    /// Why not, when it failed.
    pub failure: Option<String>,
    /// Plans made after the first.
    pub replans: usize,
    /// Detect actions executed.
    pub detects: usize,
    /// Planning time, seconds: the CPU time of the episode's thread while it planned,
    /// so that a stopped or suspended process (`kill -STOP`, a scheduler's suspend)
    /// or a busy machine does not count (builds before 2026-12-13 measured wall-clock
    /// time).
    pub planning_time: f64,
    /// Planning time of each plan, seconds (as `planning_time`).
    pub plan_times: Vec<f64>,
    /// Simulated execution time, seconds.
    pub execution_time: f64,
    /// Distance driven, metres.
    pub base_distance: f64,
    /// Every executed step.
    pub steps: Vec<StepRecord>,
    /// The base's waypoints, start first (x, y, θ).
    pub track: Vec<[f64; 3]>,
    /// The belief before the first step.
    #[serde(default)]
    pub initial_belief: BeliefSnapshot,
    /// Stream calls over all plans, and how many of them failed.
    #[serde(default)]
    pub stream_calls: (u64, u64),
}

/// The similarity of the target to a co-detected class, mapped to a co-location
/// strength s (none: co-detections are not used).
pub type Strength<'a> = Option<&'a dyn Fn(&str) -> f64>;

/// What a belief advisor (LGBU) is told after a look that did not find the target.
#[derive(Clone, Debug, PartialEq)]
pub struct Consultation {
    /// The target's object type.
    pub target: String,
    /// Rooms with their belief before the look.
    pub rooms: Vec<(String, f64)>,
    /// The inspected room's index.
    pub room: usize,
    /// The inspected room's surfaces (kinds) with their belief before the look.
    pub surfaces: Vec<(String, f64)>,
    /// The inspected surface's index in its room.
    pub surface: usize,
    /// The fraction of the surface's candidate region that was in view.
    pub visibility: f64,
    /// The types of the other objects seen there.
    pub co_detected: Vec<String>,
}

/// A belief advisor's answer: new weights over the rooms and over the inspected
/// room's surfaces (floored at 0.01 and normalised by the belief).
#[derive(Clone, Debug, PartialEq)]
pub struct Advice {
    /// Over rooms.
    pub rooms: Vec<f64>,
    /// Over the inspected room's surfaces.
    pub surfaces: Vec<f64>,
}

/// A belief advisor: replaces the Bayes update of the room and surface levels (LGBU,
/// the CoCo-TAMP paper's appendix J). An error ends the episode with that error.
pub type Advisor<'a> = Option<&'a mut dyn FnMut(&Consultation) -> Result<Advice, AdviceError>>;

/// Where the belief's outside help comes from.
#[derive(Default)]
pub struct Hooks<'a> {
    /// Co-location strengths.
    pub strength: Strength<'a>,
    /// The LGBU advisor.
    pub advisor: Advisor<'a>,
    /// Called with each step once it is complete (after the replan it belongs to),
    /// so that a user watches the episode as it happens.
    pub on_step: Option<&'a mut dyn FnMut(&StepRecord)>,
}

fn layout(h: &Household) -> Vec<RoomLayout> {
    h.rooms
        .iter()
        .map(|r| RoomLayout {
            name: r.name.clone(),
            surfaces: r
                .surfaces
                .iter()
                .map(|s| {
                    let (c, z) = (s.body.center, s.body.size);
                    let region = Region::inset(
                        [c[0] - z[0] / 2.0, c[1] - z[1] / 2.0],
                        [c[0] + z[0] / 2.0, c[1] + z[1] / 2.0],
                        c[2] + z[2] / 2.0 + OBJECT_SIZE / 2.0,
                        OBJECT_SIZE / 2.0,
                    );
                    (s.name.clone(), region)
                })
                .collect(),
        })
        .collect()
}

/// Per body of `scene`, whether the robot knows it from the start: all of them, or
/// with `discover` the walls and surfaces only.
fn initially_known(scene: &HouseScene, discover: bool) -> Vec<bool> {
    (0..scene.scene.len())
        .map(|id| {
            !discover
                || matches!(
                    scene.body(id),
                    world::scene::Body::Wall | world::scene::Body::Surface(_)
                )
        })
        .collect()
}

/// The household as the robot knows it: everything but the target.
fn known(h: &Household) -> Household {
    let mut k = h.clone();
    for s in k.rooms.iter_mut().flat_map(|r| &mut r.surfaces) {
        s.objects.retain(|o| o.name != h.target);
    }
    k
}

/// Particles tried per surface for a viewable candidate pose.
const CANDIDATE_TRIES: usize = 50;

/// The first `n` of a surface's `ranked` particles that the robot can look at (of the
/// first [`CANDIDATE_TRIES`]), or the best one if none of those.
fn viewable_candidates(
    k: &Knowledge,
    surface: &str,
    ranked: &[[f64; 3]],
    n: usize,
) -> Vec<[f64; 3]> {
    let mut c: Vec<[f64; 3]> = ranked
        .iter()
        .take(CANDIDATE_TRIES)
        .filter(|p| bindings::viewable(k, **p, surface))
        .take(n)
        .copied()
        .collect();
    if c.is_empty() {
        c.extend(ranked.first());
    }
    c
}

struct Run<'a> {
    h: &'a Household,
    params: &'a EpisodeParams,
    sim: Simulator,
    belief: TargetBelief,
    state: TargetState,
    record: EpisodeRecord,
    rng: ChaCha8Rng,
    index: BTreeMap<String, (usize, usize)>,
    knowledge_scene: HouseScene,
    strength: Strength<'a>,
    advisor: Advisor<'a>,
    /// The belief before the last detection that found the target, restored if the
    /// target is not where it was seen (a false detection).
    before_found: Option<TargetBelief>,
    /// Candidate poses per surface, drawn again after each look at the surface.
    candidates: BTreeMap<String, Vec<[f64; 3]>>,
    /// Base paths planned in this episode.
    motions: bindings::MotionMemo,
    /// The samplers' seed, changed after every failed command so that the next plan
    /// draws new values.
    stream_seed: u64,
    /// Objects whose co-location factor was applied ([`EpisodeParams::colocation_once`]).
    known_objects: std::collections::BTreeSet<String>,
    /// Per body of `knowledge_scene`, whether the robot has seen it
    /// ([`EpisodeParams::discover_obstacles`]).
    discovered: Vec<bool>,
    on_step: Option<&'a mut dyn FnMut(&StepRecord)>,
    /// Steps handed to `on_step` so far.
    reported: usize,
}

/// Runs one episode in household `h` from `priors`.
pub fn run_episode(
    h: &Household,
    priors: &Priors,
    params: &EpisodeParams,
    strength: Strength,
) -> EpisodeRecord {
    run_episode_with_world(h, priors, params, strength).0
}

/// [`run_episode`], also returning the true world at the end.
pub fn run_episode_with_world(
    h: &Household,
    priors: &Priors,
    params: &EpisodeParams,
    strength: Strength,
) -> (EpisodeRecord, Household) {
    let hooks = Hooks {
        strength,
        ..Hooks::default()
    };
    run_episode_with(h, priors, params, hooks)
}

/// An episode with every hook: co-location strengths and a belief advisor.
pub fn run_episode_with<'a>(
    h: &'a Household,
    priors: &Priors,
    params: &'a EpisodeParams,
    hooks: Hooks<'a>,
) -> (EpisodeRecord, Household) {
    if let Err(e) = params.validate() {
        let record = EpisodeRecord {
            failure: Some(EpisodeError::from(e).to_string()),
            ..EpisodeRecord::default()
        };
        return (record, h.clone());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let lay = layout(h);
    let belief = match TargetBelief::new(
        &h.target,
        &lay,
        &priors.rooms,
        &priors.surfaces,
        &params.belief,
        &mut rng,
    ) {
        Ok(b) => b,
        Err(e) => {
            let record = EpisodeRecord {
                failure: Some(EpisodeError::Priors(e).to_string()),
                ..EpisodeRecord::default()
            };
            return (record, h.clone());
        }
    };
    let sim_params = SimParams {
        seed: params.seed.wrapping_add(1),
        ..params.sim.clone()
    };
    let index = h
        .rooms
        .iter()
        .enumerate()
        .flat_map(|(ri, r)| {
            r.surfaces
                .iter()
                .enumerate()
                .map(move |(si, s)| (s.name.clone(), (ri, si)))
        })
        .collect();
    let mut run = Run {
        h,
        params,
        sim: Simulator::new(h.clone(), h.start_config(), sim_params),
        belief,
        state: TargetState::Uncertain,
        record: EpisodeRecord::default(),
        rng,
        index,
        knowledge_scene: HouseScene::new(&known(h)),
        strength: hooks.strength,
        advisor: hooks.advisor,
        before_found: None,
        candidates: BTreeMap::new(),
        motions: bindings::MotionMemo::default(),
        stream_seed: params.seed.wrapping_add(2),
        known_objects: Default::default(),
        discovered: Vec::new(),
        on_step: hooks.on_step,
        reported: 0,
    };
    run.discovered = initially_known(&run.knowledge_scene, params.discover_obstacles);
    run.record.initial_belief = snapshot(&run.belief, params.snapshot_particles);
    run.go();
    (run.record, run.sim.household().clone())
}

impl Run<'_> {
    fn go(&mut self) {
        for plan_no in 0..=self.params.max_replans {
            self.record.replans = plan_no;
            match self.plan_and_execute() {
                Ok(true) => {
                    self.record.success = true;
                    break;
                }
                Ok(false) => {}
                Err(why) => {
                    self.record.failure = Some(why.to_string());
                    break;
                }
            }
            self.report_steps();
            if plan_no == self.params.max_replans {
                let cap = EpisodeError::ReplanCap(self.params.max_replans);
                self.record.failure = Some(cap.to_string());
            }
        }
        self.report_steps();
        self.record.execution_time = self.sim.clock();
    }

    /// Hands the steps logged since the last call to the step hook.
    fn report_steps(&mut self) {
        if let Some(f) = self.on_step.as_mut() {
            for s in &self.record.steps[self.reported..] {
                f(s);
            }
        }
        self.reported = self.record.steps.len();
    }

    fn knowledge(&mut self) -> Knowledge {
        let mut k = Knowledge {
            scene: self.knowledge_scene.clone(),
            view_scene: self.view_scene(),
            model: self.params.sim.robot.clone(),
            motion: self.params.motion.clone(),
            candidates: BTreeMap::new(),
            detect_cost: BTreeMap::new(),
            seed: self.stream_seed,
            motions: self.motions.clone(),
            flaky: self.params.stream_failure,
        };
        for (name, &(r, s)) in &self.index {
            if !self.candidates.contains_key(name) {
                let ranked = self.belief.particles(r, s).ranked(&mut self.rng);
                let c = viewable_candidates(&k, name, &ranked, self.params.candidates);
                self.candidates.insert(name.clone(), c);
            }
            let cost = self.belief.detect_cost(r, s, &self.params.belief);
            k.detect_cost
                .insert(name.clone(), cost + self.tie_break(r, s));
        }
        k.candidates = self.candidates.clone();
        k
    }

    /// The scene views are chosen in: the known bodies only, when some are unknown.
    fn view_scene(&self) -> Option<HouseScene> {
        if self.discovered.iter().all(|&d| d) {
            return None;
        }
        let mut v = self.knowledge_scene.clone();
        for (id, &known) in self.discovered.iter().enumerate() {
            if !known {
                v.scene.set_active(id, false);
            }
        }
        Some(v)
    }

    /// The bodies that rays from the camera toward the particles in view of surface
    /// `s` of room `r` meet first (`support` aside).
    fn first_hits(
        &self,
        r: usize,
        s: usize,
        cam: &geom::Camera,
        support: &[geom::BodyId],
    ) -> std::collections::BTreeSet<geom::BodyId> {
        let p = self.belief.particles(r, s);
        let scene = &self.knowledge_scene.scene;
        (0..p.len())
            .filter_map(|i| {
                let (x, y, z, _) = p.get(i);
                cam.in_view([x, y, z])
                    .then(|| scene.first_hit(cam.position, [x, y, z], support))
                    .flatten()
                    .map(|(id, _)| id)
            })
            .collect()
    }

    /// What the detector reports of a look at surface `s` of room `r`, the head
    /// already pointed: by the camera, or along rays toward the surface's particles.
    fn look(&mut self, r: usize, s: usize, surface: &str) -> world::Detection {
        match self.params.sim.detector {
            world::Detector::Camera => self.sim.detect(&self.h.target),
            world::Detector::ParticleRays => {
                let p = self.belief.particles(r, s);
                let points: Vec<[f64; 3]> = (0..p.len())
                    .map(|i| {
                        let (x, y, z, _) = p.get(i);
                        [x, y, z]
                    })
                    .collect();
                self.sim.detect_along(&self.h.target, &points, surface)
            }
        }
    }

    /// [`EpisodeParams::detect_tie_break`] times the distance from the robot to
    /// surface `s` of room `r`.
    fn tie_break(&self, r: usize, s: usize) -> f64 {
        if self.params.detect_tie_break == 0.0 {
            return 0.0;
        }
        let c = self.h.rooms[r].surfaces[s].body.center;
        let q = self.sim.config();
        self.params.detect_tie_break * (c[0] - q.x).hypot(c[1] - q.y)
    }

    /// One plan and its execution; true on success.
    fn plan_and_execute(&mut self) -> Result<bool, EpisodeError> {
        let k = Arc::new(self.knowledge());
        let mut problem =
            bindings::problem(self.h, &self.h.target, &self.state, &self.sim.config());
        let map = bindings::stream_map(k);
        let options = Options {
            time_limit: std::time::Duration::from_secs_f64(self.params.plan_time_limit),
            search: self.params.search_config()?,
            initial_level: bindings::STREAM_DEPTH,
            hierarchy: self.params.hierarchy.clone(),
            ..Options::default()
        };
        let t = cpu_time::ThreadTime::now();
        let report = solve_focused(&mut problem, &map, &options)?;
        let seconds = t.elapsed().as_secs_f64();
        self.record.planning_time += seconds;
        self.record.plan_times.push(seconds);
        for (calls, failed) in report.stats.calls.values() {
            self.record.stream_calls.0 += u64::from(*calls);
            self.record.stream_calls.1 += u64::from(*failed);
        }
        let Outcome::Solved(plan) = report.outcome else {
            return Err(EpisodeError::NoPlan {
                outcome: format!("{:?}", report.outcome),
                stats: report.stats.to_string(),
            });
        };
        tracing::debug!(
            replan = self.record.replans,
            steps = plan.steps.len(),
            seconds,
            actions = %plan.steps.iter().map(|s| s.action.as_str()).collect::<Vec<_>>().join(" "),
            "planned"
        );
        if plan.steps.is_empty() {
            return self.confirm();
        }
        for step in &plan.steps {
            let args: Vec<Val> = step
                .args
                .iter()
                .map(|&o| {
                    problem
                        .objects
                        .get(o)
                        .value
                        .get::<Val>()
                        .cloned()
                        .expect("household values")
                })
                .collect();
            match self.execute(&step.action, &args)? {
                Next::Continue => {}
                Next::Replan => return Ok(false),
                Next::Done => return Ok(true),
            }
        }
        Ok(self.goal_holds())
    }

    /// The robot believes the target already stands on the goal surface (it saw it
    /// there): one more look at it confirms, or reveals a false detection, which is
    /// forgotten with the belief it collapsed.
    fn confirm(&mut self) -> Result<bool, EpisodeError> {
        let TargetState::Located(pose, surface) = self.state.clone() else {
            return Ok(self.goal_holds());
        };
        let t = self.sim.point_head(pose);
        let det = self.sim.detect(&self.h.target);
        self.record.detects += 1;
        let seen = det.objects.iter().any(|(n, _)| *n == self.h.target);
        let verdict = if seen {
            "confirmed"
        } else {
            "not there: a false detection"
        };
        self.log("detect", format!("{surface}: {verdict}"), t + det.duration);
        if seen {
            return Ok(self.goal_holds());
        }
        self.state = TargetState::Uncertain;
        if let Some(b) = self.before_found.take() {
            self.belief = b;
        }
        Ok(false)
    }

    fn goal_holds(&self) -> bool {
        self.sim
            .household()
            .surface_of(&self.h.target)
            .is_some_and(|s| s.name == self.h.goal_surface)
            && self.sim.held().is_none()
    }

    /// A command failed: logged, and the samplers reseeded.
    fn failed(&mut self, action: &str, e: &world::SimError) {
        self.log(action, format!("failed: {e}"), 0.0);
        self.stream_seed = self
            .stream_seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(1);
    }

    fn log(&mut self, action: &str, detail: String, duration: f64) {
        let q = self.sim.config();
        self.record.steps.push(StepRecord {
            action: action.to_string(),
            detail,
            duration,
            config: [q.x, q.y, q.theta],
            track_len: self.record.track.len(),
            ..StepRecord::default()
        });
    }

    fn execute(&mut self, action: &str, args: &[Val]) -> Result<Next, EpisodeError> {
        match action {
            "move_base" => {
                let path = args[1]
                    .as_path()
                    .ok_or(EpisodeError::MalformedStep("a move without a path"))?;
                match self.sim.move_along(&path, &self.params.motion) {
                    Ok(t) => {
                        self.record.base_distance += path.length();
                        let skip = usize::from(!self.record.track.is_empty());
                        self.record
                            .track
                            .extend(path.configs.iter().skip(skip).map(|q| [q.x, q.y, q.theta]));
                        self.log(action, format!("{:.1} m", path.length()), t);
                        Ok(Next::Continue)
                    }
                    Err(e) => {
                        self.failed(action, &e);
                        Ok(Next::Replan)
                    }
                }
            }
            "detect" => self.detect(args),
            "pick" => match self.sim.pick(&self.h.target) {
                Ok(t) => {
                    self.state = TargetState::Held;
                    self.log(action, self.h.target.clone(), t);
                    Ok(Next::Continue)
                }
                Err(e) => {
                    // The target is not where it was seen: a false detection. Forget
                    // it, and the belief it collapsed.
                    self.failed(action, &e);
                    self.state = TargetState::Uncertain;
                    if let Some(b) = self.before_found.take() {
                        self.belief = b;
                    }
                    Ok(Next::Replan)
                }
            },
            "place" => {
                let pose = args[1]
                    .as_pose()
                    .ok_or(EpisodeError::MalformedStep("a place without a pose"))?;
                let surface = args[4]
                    .as_name()
                    .ok_or(EpisodeError::MalformedStep("a place without a surface"))?
                    .to_string();
                match self.sim.place(&self.h.target, &surface, [pose[0], pose[1]]) {
                    Ok(t) => {
                        self.state = TargetState::Located(pose, surface.clone());
                        self.log(action, surface, t);
                        Ok(if self.goal_holds() {
                            Next::Done
                        } else {
                            Next::Continue
                        })
                    }
                    Err(e) => {
                        self.failed(action, &e);
                        Ok(Next::Replan)
                    }
                }
            }
            other => Err(EpisodeError::UnknownAction(other.to_string())),
        }
    }

    fn detect(&mut self, args: &[Val]) -> Result<Next, EpisodeError> {
        let surface = args[1]
            .as_name()
            .ok_or(EpisodeError::MalformedStep("a detect without a surface"))?
            .to_string();
        let pb = args[3]
            .as_pose()
            .ok_or(EpisodeError::MalformedStep("a detect without a pose"))?;
        let &(r, s) = self
            .index
            .get(&surface)
            .ok_or(EpisodeError::MalformedStep("an unknown surface"))?;
        let t = self.sim.point_head(pb);
        let det = self.look(r, s, &surface);
        self.record.detects += 1;
        let found = det
            .objects
            .iter()
            .find(|(n, _)| *n == self.h.target)
            .map(|(_, p)| *p);
        let seen: Vec<&str> = det.objects.iter().map(|(n, _)| n.as_str()).collect();
        let cam = self.sim.camera();
        let support = self
            .knowledge_scene
            .surface(&surface)
            .into_iter()
            .collect::<Vec<_>>();
        // What the rays toward the surface's particles in view meet first: needed
        // for co-location once per object, and to discover obstacles.
        let once = self.params.colocation_once && self.strength.is_some();
        let hits = if once || self.params.discover_obstacles {
            self.first_hits(r, s, &cam, &support)
        } else {
            Default::default()
        };
        let co_seen = if once {
            self.co_located(&seen, &hits)
        } else {
            seen.clone()
        };
        if self.params.discover_obstacles {
            for &id in &hits {
                self.discovered[id] = true;
            }
        }
        let obs = Observation {
            room: r,
            surface: s,
            detected: found,
            co_detected: self.co_detections(&co_seen),
        };
        if self.params.colocation_once {
            self.known_objects
                .extend(co_seen.iter().map(|n| n.to_string()));
        }
        let scene = &self.knowledge_scene.scene;
        if found.is_some() {
            self.before_found = Some(self.belief.clone());
        }
        let before = self.consultation(r, s, &seen);
        self.candidates.remove(&surface);
        let factors = self
            .belief
            .update(&obs, &self.params.belief, &mut self.rng, |p| {
                scene.visible(&cam, p, &support)
            })?;
        tracing::debug!(
            surface = %surface,
            found = found.is_some(),
            seen = seen.len(),
            p_detect_before = self.belief.detect_probability(r, s),
            "detected"
        );
        if let Some(p) = found {
            self.state = TargetState::Located(p, surface.clone());
        } else {
            self.advise(before)?;
        }
        let detail = format!(
            "{surface}: {} (saw {}); p(surface) now {:.3}",
            if found.is_some() {
                "found"
            } else {
                "not found"
            },
            if seen.is_empty() {
                "nothing".to_string()
            } else {
                seen.join(", ")
            },
            self.belief.detect_probability(r, s)
        );
        self.log("detect", detail, t + det.duration);
        let step = self.record.steps.last_mut().expect("just logged");
        step.look = Some((surface, pb));
        step.seen = seen.iter().map(|n| n.to_string()).collect();
        step.factors = factors.into_iter().map(|f| (f.class, f.strength)).collect();
        step.belief = Some(snapshot(&self.belief, self.params.snapshot_particles));
        Ok(Next::Replan)
    }
}

/// The belief's room and surface levels and `n` particles per surface.
fn snapshot(b: &TargetBelief, n: usize) -> BeliefSnapshot {
    let rooms = b.rooms().probs().to_vec();
    let surfaces: Vec<Vec<f64>> = (0..rooms.len())
        .map(|r| b.surfaces(r).probs().to_vec())
        .collect();
    let particles = if n == 0 {
        Vec::new()
    } else {
        surfaces
            .iter()
            .enumerate()
            .map(|(r, ss)| {
                (0..ss.len())
                    .map(|s| sample(b.particles(r, s), n))
                    .collect()
            })
            .collect()
    };
    BeliefSnapshot {
        rooms,
        surfaces,
        particles,
    }
}

/// `n` evenly spaced particles (x, y, weight relative to the mean).
fn sample(p: &belief::Particles, n: usize) -> Vec<[f32; 3]> {
    let len = p.len();
    if len == 0 {
        return Vec::new();
    }
    let total: f64 = (0..len).map(|i| p.get(i).3).sum();
    let mean = total / len as f64;
    (0..n.min(len))
        .map(|k| {
            let (x, y, _, w) = p.get(k * len / n.min(len));
            [x as f32, y as f32, (w / mean) as f32]
        })
        .collect()
}

/// The floor of advised probabilities (0.01, the floor of the priors too).
const ADVICE_FLOOR: f64 = 0.01;

impl Run<'_> {
    /// With [`EpisodeParams::colocation_once`], the objects of `seen` whose
    /// co-location counts for a look: those not counted before that a ray from the
    /// camera toward one of the surface's particles in view meets first (`hits`).
    fn co_located<'s>(
        &self,
        seen: &[&'s str],
        hits: &std::collections::BTreeSet<geom::BodyId>,
    ) -> Vec<&'s str> {
        let hit: std::collections::BTreeSet<&str> = hits
            .iter()
            .filter_map(|&id| match self.knowledge_scene.body(id) {
                world::scene::Body::Object(name) => Some(name.as_str()),
                _ => None,
            })
            .collect();
        seen.iter()
            .filter(|n| hit.contains(**n) && !self.known_objects.contains(**n))
            .copied()
            .collect()
    }

    /// The co-location strengths of the objects `seen` other than the target (none
    /// without co-location).
    fn co_detections(&self, seen: &[&str]) -> Vec<CoDetection> {
        let Some(f) = self.strength else {
            return Vec::new();
        };
        seen.iter()
            .filter(|n| **n != self.h.target)
            .map(|n| CoDetection {
                class: n.to_string(),
                strength: f(n),
            })
            .collect()
    }

    /// With an advisor (LGBU), replaces the room and surface levels by its answer to
    /// `c`, the consultation on the surface just looked at (its visibility taken
    /// after the look's update).
    fn advise(&mut self, mut c: Consultation) -> Result<(), EpisodeError> {
        let Some(advisor) = self.advisor.as_mut() else {
            return Ok(());
        };
        c.visibility = self.belief.surface_visibility(c.room, c.surface);
        let advice = advisor(&c).map_err(EpisodeError::Advisor)?;
        self.belief
            .set_rooms(&advice.rooms, ADVICE_FLOOR)
            .and_then(|_| {
                self.belief
                    .set_surfaces(c.room, &advice.surfaces, ADVICE_FLOOR)
            })
            .map_err(EpisodeError::Advice)
    }

    /// The belief about room `r` and its surface `s`, for the advisor.
    fn consultation(&self, r: usize, s: usize, seen: &[&str]) -> Consultation {
        let rooms = self.h.rooms.iter().map(|x| x.name.clone());
        let surfaces = self.h.rooms[r].surfaces.iter().map(|x| x.kind.clone());
        Consultation {
            target: self.h.target_class().to_string(),
            rooms: rooms
                .zip(self.belief.rooms().probs().iter().copied())
                .collect(),
            room: r,
            surfaces: surfaces
                .zip(self.belief.surfaces(r).probs().iter().copied())
                .collect(),
            surface: s,
            visibility: 0.0,
            co_detected: seen
                .iter()
                .filter(|n| **n != self.h.target)
                .map(|n| world::class_of(n).to_string())
                .collect(),
        }
    }
}

enum Next {
    Continue,
    Replan,
    Done,
}

#[cfg(test)]
mod tests {
    use super::*;
    use world::Layout;

    fn house() -> Household {
        Household::sample(Layout::parse("4/8").unwrap(), 3).unwrap()
    }

    #[test]
    fn the_robot_knows_every_object_but_the_target() {
        let h = house();
        let names = |h: &Household| -> Vec<String> {
            let all = h
                .rooms
                .iter()
                .flat_map(|r| &r.surfaces)
                .flat_map(|s| &s.objects);
            all.map(|o| o.name.clone()).collect()
        };
        let (all, kept) = (names(&h), names(&known(&h)));
        assert!(all.contains(&h.target));
        assert!(!kept.contains(&h.target));
        let others: Vec<String> = all.into_iter().filter(|n| *n != h.target).collect();
        assert_eq!(kept, others);
        assert!(!kept.is_empty());
    }

    #[test]
    fn a_discovering_robot_knows_only_walls_and_surfaces_at_the_start() {
        let h = house();
        let scene = HouseScene::new(&known(&h));
        let all = initially_known(&scene, false);
        assert!(all.iter().all(|&k| k));
        let some = initially_known(&scene, true);
        for (id, &k) in some.iter().enumerate() {
            let basic = matches!(
                scene.body(id),
                world::scene::Body::Wall | world::scene::Body::Surface(_)
            );
            assert_eq!(k, basic, "body {id}");
        }
        assert!(some.iter().any(|&k| !k), "objects are unknown");
    }

    #[test]
    fn particles_live_on_each_surface_top_inside_its_footprint() {
        let h = house();
        let rooms = layout(&h);
        assert_eq!(rooms.len(), h.rooms.len());
        for (room, r) in h.rooms.iter().zip(&rooms) {
            assert_eq!(r.surfaces.len(), room.surfaces.len());
            for (s, (name, region)) in room.surfaces.iter().zip(&r.surfaces) {
                let (c, z) = (s.body.center, s.body.size);
                assert_eq!(name, &s.name);
                assert!((region.z - (c[2] + z[2] / 2.0 + OBJECT_SIZE / 2.0)).abs() < 1e-12);
                for k in 0..2 {
                    assert!(
                        region.min[k] >= c[k] - z[k] / 2.0 && region.max[k] <= c[k] + z[k] / 2.0
                    );
                    assert!(region.min[k] <= region.max[k]);
                }
            }
        }
    }

    #[test]
    fn snapshots_keep_the_levels_and_evenly_spaced_particles() {
        let h = house();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let params = BeliefParams::default();
        let b = TargetBelief::uniform(&h.target, &layout(&h), &params, &mut rng).unwrap();
        let none = snapshot(&b, 0);
        assert_eq!(none.rooms, b.rooms().probs());
        assert_eq!(none.surfaces.len(), h.rooms.len());
        assert!(none.particles.is_empty());
        let some = snapshot(&b, 5);
        let p = b.particles(0, 0);
        let first = &some.particles[0][0];
        assert_eq!(first.len(), 5);
        for (k, q) in first.iter().enumerate() {
            let (x, y, _, _) = p.get(k * p.len() / 5);
            assert_eq!([q[0], q[1]], [x as f32, y as f32]);
            assert!((q[2] - 1.0).abs() < 1e-6, "uniform weights are the mean");
        }
        assert_eq!(sample(p, p.len() + 10).len(), p.len());
    }
}
