//! The household's streams bound to the samplers, and the planning problem built
//! from what the robot knows: the house's geometry, where it is, what it holds, and
//! its belief about the target (candidate poses per surface and the detect cost of
//! each surface).
//!
//! Choices: continuous values are stored bit-exactly (so equal values are equal
//! objects); reach configurations and base motions are checked as if the robot held
//! an object, which is conservative when it does not; detect costs are given per
//! surface by the caller (from the belief).

use crate::samplers::{self, Head};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};
use streams::{from_fn, from_gen_fn, from_sampler, ObjectId, StreamMap, StreamProblem, Value};
use world::household::OBJECT_SIZE;
use world::{Config, HouseScene, Household, MotionParams, RobotModel};

/// A value of the household problem. Floats are kept as their bits, so values are
/// compared and hashed exactly.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Val {
    /// An object, surface or room, by name.
    Name(String),
    /// An object pose (centre).
    Pose([u64; 3]),
    /// The top grasp.
    Grasp,
    /// A base configuration (x, y, θ).
    Conf([u64; 3]),
    /// A head configuration (pan, tilt).
    Head([u64; 2]),
    /// A head trajectory to a head configuration.
    HeadTraj([u64; 2]),
    /// A base path.
    Traj(Vec<[u64; 3]>),
}

impl Val {
    /// A pose value.
    pub fn pose(p: [f64; 3]) -> Val {
        Val::Pose(p.map(f64::to_bits))
    }

    /// A configuration value.
    pub fn conf(q: &Config) -> Val {
        Val::Conf(bits_of_conf(q))
    }

    /// The pose, if this is one.
    pub fn as_pose(&self) -> Option<[f64; 3]> {
        match self {
            Val::Pose(b) => Some(b.map(f64::from_bits)),
            _ => None,
        }
    }

    /// The configuration, if this is one.
    pub fn as_conf(&self) -> Option<Config> {
        match self {
            Val::Conf(b) => Some(conf_of_bits(b)),
            _ => None,
        }
    }

    /// The name, if this is one.
    pub fn as_name(&self) -> Option<&str> {
        match self {
            Val::Name(n) => Some(n),
            _ => None,
        }
    }

    /// The path, if this is one.
    pub fn as_path(&self) -> Option<world::Path> {
        match self {
            Val::Traj(w) => Some(world::Path {
                configs: w.iter().map(conf_of_bits).collect(),
            }),
            _ => None,
        }
    }
}

fn bits_of_conf(q: &Config) -> [u64; 3] {
    [q.x, q.y, q.theta].map(f64::to_bits)
}

fn conf_of_bits(b: &[u64; 3]) -> Config {
    let [x, y, theta] = b.map(f64::from_bits);
    Config { x, y, theta }
}

fn v(val: &Value) -> Option<&Val> {
    val.get::<Val>()
}

/// What the robot knows when it plans.
pub struct Knowledge {
    /// The geometry (objects where the robot believes them).
    pub scene: HouseScene,
    /// What views are chosen around, when it is less than `scene`: the occluders and
    /// objects the robot has seen so far ([`crate::executive::EpisodeParams::discover_obstacles`]).
    pub view_scene: Option<HouseScene>,
    /// The robot.
    pub model: RobotModel,
    /// Motion planner parameters.
    pub motion: MotionParams,
    /// Candidate poses of the target per surface, best first.
    pub candidates: BTreeMap<String, Vec<[f64; 3]>>,
    /// Detect cost per surface.
    pub detect_cost: BTreeMap<String, f64>,
    /// Seed of every sampler; each draw's seed also mixes in the stream's input values,
    /// so the same inputs give the same outputs in every plan of an episode.
    pub seed: u64,
    /// Base paths planned so far in this episode (the scene does not change while the
    /// robot plans, so a path between two configurations is planned once).
    pub motions: MotionMemo,
    /// Fault injection: the probability that a call of the geometric streams fails.
    pub flaky: f64,
}

/// Base paths by their end configurations' bits (`None`: the planner failed).
pub type MotionMemo = Arc<Mutex<HashMap<([u64; 3], [u64; 3]), Option<world::Path>>>>;

/// The generator of draw `attempt` of `stream` on inputs with the numbers `xs`.
fn rng(k: &Knowledge, stream: u64, xs: &[f64], attempt: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(
        mix(k.seed, xs)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(stream.wrapping_mul(1_000_003))
            .wrapping_add(attempt),
    )
}

/// How deep the streams of a plan chain (a candidate pose, the views of it, a base path
/// to a view): the focused search starts at this complexity level.
pub const STREAM_DEPTH: u32 = 3;

