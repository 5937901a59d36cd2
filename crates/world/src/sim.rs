//! The simulator: the true world state (robot configuration, head angles, object
//! poses, held object) and the robot's commands. Every command returns its simulated
//! duration in seconds; an invalid command returns a [`SimError`] and leaves the state
//! unchanged. Detection is noisy, from a seeded RNG: each visible object is missed with
//! probability `p_fn`, and the class asked for is falsely reported (at the point the
//! head looks at) with probability `p_fp` when it is not visible.

use crate::household::{Household, OBJECT_SIZE};
use crate::motion::{lerp, BaseSpace, MotionError, MotionParams, Path};
use crate::robot::{wrap, Config, RobotModel};
use crate::scene::HouseScene;
use geom::Camera;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Simulator parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// The robot.
    pub robot: RobotModel,
    /// Probability that a visible object is not detected.
    pub p_fn: f64,
    /// Probability that the class asked for is reported when it is not visible.
    pub p_fp: f64,
    /// Seed of the detector's noise.
    pub seed: u64,
    /// What the detector sees (absent in records before session 24: the camera).
    #[serde(default)]
    pub detector: Detector,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            robot: RobotModel::default(),
            p_fn: 0.01,
            p_fp: 0.01,
            seed: 0,
            detector: Detector::Camera,
        }
    }
}

/// What a detect reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Detector {
    /// Every object whose centre the camera sees ([`Simulator::detect`]).
    #[default]
    Camera,
    /// The objects that rays from the camera toward the points the agent asks about
    /// meet first ([`Simulator::detect_along`]): the authors' simulated detector, which
    /// casts a ray toward each of the inspected surface's pose particles, so that an
    /// object where the belief has no particle left goes unseen.
    ParticleRays,
}

/// A command that cannot be carried out; the state is unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// No such object in the household.
    #[error("there is no object `{0}`")]
    UnknownObject(String),
    /// No such surface in the household.
    #[error("there is no surface `{0}`")]
    UnknownSurface(String),
    /// A path that does not start where the robot is.
    #[error("the path starts at ({:.2}, {:.2}), not at the robot", .0.x, .0.y)]
    PathNotFromRobot(Config),
    /// A motion that would collide.
    #[error("moving collides at ({:.2}, {:.2}, {:.2})", .0.x, .0.y, .0.theta)]
    Collision(Config),
    /// The gripper does not reach.
    #[error("`{0}` is out of reach from the base")]
    OutOfReach(String),
    /// The hand already holds something.
    #[error("the hand already holds `{0}`")]
    HandFull(String),
    /// Nothing (or something else) is held.
    #[error("the hand does not hold `{0}`")]
    NotHolding(String),
    /// Something is above the object, so a top grasp fails.
    #[error("`{0}` cannot be grasped from the top: something is above it")]
    GraspBlocked(String),
    /// The placement pose is off the surface or occupied.
    #[error("cannot place on `{surface}` at ({x:.2}, {y:.2}): {why}")]
    PlacementBlocked {
        /// Surface.
        surface: String,
        /// Placement x.
        x: f64,
        /// Placement y.
        y: f64,
        /// Why.
        why: &'static str,
    },
    /// Planning a motion failed.
    #[error(transparent)]
    Motion(#[from] MotionError),
}

/// What one detection reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Detected objects (class, centre), real or false.
    pub objects: Vec<(String, [f64; 3])>,
    /// Duration, seconds.
    pub duration: f64,
}

/// The simulated world.
pub struct Simulator {
    household: Household,
    scene: HouseScene,
    params: SimParams,
    config: Config,
    /// Head pan (relative to the base) and tilt, radians.
    head: (f64, f64),
    look_at: [f64; 3],
    held: Option<String>,
    rng: ChaCha8Rng,
    clock: f64,
}

impl Simulator {
    /// A simulator of `household` with the robot at `start`.
    pub fn new(household: Household, start: Config, params: SimParams) -> Simulator {
        let scene = HouseScene::new(&household);
        let rng = ChaCha8Rng::seed_from_u64(params.seed);
        let look_at = start.transform([1.0, 0.0, params.robot.camera_height]);
        Simulator {
            household,
            scene,
            config: start,
            head: (0.0, 0.0),
            look_at,
            held: None,
            rng,
            clock: 0.0,
            params,
        }
    }

    /// The household as it is now (objects where they are; a held object where it was
    /// picked).
    pub fn household(&self) -> &Household {
        &self.household
    }

    /// The geometry.
    pub fn scene(&self) -> &HouseScene {
        &self.scene
    }

    /// The robot's base configuration.
    pub fn config(&self) -> Config {
        self.config
    }

