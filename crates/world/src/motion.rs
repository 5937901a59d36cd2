//! Base motion planning: RRT-Connect (Kuffner and LaValle 2000) in (x, y, θ) with a
//! seeded RNG and a sample budget, straight-line edges checked at a fixed resolution
//! against walls and furniture inflated by the footprint (and the held object), then
//! random shortcutting.
//!
//! Samples are uniform over the floor, except that a fraction (`doorway_bias`) are
//! drawn around doorway centres: the doorways are the narrow passages of a house, and
//! uniform samples land in them about once in two thousand draws.

use crate::robot::{wrap, Config, RobotModel};
use crate::scene::HouseScene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Planner parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionParams {
    /// Longest edge an extension adds, in the metric below (metres).
    pub step: f64,
    /// Spacing of collision checks along an edge (metres).
    pub resolution: f64,
    /// Metres per radian of heading in the distance metric.
    pub theta_weight: f64,
    /// Samples before giving up.
    pub max_samples: usize,
    /// Fraction of samples drawn around doorways.
    pub doorway_bias: f64,
    /// Shortcutting attempts on a found path.
    pub shortcut_attempts: usize,
    /// Straight-line motion that ignores obstacles between its ends (the authors'
    /// `teleport=True`): a path is just start and goal, both still collision-free.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub teleport: bool,
}

impl Default for MotionParams {
    fn default() -> Self {
        MotionParams {
            step: 1.5,
            resolution: 0.05,
            theta_weight: 0.3,
            max_samples: 20_000,
            doorway_bias: 0.2,
            shortcut_attempts: 200,
            teleport: false,
        }
    }
}

/// A path of base configurations joined by straight edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Waypoints, start first.
    pub configs: Vec<Config>,
}

impl Path {
    /// Length of the base's track, metres.
    pub fn length(&self) -> f64 {
        self.configs
            .windows(2)
            .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
            .sum()
    }

    /// Total turning, radians.
    pub fn rotation(&self) -> f64 {
        self.configs
            .windows(2)
            .map(|w| wrap(w[1].theta - w[0].theta).abs())
            .sum()
    }

    /// Execution time: length / linear speed + rotation / angular speed.
    pub fn duration(&self, model: &RobotModel) -> f64 {
        self.length() / model.linear_speed + self.rotation() / model.angular_speed
    }
}

/// Why no path was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// The start is in collision.
    #[error("the start configuration ({:.2}, {:.2}, {:.2}) is in collision", .0.x, .0.y, .0.theta)]
    StartInCollision(Config),
    /// The goal is in collision.
    #[error("the goal configuration ({:.2}, {:.2}, {:.2}) is in collision", .0.x, .0.y, .0.theta)]
    GoalInCollision(Config),
    /// The budget ran out.
    #[error("no path found within {0} samples")]
    NoPath(usize),
}

/// The configuration space of the base in one household.
pub struct BaseSpace<'a> {
    /// The geometry.
    pub scene: &'a HouseScene,
    /// The robot.
    pub model: &'a RobotModel,
    /// Full size of the held object, if any.
    pub held: Option<[f64; 3]>,
    /// Planner parameters.
    pub params: &'a MotionParams,
}

