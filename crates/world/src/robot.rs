//! A PR2-like mobile manipulator, simplified: a disc footprint, a pan/tilt head camera
//! at a fixed height above the base centre, and a reach model for top grasps.
//!
//! Reach model (documented simplification of an arm with inverse kinematics): a point
//! can be grasped or placed when its horizontal distance from the base centre is within
//! `reach`, its height within `reach_height`, and it lies in the front half-plane of
//! the base (bearing within ±90°). Grasps come from the top, so the space above the
//! object must be free. A held object rides at `held_offset` in the base frame and is
//! collision-checked with the scene on every motion.

use serde::{Deserialize, Serialize};

/// A base configuration: position and heading (radians, counter-clockwise from +x).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians in (−π, π].
    pub theta: f64,
}

impl Config {
    /// A configuration with its heading wrapped to (−π, π].
    pub fn new(x: f64, y: f64, theta: f64) -> Config {
        Config {
            x,
            y,
            theta: wrap(theta),
        }
    }

    /// The point `offset` (forward, left, up) of the base frame, in the world.
    pub fn transform(&self, offset: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.theta.sin_cos();
        [
            self.x + c * offset[0] - s * offset[1],
            self.y + s * offset[0] + c * offset[1],
            offset[2],
        ]
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

/// The robot's dimensions, reach and speeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotModel {
    /// Footprint radius, metres (the PR2 base is 0.668 m square; its arms tucked).
    pub radius: f64,
    /// Height of the footprint column, metres.
    pub height: f64,
    /// Head camera height above the floor, metres.
    pub camera_height: f64,
    /// Horizontal reach from the base centre (min, max), metres.
    pub reach: (f64, f64),
    /// Heights the gripper reaches (min, max), metres.
    pub reach_height: (f64, f64),
    /// Where a held object rides, in the base frame (forward, left, up), metres.
    pub held_offset: [f64; 3],
    /// Base speed, m/s.
    pub linear_speed: f64,
    /// Base turning speed, rad/s.
    pub angular_speed: f64,
    /// Head pan/tilt speed, rad/s.
    pub head_speed: f64,
    /// Duration of a pick, seconds.
    pub pick_time: f64,
    /// Duration of a place, seconds.
    pub place_time: f64,
    /// Duration of a detection, seconds.
    pub detect_time: f64,
}

impl Default for RobotModel {
    fn default() -> Self {
        RobotModel {
            radius: 0.35,
            height: 1.5,
            camera_height: 1.35,
            reach: (0.3, 1.0),
            reach_height: (0.3, 1.3),
            held_offset: [0.45, 0.0, 1.0],
            linear_speed: 0.25,
            angular_speed: 0.5,
            head_speed: 1.0,
            pick_time: 2.0,
            place_time: 2.0,
            detect_time: 1.0,
        }
    }
}

impl RobotModel {
    /// Whether the gripper reaches `point` from base configuration `q`.
    pub fn reaches(&self, q: &Config, point: [f64; 3]) -> bool {
        let (dx, dy) = (point[0] - q.x, point[1] - q.y);
        let d = (dx * dx + dy * dy).sqrt();
        let bearing = wrap(dy.atan2(dx) - q.theta);
        d >= self.reach.0
            && d <= self.reach.1
            && point[2] >= self.reach_height.0
            && point[2] <= self.reach_height.1
            && bearing.abs() <= std::f64::consts::FRAC_PI_2
    }

    /// The head camera's optical centre at `q`.
    pub fn camera_position(&self, q: &Config) -> [f64; 3] {
        [q.x, q.y, self.camera_height]
    }

    /// Time to drive from `a` to `b` in a straight line, turning on the way.
    pub fn move_time(&self, a: &Config, b: &Config) -> f64 {
        let d = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
        d / self.linear_speed + wrap(b.theta - a.theta).abs() / self.angular_speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_is_a_front_annulus_in_a_height_band() {
        let m = RobotModel::default();
        let q = Config::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(m.reaches(&q, [0.0, 0.8, 0.74]));
        assert!(!m.reaches(&q, [0.0, -0.8, 0.74]), "behind");
        assert!(!m.reaches(&q, [0.0, 1.2, 0.74]), "too far");
        assert!(!m.reaches(&q, [0.0, 0.1, 0.74]), "too close");
        assert!(!m.reaches(&q, [0.0, 0.8, 1.6]), "too high");
    }

    #[test]
    fn frames_and_times() {
        let q = Config::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let p = q.transform([0.5, 0.0, 1.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.5).abs() < 1e-12 && p[2] == 1.0);
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        let m = RobotModel::default();
        let t = m.move_time(&Config::new(0.0, 0.0, 0.0), &Config::new(1.0, 0.0, 1.0));
        assert!((t - (4.0 + 2.0)).abs() < 1e-12);
    }
}