/// The streams whose instances are called as soon as they exist: the cheap samplers.
/// Only `plan-base-motion` (RRT-Connect) stays optimistic.
pub const EAGER: [&str; 5] = [
    "sample-pose",
    "sample-grasp",
    "sample-bpose",
    "inverse-kinematics",
    "inverse-visibility",
];

/// Reach and motion are checked as if the robot held an object of this size.
const HELD: Option<[f64; 3]> = Some([OBJECT_SIZE; 3]);

/// The streams of `stream.pddl` over `k`.
pub fn stream_map(k: Arc<Knowledge>) -> StreamMap {
    let (k1, k2, k3, k4, k5, k6) = (k.clone(), k.clone(), k.clone(), k.clone(), k.clone(), k);
    let map = EAGER.iter().fold(StreamMap::new(), |m, s| m.eager(s));
    map.stream(
        "sample-pose",
        from_sampler::<2, 1>(10, move |[_, s], attempt| sample_pose(&k1, s, attempt)),
    )
    .stream(
        "sample-grasp",
        from_fn::<1, 1>(|_| Some([Value::new(Val::Grasp)])),
    )
    .stream(
        "inverse-kinematics",
        from_sampler::<3, 1>(10, move |[_, p, _], attempt| {
            inverse_kinematics(&k2, p, attempt)
        }),
    )
    .stream(
        "plan-base-motion",
        from_fn::<2, 1>(move |[a, b]| base_motion(&k3, a, b)),
    )
    .stream(
        "sample-bpose",
        from_gen_fn::<2, 1, _>(move |[_, s]| {
            body_poses(&k4, s)
                .into_iter()
                .map(|p| vec![[Value::new(Val::pose(p))]])
        }),
    )
    .stream(
        "inverse-visibility",
        from_sampler::<3, 3>(VIS_ATTEMPTS, move |[_, pb, s], attempt| {
            inverse_visibility(&k5, pb, s, attempt)
        }),
    )
    .function("movecost", move_cost)
    .function("detectcost", move |args| {
        args[1]
            .get::<Val>()
            .and_then(Val::as_name)
            .and_then(|s| k6.detect_cost.get(s).copied())
            .unwrap_or(MAX_DETECT_COST)
    })
}

/// `sample-pose`: draw `attempt` of a placement on surface `s`.
fn sample_pose(k: &Knowledge, s: &Value, attempt: u64) -> Option<[Value; 1]> {
    let name = v(s)?.as_name()?;
    let xs: Vec<f64> = name.bytes().map(f64::from).collect();
    let p = samplers::placement(&k.scene, name, &mut rng(k, 1, &xs, attempt))?;
    Some([Value::new(Val::pose(p))])
}

/// `inverse-kinematics`: draw `attempt` of a base configuration reaching pose `p`.
fn inverse_kinematics(k: &Knowledge, p: &Value, attempt: u64) -> Option<[Value; 1]> {
    let pose = v(p)?.as_pose()?;
    if injected_failure(k, 2, &pose, attempt) {
        return None;
    }
    let mut rng = rng(k, 2, &pose, attempt);
    let q = samplers::reach_config(&k.scene, &k.model, pose, HELD, &mut rng)?;
    Some([Value::new(Val::conf(&q))])
}

/// `plan-base-motion`: a collision-free base path from `a` to `b`, planned once per
/// pair of configurations and remembered.
fn base_motion(k: &Knowledge, a: &Value, b: &Value) -> Option<[Value; 1]> {
    let (a, b) = (v(a)?.as_conf()?, v(b)?.as_conf()?);
    let xs = [a.x, a.y, a.theta, b.x, b.y, b.theta];
    if injected_failure(k, 4, &xs, 0) {
        return None;
    }
    let key = (bits_of_conf(&a), bits_of_conf(&b));
    let known = k.motions.lock().expect("not poisoned").get(&key).cloned();
    let path = match known {
        Some(path) => path,
        None => {
            let seed = mix(k.seed, &xs);
            let path = samplers::base_motion(&k.scene, &k.model, &k.motion, HELD, a, b, seed);
            let mut memo = k.motions.lock().expect("not poisoned");
            memo.insert(key, path.clone());
            path
        }
    }?;
    let bits = path.configs.iter().map(bits_of_conf).collect();
    Some([Value::new(Val::Traj(bits))])
}

/// `sample-bpose`: the belief's candidate poses on surface `s`.
fn body_poses(k: &Knowledge, s: &Value) -> Vec<[f64; 3]> {
    v(s).and_then(Val::as_name)
        .and_then(|n| k.candidates.get(n))
        .cloned()
        .unwrap_or_default()
}

