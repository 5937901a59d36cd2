//! Checks of episode parameters, so that a value that would hang, panic or make an
//! episode meaningless is refused before anything runs.

use crate::executive::EpisodeParams;

/// A parameter out of its range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("episode parameter `{name}` = {value}: {expected}")]
pub struct InvalidParameter {
    /// Its name in the records (`motion.step`).
    pub name: String,
    /// The value given.
    pub value: String,
    /// What it must be.
    pub expected: String,
}

/// Collects the first violation.
struct Check(Result<(), InvalidParameter>);

impl Check {
    fn range(&mut self, name: &str, v: f64, lo: f64, hi: f64, open_lo: bool) -> &mut Self {
        let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
        if self.0.is_ok() && !ok {
            let bound = if open_lo { "above" } else { "at least" };
            self.0 = Err(InvalidParameter {
                name: name.into(),
                value: v.to_string(),
                expected: format!("a number {bound} {lo} and at most {hi}"),
            });
        }
        self
    }

    fn count(&mut self, name: &str, v: usize, lo: usize, hi: usize) -> &mut Self {
        if self.0.is_ok() && !(lo..=hi).contains(&v) {
            self.0 = Err(InvalidParameter {
                name: name.into(),
                value: v.to_string(),
                expected: format!("a whole number from {lo} to {hi}"),
            });
        }
        self
    }
}

impl EpisodeParams {
    /// The search preset `search` names (an error naming the presets if none).
    pub fn search_config(&self) -> Result<planner::SearchConfig, InvalidParameter> {
        planner::SearchConfig::preset(&self.search).ok_or_else(|| {
            let names: Vec<&str> = planner::PRESETS.iter().map(|(n, _)| *n).collect();
            InvalidParameter {
                name: "search".into(),
                value: format!("{:?}", self.search),
                expected: format!("one of {}", names.join(", ")),
            }
        })
    }

    /// Checks every parameter's range and the search preset's name.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.search_config()?;
        let (m, r, b) = (&self.motion, &self.sim.robot, &self.belief);
        let mut c = Check(Ok(()));
        c.count("max_replans", self.max_replans, 0, 100_000)
            .count("candidates", self.candidates, 1, 1000)
            .count("snapshot_particles", self.snapshot_particles, 0, 100_000)
            .count("belief.particles.count", b.particles.count, 1, 1_000_000)
            .count("motion.max_samples", m.max_samples, 1, 10_000_000)
            .count(
                "motion.shortcut_attempts",
                m.shortcut_attempts,
                0,
                1_000_000,
            )
            .range("plan_time_limit", self.plan_time_limit, 0.0, 1e6, true)
            .range("stream_failure", self.stream_failure, 0.0, 1.0, false)
            .range("detect_tie_break", self.detect_tie_break, 0.0, 1e3, false)
            .range("sim.p_fn", self.sim.p_fn, 0.0, 1.0, false)
            .range("sim.p_fp", self.sim.p_fp, 0.0, 1.0, false)
            .range("belief.detection.p_fn", b.detection.p_fn, 0.0, 1.0, false)
            .range("belief.detection.p_fp", b.detection.p_fp, 0.0, 1.0, false)
            .range(
                "belief.detect_cost_base",
                b.detect_cost_base,
                0.0,
                1e9,
                true,
            )
            .range("belief.detect_cost_max", b.detect_cost_max, 0.0, 1e12, true)
            .range("motion.step", m.step, 0.0, 1e3, true)
            .range("motion.resolution", m.resolution, 1e-4, 1e2, false)
            .range("motion.theta_weight", m.theta_weight, 0.0, 1e3, false)
            .range("motion.doorway_bias", m.doorway_bias, 0.0, 1.0, false)
            .range("sim.robot.linear_speed", r.linear_speed, 0.0, 1e3, true)
            .range("sim.robot.angular_speed", r.angular_speed, 0.0, 1e3, true)
            .range("sim.robot.head_speed", r.head_speed, 0.0, 1e3, true)
            .range("sim.robot.radius", r.radius, 0.0, 5.0, true)
            .range("sim.robot.pick_time", r.pick_time, 0.0, 1e6, false)
            .range("sim.robot.place_time", r.place_time, 0.0, 1e6, false)
            .range("sim.robot.detect_time", r.detect_time, 0.0, 1e6, false);
        c.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_and_values_that_would_hang_or_panic_do_not() {
        assert_eq!(EpisodeParams::default().validate(), Ok(()));
        assert_eq!(crate::Setup::Paper.episode().validate(), Ok(()));
        let mut p = EpisodeParams::default();
        p.motion.resolution = 0.0;
        assert_eq!(p.validate().unwrap_err().name, "motion.resolution");
        let p = EpisodeParams {
            plan_time_limit: -1.0,
            ..EpisodeParams::default()
        };
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("plan_time_limit"));
        let mut p = EpisodeParams::default();
        p.sim.p_fn = 2.0;
        assert_eq!(p.validate().unwrap_err().name, "sim.p_fn");
        let p = EpisodeParams {
            search: "nosuch".into(),
            ..EpisodeParams::default()
        };
        assert!(p.validate().unwrap_err().expected.contains("astar-ff"));
        let mut p = EpisodeParams::default();
        p.sim.robot.linear_speed = f64::NAN;
        assert_eq!(p.validate().unwrap_err().name, "sim.robot.linear_speed");
    }
}