impl BaseSpace<'_> {
    /// Whether `q` is collision-free.
    pub fn valid(&self, q: &Config) -> bool {
        !self.scene.base_collides(self.model, q, self.held)
    }

    /// The planner's metric.
    pub fn distance(&self, a: &Config, b: &Config) -> f64 {
        (b.x - a.x).hypot(b.y - a.y) + self.params.theta_weight * wrap(b.theta - a.theta).abs()
    }

    /// Whether the straight edge `a → b` is collision-free (`a` assumed valid).
    pub fn edge_valid(&self, a: &Config, b: &Config) -> bool {
        let n = (self.distance(a, b) / self.params.resolution)
            .ceil()
            .max(1.0) as usize;
        (1..=n).all(|i| self.valid(&lerp(a, b, i as f64 / n as f64)))
    }

    /// Plans a path from `start` to `goal` with RNG `seed`.
    pub fn plan(&self, start: Config, goal: Config, seed: u64) -> Result<Path, MotionError> {
        if !self.valid(&start) {
            return Err(MotionError::StartInCollision(start));
        }
        if !self.valid(&goal) {
            return Err(MotionError::GoalInCollision(goal));
        }
        if self.params.teleport {
            return Ok(Path {
                configs: vec![start, goal],
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut path = if self.edge_valid(&start, &goal) {
            vec![start, goal]
        } else {
            self.rrt_connect(start, goal, &mut rng)?
        };
        self.shortcut(&mut path, &mut rng);
        Ok(Path { configs: path })
    }

    fn rrt_connect(
        &self,
        start: Config,
        goal: Config,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Config>, MotionError> {
        let mut a = Tree::new(start);
        let mut b = Tree::new(goal);
        for i in 0..self.params.max_samples {
            let q = self.sample(rng);
            if let Some(new) = self.extend(&mut a, &q) {
                let target = a.nodes[new];
                if let Some(reached) = self.connect(&mut b, &target) {
                    let (from_start, from_goal) = if i % 2 == 0 {
                        (a.path_to(new), b.path_to(reached))
                    } else {
                        (b.path_to(reached), a.path_to(new))
                    };
                    let mut path = from_start;
                    path.extend(from_goal.into_iter().rev().skip(1));
                    return Ok(path);
                }
            }
            std::mem::swap(&mut a, &mut b);
        }
        Err(MotionError::NoPath(self.params.max_samples))
    }

    /// One step from the node nearest `q` toward it; the new node's index.
    fn extend(&self, t: &mut Tree, q: &Config) -> Option<usize> {
        let near = t.nearest(q, self);
        let from = t.nodes[near];
        let d = self.distance(&from, q);
        let to = if d <= self.params.step {
            *q
        } else {
            lerp(&from, q, self.params.step / d)
        };
        self.edge_valid(&from, &to).then(|| t.add(to, near))
    }

    /// Extends toward `q` until it is reached (its index) or blocked (None).
    fn connect(&self, t: &mut Tree, q: &Config) -> Option<usize> {
        loop {
            let new = self.extend(t, q)?;
            if self.distance(&t.nodes[new], q) < 1e-9 {
                return Some(new);
            }
        }
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> Config {
        let doors = &self.scene.architecture.doorways;
        let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        if !doors.is_empty() && rng.random::<f64>() < self.params.doorway_bias {
            let d = doors[rng.random_range(0..doors.len())];
            let across = Normal::new(0.0, 0.5).expect("valid sigma").sample(rng);
            let along = Normal::new(0.0, 0.15).expect("valid sigma").sample(rng);
            let (dx, dy) = if d.along_x {
                (along, across)
            } else {
                (across, along)
            };
            return Config::new(d.center[0] + dx, d.center[1] + dy, theta);
        }
        let (lo, hi) = self.scene.floor;
        Config::new(
            rng.random_range(lo[0]..hi[0]),
            rng.random_range(lo[1]..hi[1]),
            theta,
        )
    }

    /// Random shortcuts, alternately between two waypoints and between two points
    /// anywhere on the path (which pulls it taut around corners).
    fn shortcut(&self, path: &mut Vec<Config>, rng: &mut ChaCha8Rng) {
        for k in 0..self.params.shortcut_attempts {
            if path.len() < 3 {
                return;
            }
            if k % 2 == 0 {
                let i = rng.random_range(0..path.len() - 2);
                let j = rng.random_range(i + 2..path.len());
                if self.edge_valid(&path[i], &path[j]) {
                    path.drain(i + 1..j);
                }
                continue;
            }
            let cum: Vec<f64> = std::iter::once(0.0)
                .chain(path.windows(2).scan(0.0, |acc, w| {
                    *acc += self.distance(&w[0], &w[1]);
                    Some(*acc)
                }))
                .collect();
            let total = *cum.last().expect("non-empty");
            let (mut t1, mut t2) = (rng.random_range(0.0..total), rng.random_range(0.0..total));
            if t1 > t2 {
                std::mem::swap(&mut t1, &mut t2);
            }
            let at = |t: f64| {
                let i = cum.partition_point(|&c| c <= t).clamp(1, path.len() - 1);
                let seg = cum[i] - cum[i - 1];
                let f = if seg > 0.0 {
                    (t - cum[i - 1]) / seg
                } else {
                    0.0
                };
                (i, lerp(&path[i - 1], &path[i], f))
            };
            let ((i, a), (j, b)) = (at(t1), at(t2));
            // Sub-edges are checked again: their samples differ from the edge's.
            if j > i
                && self.edge_valid(&a, &b)
                && self.edge_valid(&path[i - 1], &a)
                && self.edge_valid(&b, &path[j])
            {
                path.splice(i..j, [a, b]);
            }
        }
        path.dedup_by(|b, a| self.distance(a, b) < 1e-9);
    }
}

/// The configuration a fraction `t` of the way from `a` to `b` (shortest turn).
pub fn lerp(a: &Config, b: &Config, t: f64) -> Config {
    Config::new(
        a.x + (b.x - a.x) * t,
        a.y + (b.y - a.y) * t,
        a.theta + wrap(b.theta - a.theta) * t,
    )
}

struct Tree {
    nodes: Vec<Config>,
    parent: Vec<usize>,
}

impl Tree {
    fn new(root: Config) -> Tree {
        Tree {
            nodes: vec![root],
            parent: vec![0],
        }
    }

    fn add(&mut self, q: Config, parent: usize) -> usize {
        self.nodes.push(q);
        self.parent.push(parent);
        self.nodes.len() - 1
    }

    fn nearest(&self, q: &Config, space: &BaseSpace) -> usize {
        let mut best = (0, f64::MAX);
        for (i, n) in self.nodes.iter().enumerate() {
            let d = space.distance(n, q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    /// Root-to-node configurations.
    fn path_to(&self, mut i: usize) -> Vec<Config> {
        let mut out = vec![self.nodes[i]];
        while i != 0 {
            i = self.parent[i];
            out.push(self.nodes[i]);
        }
        out.reverse();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Household, Layout};

    fn house(layout: &str, seed: u64) -> Household {
        Household::sample(Layout::parse(layout).unwrap(), seed).unwrap()
    }

    /// The centre of each room, a free spot in every layout.
    fn centre(h: &Household, room: usize) -> Config {
        Config::new(h.rooms[room].center[0], h.rooms[room].center[1], 0.0)
    }

    #[test]
    fn finds_valid_paths_between_every_pair_of_rooms() {
        let h = house("8/32", 1);
        let scene = HouseScene::new(&h);
        let model = RobotModel::default();
        let params = MotionParams::default();
        let space = BaseSpace {
            scene: &scene,
            model: &model,
            held: None,
            params: &params,
        };
        for a in 0..8 {
            for b in 0..8 {
                if a == b {
                    continue;
                }
                let p = space
                    .plan(centre(&h, a), centre(&h, b), (a * 8 + b) as u64)
                    .unwrap();
                assert_eq!(p.configs.first(), Some(&centre(&h, a)));
                assert_eq!(p.configs.last(), Some(&centre(&h, b)));
                for w in p.configs.windows(2) {
                    assert!(space.edge_valid(&w[0], &w[1]));
                }
                let straight = (h.rooms[a].center[0] - h.rooms[b].center[0])
                    .hypot(h.rooms[a].center[1] - h.rooms[b].center[1]);
                assert!(p.length() >= straight - 1e-9);
            }
        }
    }

    #[test]
    fn same_seed_same_path_and_blocked_goals_are_errors() {
        let h = house("4/16", 0);
        let scene = HouseScene::new(&h);
        let model = RobotModel::default();
        let params = MotionParams::default();
        let space = BaseSpace {
            scene: &scene,
            model: &model,
            held: Some([0.07; 3]),
            params: &params,
        };
        let (s, g) = (centre(&h, 0), centre(&h, 3));
        assert_eq!(space.plan(s, g, 7).unwrap(), space.plan(s, g, 7).unwrap());
        let surf = h.rooms[1].surfaces[0].body.center;
        let blocked = Config::new(surf[0], surf[1], 0.0);
        assert_eq!(
            space.plan(s, blocked, 7),
            Err(MotionError::GoalInCollision(blocked))
        );
        let tiny = MotionParams {
            max_samples: 3,
            ..MotionParams::default()
        };
        let space = BaseSpace {
            params: &tiny,
            ..space
        };
        assert_eq!(space.plan(s, g, 7), Err(MotionError::NoPath(3)));
    }

    #[test]
    fn duration_counts_driving_and_turning() {
        let model = RobotModel::default();
        let p = Path {
            configs: vec![
                Config::new(0.0, 0.0, 0.0),
                Config::new(1.0, 0.0, 0.0),
                Config::new(1.0, 0.0, 1.0),
            ],
        };
        assert!((p.duration(&model) - (1.0 / 0.25 + 1.0 / 0.5)).abs() < 1e-12);
    }
}