/// `inverse-visibility`: draw `attempt` of a base configuration and head angles from
/// which the camera sees pose `pb` on surface `s`.
fn inverse_visibility(k: &Knowledge, pb: &Value, s: &Value, attempt: u64) -> Option<[Value; 3]> {
    let (target, support) = (v(pb)?.as_pose()?, v(s)?.as_name()?);
    if injected_failure(k, 5, &target, attempt) {
        return None;
    }
    let (q, Head { pan, tilt }) = view(k, target, support, attempt)?;
    let head = [pan, tilt].map(f64::to_bits);
    Some([
        Value::new(Val::conf(&q)),
        Value::new(Val::Head(head)),
        Value::new(Val::HeadTraj(head)),
    ])
}

/// `movecost`: 1 plus the straight-line distance between two configurations.
fn move_cost(args: &[Value]) -> f64 {
    let (a, b) = (
        args[0].get::<Val>().and_then(Val::as_conf),
        args[1].get::<Val>().and_then(Val::as_conf),
    );
    match (a, b) {
        (Some(a), Some(b)) => 1.0 + (a.x - b.x).hypot(a.y - b.y),
        _ => f64::INFINITY,
    }
}

/// Whether fault injection fails draw `attempt` of `stream` on `xs`.
fn injected_failure(k: &Knowledge, stream: u64, xs: &[f64], attempt: u64) -> bool {
    k.flaky > 0.0 && rand::Rng::random::<f64>(&mut rng(k, 100 + stream, xs, attempt)) < k.flaky
}

/// Draws per call of `inverse-visibility`.
const VIS_ATTEMPTS: usize = 10;

/// Draw `attempt` of `inverse-visibility` for `target` on `support`.
fn view(k: &Knowledge, target: [f64; 3], support: &str, attempt: u64) -> Option<(Config, Head)> {
    samplers::inverse_visibility(
        k.view_scene.as_ref().unwrap_or(&k.scene),
        &k.model,
        target,
        support,
        HELD,
        &mut rng(k, 5, &target, attempt),
    )
}

/// Whether the first call of `inverse-visibility` finds a view of `target` on
/// `support` (the same draws as the stream's): the executive offers only candidate
/// poses the robot can look at.
pub fn viewable(k: &Knowledge, target: [f64; 3], support: &str) -> bool {
    (1..=VIS_ATTEMPTS as u64).any(|a| view(k, target, support, a).is_some())
}