    /// The held object.
    pub fn held(&self) -> Option<&str> {
        self.held.as_deref()
    }

    /// Simulated seconds so far.
    pub fn clock(&self) -> f64 {
        self.clock
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The head camera as it is now.
    pub fn camera(&self) -> Camera {
        let m = &self.params.robot;
        let mut cam = Camera::looking_at(m.camera_position(&self.config), self.look_at);
        cam.pan = wrap(self.config.theta + self.head.0);
        cam.tilt = self.head.1;
        cam
    }

    fn held_size(&self) -> Option<[f64; 3]> {
        self.held.as_ref().map(|_| [OBJECT_SIZE; 3])
    }

    /// The base's configuration space as it is now (with the held object).
    pub fn base_space<'a>(&'a self, params: &'a MotionParams) -> BaseSpace<'a> {
        BaseSpace {
            scene: &self.scene,
            model: &self.params.robot,
            held: self.held_size(),
            params,
        }
    }

    /// Plans a base motion from where the robot is to `goal`.
    pub fn plan_move(
        &self,
        goal: Config,
        params: &MotionParams,
        seed: u64,
    ) -> Result<Path, SimError> {
        Ok(self.base_space(params).plan(self.config, goal, seed)?)
    }

    /// Drives along `path`, which must start at the robot and be collision-free.
    pub fn move_along(&mut self, path: &Path, params: &MotionParams) -> Result<f64, SimError> {
        let Some(first) = path.configs.first() else {
            return Ok(0.0);
        };
        let here = self.config;
        if (first.x - here.x).hypot(first.y - here.y) > 1e-6
            || wrap(first.theta - here.theta).abs() > 1e-6
        {
            return Err(SimError::PathNotFromRobot(*first));
        }
        let space = self.base_space(params);
        for w in path.configs.windows(2).filter(|_| !params.teleport) {
            if let Some(bad) = first_collision(&space, &w[0], &w[1]) {
                return Err(SimError::Collision(bad));
            }
        }
        let t = path.duration(&self.params.robot);
        self.config = *path.configs.last().expect("non-empty");
        self.look_at = self.camera_aim();
        self.clock += t;
        Ok(t)
    }

    fn camera_aim(&self) -> [f64; 3] {
        let c = self.camera();
        let (cp, sp, ct, st) = (c.pan.cos(), c.pan.sin(), c.tilt.cos(), c.tilt.sin());
        let p = c.position;
        [p[0] + cp * ct, p[1] + sp * ct, p[2] + st]
    }

    /// Turns the head to look at `target`.
    pub fn point_head(&mut self, target: [f64; 3]) -> f64 {
        let cam = Camera::looking_at(self.params.robot.camera_position(&self.config), target);
        let pan = wrap(cam.pan - self.config.theta);
        let turn = wrap(pan - self.head.0)
            .abs()
            .max((cam.tilt - self.head.1).abs());
        self.head = (pan, cam.tilt);
        self.look_at = target;
        let t = turn / self.params.robot.head_speed;
        self.clock += t;
        t
    }

    /// Detects objects from the current camera pose; `query` is the class searched for,
    /// the one a false positive reports.
    pub fn detect(&mut self, query: &str) -> Detection {
        let cam = self.camera();
        self.report(query, |scene, surface, object| {
            scene.sees_object(&cam, object, scene.surface(surface))
        })
    }

    /// A detection by rays (see [`Detector::ParticleRays`]): the objects that rays
    /// from the camera toward `points` (those in view and range) meet first, `support`
    /// (the inspected surface) aside, with the same error rates as [`Simulator::detect`].
    pub fn detect_along(&mut self, query: &str, points: &[[f64; 3]], support: &str) -> Detection {
        let cam = self.camera();
        let ignore: Vec<_> = self.scene.surface(support).into_iter().collect();
        let hit: std::collections::BTreeSet<_> = points
            .iter()
            .filter(|p| cam.in_view(**p))
            .filter_map(|p| self.scene.scene.first_hit(cam.position, *p, &ignore))
            .map(|(id, _)| id)
            .collect();
        self.report(query, |scene, _, object| {
            scene.object(object).is_some_and(|id| hit.contains(&id))
        })
    }

    /// What a detect reports: each object (but the held one) that `seen` says the
    /// camera sees (given the scene, its surface and its name), unless the detector
    /// misses it, and `query` hallucinated where it was not seen; the detect's time.
    fn report(&mut self, query: &str, seen: impl Fn(&HouseScene, &str, &str) -> bool) -> Detection {
        let mut objects = Vec::new();
        let mut query_seen = false;
        for s in self.household.rooms.iter().flat_map(|r| &r.surfaces) {
            for o in &s.objects {
                if Some(o.name.as_str()) == self.held.as_deref()
                    || !seen(&self.scene, &s.name, &o.name)
                {
                    continue;
                }
                if self.rng.random::<f64>() >= self.params.p_fn {
                    query_seen |= o.name == query;
                    objects.push((o.name.clone(), o.pose.center));
                }
            }
        }
        if !query_seen && self.rng.random::<f64>() < self.params.p_fp {
            objects.push((query.to_string(), self.look_at));
        }
        let duration = self.params.robot.detect_time;
        self.clock += duration;
        Detection { objects, duration }
    }

    /// Picks `object` from the top.
    pub fn pick(&mut self, object: &str) -> Result<f64, SimError> {
        if let Some(h) = &self.held {
            return Err(SimError::HandFull(h.clone()));
        }
        let id = self
            .scene
            .object(object)
            .ok_or_else(|| SimError::UnknownObject(object.into()))?;
        let (lo, hi) = self.scene.scene.bounds(id);
        let c = [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0);
        if !self.params.robot.reaches(&self.config, c) {
            return Err(SimError::OutOfReach(object.into()));
        }
        // The gripper comes down from 0.3 m above.
        let above = [c[0], c[1], hi[2] + 0.155];
        if self
            .scene
            .scene
            .collides_box(above, [0.06, 0.06, 0.3], &[id])
        {
            return Err(SimError::GraspBlocked(object.into()));
        }
        self.scene.scene.set_active(id, false);
        self.held = Some(object.to_string());
        let t = self.params.robot.pick_time;
        self.clock += t;
        Ok(t)
    }

    /// Places the held `object` on `surface` with its centre above (x, y).
    pub fn place(&mut self, object: &str, surface: &str, xy: [f64; 2]) -> Result<f64, SimError> {
        if self.held.as_deref() != Some(object) {
            return Err(SimError::NotHolding(object.into()));
        }
        let sid = self
            .scene
            .surface(surface)
            .ok_or_else(|| SimError::UnknownSurface(surface.into()))?;
        let blocked = |why| SimError::PlacementBlocked {
            surface: surface.into(),
            x: xy[0],
            y: xy[1],
            why,
        };
        let (lo, hi) = self.scene.scene.bounds(sid);
        let half = OBJECT_SIZE / 2.0;
        if (0..2).any(|k| xy[k] - half < lo[k] || xy[k] + half > hi[k]) {
            return Err(blocked("off the surface"));
        }
        let center = [xy[0], xy[1], hi[2] + half + 1e-6];
        if !self.params.robot.reaches(&self.config, center) {
            return Err(SimError::OutOfReach(object.into()));
        }
        if self
            .scene
            .scene
            .collides_box(center, [OBJECT_SIZE; 3], &[sid])
        {
            return Err(blocked("something is in the way"));
        }
        let id = self.scene.object(object).expect("held objects exist");
        self.scene.scene.set_center(id, center);
        self.scene.scene.set_active(id, true);
        self.move_in_household(object, surface, center);
        self.held = None;
        let t = self.params.robot.place_time;
        self.clock += t;
        Ok(t)
    }

    fn move_in_household(&mut self, object: &str, surface: &str, center: [f64; 3]) {
        let mut moved = None;
        for s in self
            .household
            .rooms
            .iter_mut()
            .flat_map(|r| &mut r.surfaces)
        {
            if let Some(i) = s.objects.iter().position(|o| o.name == object) {
                moved = Some(s.objects.remove(i));
            }
        }
        let mut o = moved.expect("held objects come from a surface");
        o.pose.center = center;
        let s = self
            .household
            .rooms
            .iter_mut()
            .flat_map(|r| &mut r.surfaces)
            .find(|s| s.name == surface)
            .expect("surface checked");
        s.objects.push(o);
    }
}

/// The first configuration on the edge `a → b` that collides.
fn first_collision(space: &BaseSpace, a: &Config, b: &Config) -> Option<Config> {
    if !space.valid(a) {
        return Some(*a);
    }
    let n = (space.distance(a, b) / space.params.resolution)
        .ceil()
        .max(1.0) as usize;
    (1..=n)
        .map(|i| lerp(a, b, i as f64 / n as f64))
        .find(|q| !space.valid(q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Layout;

    fn sim(p_fn: f64, p_fp: f64, seed: u64) -> Simulator {
        let h = Household::sample(Layout::parse("4/8").unwrap(), 5).unwrap();
        let start = Config::new(h.rooms[0].center[0], h.rooms[0].center[1], 0.0);
        Simulator::new(
            h,
            start,
            SimParams {
                p_fn,
                p_fp,
                seed,
                ..SimParams::default()
            },
        )
    }

    /// Drives next to the first object of room 0's first surface; its name.
    fn go_to_first_object(s: &mut Simulator) -> String {
        let surf = &s.household().rooms[0].surfaces[0];
        let (name, o) = (surf.name.clone(), surf.objects[0].clone());
        let goal = s
            .scene()
            .approach(&s.params().robot, &name, o.pose.center[0], -1.0, 0.1)
            .unwrap();
        let params = MotionParams::default();
        let path = s.plan_move(goal, &params, 1).unwrap();
        let t = s.move_along(&path, &params).unwrap();
        assert!(t > 0.0);
        assert_eq!(s.config(), goal);
        o.name
    }

    #[test]
    fn a_detection_by_rays_sees_only_what_its_rays_meet() {
        let mut s = sim(0.0, 0.0, 0);
        let obj = go_to_first_object(&mut s);
        let surf = s.household().surface_of(&obj).unwrap();
        let (support, c) = (surf.name.clone(), surf.objects[0].pose.center);
        s.point_head(c);
        // A ray toward a point behind the object meets it; no rays, nothing seen.
        let q = s.config();
        let (dx, dy) = (c[0] - q.x, c[1] - q.y);
        let n = dx.hypot(dy);
        let behind = [c[0] + 0.02 * dx / n, c[1] + 0.02 * dy / n, c[2]];
        let seen = s.detect_along(&obj, &[behind], &support);
        assert!(seen.objects.iter().any(|(o, _)| *o == obj), "{seen:?}");
        assert!(s.detect_along(&obj, &[], &support).objects.is_empty());
        // A point far out of view casts no ray.
        let away = [q.x - 10.0 * dx / n, q.y - 10.0 * dy / n, c[2]];
        assert!(s.detect_along(&obj, &[away], &support).objects.is_empty());
        // The camera detector sees it as well.
        assert!(s.detect(&obj).objects.iter().any(|(o, _)| *o == obj));
    }

    #[test]
    fn pick_and_place_move_the_object() {
        let mut s = sim(0.0, 0.0, 0);
        let obj = go_to_first_object(&mut s);
        let surf = s.household().surface_of(&obj).unwrap().name.clone();
        assert_eq!(s.pick(&obj).unwrap(), s.params().robot.pick_time);
        assert_eq!(s.held(), Some(obj.as_str()));
        assert!(matches!(s.pick(&obj), Err(SimError::HandFull(_))));
        let q = s.config();
        let spot = [q.x + 0.2, q.y + 0.75];
        s.place(&obj, &surf, spot).unwrap();
        assert_eq!(s.held(), None);
        let placed = s.household().surface(&surf).unwrap();
        let o = placed.objects.iter().find(|o| o.name == obj).unwrap();
        assert!((o.pose.center[0] - spot[0]).abs() < 1e-12);
        let id = s.scene().object(&obj).unwrap();
        assert!((s.scene().scene.bounds(id).0[0] - (spot[0] - 0.035)).abs() < 1e-9);
    }

    #[test]
    fn invalid_commands_are_typed_errors_that_change_nothing() {
        let mut s = sim(0.0, 0.0, 0);
        let far = s.household().rooms[3].surfaces[0].objects[0].name.clone();
        let before = (s.config(), s.clock(), s.household().clone());
        assert_eq!(s.pick(&far), Err(SimError::OutOfReach(far.clone())));
        assert_eq!(
            s.pick("unicorn"),
            Err(SimError::UnknownObject("unicorn".into()))
        );
        assert!(matches!(
            s.place(&far, "kitchen/nowhere", [0.0, 0.0]),
            Err(SimError::NotHolding(_))
        ));
        let q = s.config();
        let into_wall = Path {
            configs: vec![q, Config::new(q.x - 10.0, q.y, q.theta)],
        };
        assert!(matches!(
            s.move_along(&into_wall, &MotionParams::default()),
            Err(SimError::Collision(_))
        ));
        let elsewhere = Path {
            configs: vec![Config::new(q.x + 1.0, q.y, 0.0), q],
        };
        assert!(matches!(
            s.move_along(&elsewhere, &MotionParams::default()),
            Err(SimError::PathNotFromRobot(_))
        ));
        assert_eq!((s.config(), s.clock(), s.household().clone()), before);
        let obj = go_to_first_object(&mut s);
        let surf = s.household().surface_of(&obj).unwrap().name.clone();
        s.pick(&obj).unwrap();
        let q = s.config();
        assert!(matches!(
            s.place(&obj, &surf, [q.x, q.y + 5.0]),
            Err(SimError::PlacementBlocked { .. })
        ));
        assert_eq!(s.held(), Some(obj.as_str()));
    }

    /// A command drawn by the property tests below.
    #[derive(Clone, Debug)]
    enum Cmd {
        Move(f64, f64, f64),
        Pick(usize),
        Place(usize, f64, f64),
        Look(f64, f64, f64),
        Detect(usize),
    }

    fn cmd() -> impl proptest::strategy::Strategy<Value = Cmd> {
        use proptest::prelude::*;
        prop_oneof![
            (-2.0..2.0f64, -2.0..2.0f64, -3.0..3.0f64).prop_map(|(a, b, c)| Cmd::Move(a, b, c)),
            (0..8usize).prop_map(Cmd::Pick),
            (0..8usize, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(a, b, c)| Cmd::Place(a, b, c)),
            (-2.0..2.0f64, -2.0..2.0f64, 0.0..1.5f64).prop_map(|(a, b, c)| Cmd::Look(a, b, c)),
            (0..8usize).prop_map(Cmd::Detect),
        ]
    }

    /// Runs `cmds` from beside the first object; the trace of results and states.
    fn run(cmds: &[Cmd], seed: u64) -> Vec<String> {
        let mut s = sim(0.3, 0.3, seed);
        go_to_first_object(&mut s);
        let names: Vec<(String, String)> = s
            .household()
            .rooms
            .iter()
            .flat_map(|r| &r.surfaces)
            .flat_map(|sf| sf.objects.iter().map(|o| (o.name.clone(), sf.name.clone())))
            .collect();
        let params = MotionParams::default();
        let mut trace = Vec::new();
        for c in cmds {
            let before = (
                s.config(),
                s.clock(),
                s.held().map(String::from),
                s.household().clone(),
            );
            let q = s.config();
            let r = match c {
                Cmd::Move(dx, dy, dt) => {
                    let path = Path {
                        configs: vec![q, Config::new(q.x + dx, q.y + dy, q.theta + dt)],
                    };
                    s.move_along(&path, &params).map(|t| format!("{t}"))
                }
                Cmd::Pick(i) => s.pick(&names[i % names.len()].0).map(|t| format!("{t}")),
                Cmd::Place(i, dx, dy) => {
                    let (o, sf) = &names[i % names.len()];
                    s.place(o, sf, [q.x + dx, q.y + 0.75 + dy * 0.3])
                        .map(|t| format!("{t}"))
                }
                Cmd::Look(x, y, z) => Ok(format!("{}", s.point_head([q.x + x, q.y + y, *z]))),
                Cmd::Detect(i) => Ok(format!("{:?}", s.detect(&names[i % names.len()].0))),
            };
            if r.is_err() {
                let after = (
                    s.config(),
                    s.clock(),
                    s.held().map(String::from),
                    s.household().clone(),
                );
                assert_eq!(before, after, "{c:?} failed and changed the state");
            }
            trace.push(format!("{r:?} {:?} {:?}", s.config(), s.held()));
        }
        trace
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        #[test]
        fn failed_commands_change_nothing_and_runs_replay(cmds in proptest::collection::vec(cmd(), 1..12)) {
            let a = run(&cmds, 9);
            proptest::prop_assert_eq!(a, run(&cmds, 9));
        }
    }

    #[test]
    fn detection_sees_what_the_camera_sees_with_seeded_noise() {
        let mut s = sim(0.0, 0.0, 0);
        let obj = go_to_first_object(&mut s);
        let c = s.household().surface_of(&obj).unwrap().objects[0]
            .pose
            .center;
        let t = s.point_head(c);
        assert!(t > 0.0);
        let d = s.detect(&obj);
        assert!(d.objects.iter().any(|(n, _)| *n == obj));
        // Looking away, nothing is seen.
        let q = s.config();
        s.point_head([q.x, q.y - 2.0, 0.7]);
        assert!(s.detect(&obj).objects.is_empty());
        // Always-missing and always-hallucinating detectors.
        let mut blind = sim(1.0, 1.0, 0);
        let obj = go_to_first_object(&mut blind);
        blind.point_head(c);
        let d = blind.detect(&obj);
        assert_eq!(d.objects, vec![(obj.clone(), c)]);
        // Same seed, same detections.
        let run = |seed| {
            let mut s = sim(0.5, 0.5, seed);
            let obj = go_to_first_object(&mut s);
            s.point_head(c);
            (0..20)
                .map(|_| s.detect(&obj).objects.len())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