/// A seed from a base seed and some numbers (FNV-1a over their bits).
fn mix(seed: u64, xs: &[f64]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64 ^ seed;
    for x in xs {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    h
}

/// The detect cost of a surface the caller gave none for.
pub const MAX_DETECT_COST: f64 = 1e3;

/// Where the target is, as far as the robot knows.
#[derive(Clone, Debug, PartialEq)]
pub enum TargetState {
    /// Not yet located.
    Uncertain,
    /// Seen at this pose on this surface.
    Located([f64; 3], String),
    /// In the hand.
    Held,
}

/// The planning problem: fetch `target` to `goal_surface` from `q`.
pub fn problem(h: &Household, target: &str, state: &TargetState, q: &Config) -> StreamProblem {
    let (d, s) = crate::domain().expect("the shipped files parse");
    let mut p = StreamProblem::new(d, s);
    let name = |p: &mut StreamProblem, n: &str| p.object(n, Value::new(Val::Name(n.to_string())));
    let init = |p: &mut StreamProblem, pred: &str, args: &[ObjectId]| {
        p.init(pred, args).expect("declared")
    };
    let o = name(&mut p, target);
    init(&mut p, "item", &[o]);
    let mut surfaces = BTreeMap::new();
    for room in &h.rooms {
        let r = name(&mut p, &room.name);
        init(&mut p, "room", &[r]);
        for s in &room.surfaces {
            let so = name(&mut p, &s.name);
            init(&mut p, "surface", &[so]);
            init(&mut p, "inroom", &[so, r]);
            surfaces.insert(s.name.clone(), so);
        }
    }
    let q0 = p.object("q0", Value::new(Val::conf(q)));
    init(&mut p, "bconf", &[q0]);
    init(&mut p, "atbconf", &[q0]);
    match state {
        TargetState::Uncertain => {
            init(&mut p, "uncertain", &[o]);
            init(&mut p, "handempty", &[]);
        }
        TargetState::Located(pose, surface) => {
            let po = p.object("p0", Value::new(Val::pose(*pose)));
            init(&mut p, "pose", &[o, po]);
            init(&mut p, "atpose", &[o, po]);
            if let Some(&so) = surfaces.get(surface) {
                init(&mut p, "supported", &[o, po, so]);
            }
            init(&mut p, "handempty", &[]);
        }
        TargetState::Held => {
            let g = p.object("g0", Value::new(Val::Grasp));
            init(&mut p, "grasp", &[o, g]);
            init(&mut p, "atgrasp", &[o, g]);
        }
    }
    let goal = surfaces[&h.goal_surface];
    init(&mut p, "stackable", &[o, goal]);
    p.goal_facts(&[("on", &[o, goal])]).expect("declared");
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use streams::{solve_focused, Options, Outcome};
    use world::Layout;

    fn house() -> Household {
        Household::sample(Layout::parse("4/8").unwrap(), 4).unwrap()
    }

    /// Three free candidate poses per surface; the target's true surface has belief 0.7.
    fn knowledge(h: &Household) -> Knowledge {
        let scene = HouseScene::new(h);
        let truth = h.surface_of(&h.target).unwrap().name.clone();
        let names: Vec<String> = h
            .rooms
            .iter()
            .flat_map(|r| r.surfaces.iter().map(|s| s.name.clone()))
            .collect();
        let mut r = ChaCha8Rng::seed_from_u64(9);
        let candidates = names
            .iter()
            .map(|n| {
                (
                    n.clone(),
                    (0..3)
                        .filter_map(|_| samplers::placement(&scene, n, &mut r))
                        .collect(),
                )
            })
            .collect();
        let other = 0.3 / (names.len() - 1) as f64;
        let detect_cost = names
            .iter()
            .map(|n| (n.clone(), 1.0 / if *n == truth { 0.7 } else { other }))
            .collect();
        Knowledge {
            scene,
            view_scene: None,
            model: RobotModel::default(),
            motion: MotionParams::default(),
            candidates,
            detect_cost,
            seed: 1,
            motions: MotionMemo::default(),
            flaky: 0.0,
        }
    }

    fn solve(h: &Household, state: &TargetState) -> Vec<(String, Vec<Val>)> {
        let k = Arc::new(knowledge(h));
        let mut p = problem(h, &h.target, state, &h.start_config());
        let map = stream_map(k);
        let report = solve_focused(&mut p, &map, &Options::default()).unwrap();
        let Outcome::Solved(plan) = &report.outcome else {
            panic!("{:?}", report.outcome)
        };
        plan.steps
            .iter()
            .map(|s| {
                let args = s
                    .args
                    .iter()
                    .map(|&o| p.objects.get(o).value.get::<Val>().unwrap().clone())
                    .collect();
                (s.action.clone(), args)
            })
            .collect()
    }

    #[test]
    fn uncertain_targets_are_looked_for_where_the_belief_is_highest() {
        let h = house();
        let steps = solve(&h, &TargetState::Uncertain);
        let kinds: Vec<&str> = steps
            .iter()
            .map(|s| s.0.as_str())
            .filter(|k| *k != "move_base")
            .collect();
        assert_eq!(kinds, vec!["detect", "pick", "place"], "{steps:?}");
        let detect = steps.iter().find(|s| s.0 == "detect").unwrap();
        let truth = h.surface_of(&h.target).unwrap().name.clone();
        assert_eq!(detect.1[1].as_name(), Some(truth.as_str()));
        // Every base path starts where the robot is and ends where the next step needs it.
        let mut at = h.start_config();
        for (action, args) in &steps {
            if action == "move_base" {
                let path = args[1].as_path().unwrap();
                assert_eq!(path.configs.first(), Some(&at));
                at = args[2].as_conf().unwrap();
                assert_eq!(path.configs.last(), Some(&at));
            }
        }
        let place = steps.iter().find(|s| s.0 == "place").unwrap();
        assert_eq!(place.1[4].as_name(), Some(h.goal_surface.as_str()));
    }

    #[test]
    fn located_and_held_targets_are_not_looked_for_again() {
        let h = house();
        let o = h.surface_of(&h.target).unwrap();
        let pose = o
            .objects
            .iter()
            .find(|x| x.name == h.target)
            .unwrap()
            .pose
            .center;
        let located = solve(&h, &TargetState::Located(pose, o.name.clone()));
        let kinds: Vec<&str> = located
            .iter()
            .map(|s| s.0.as_str())
            .filter(|k| *k != "move_base")
            .collect();
        assert_eq!(kinds, vec!["pick", "place"]);
        let held = solve(&h, &TargetState::Held);
        let kinds: Vec<&str> = held
            .iter()
            .map(|s| s.0.as_str())
            .filter(|k| *k != "move_base")
            .collect();
        assert_eq!(kinds, vec!["place"]);
    }
}
