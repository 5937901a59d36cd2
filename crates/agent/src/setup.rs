//! The two setups an episode can run in: how households are generated and what the
//! episode's parameters default to.
//!
//! - **realistic** (the default): walls with doorways, RRT base paths, a detector that
//!   misses and hallucinates at 1 %, min-max placement values over all annotated
//!   objects, distinct object types, one planning level, co-location from every object
//!   seen at every look, 2000 pose particles per surface, a cap of 100 replans.
//! - **paper**: the authors' simulation (MysEcho/mesh-cocotamp) as far as it is a
//!   setup rather than a bug: their room grid, start and surface placement with no
//!   walls and straight-line (teleported) base motion, placements from positively
//!   scored annotations with duplicate types, an exact detector (the belief still
//!   models 1 % errors), 9000 particles per surface, the planner's first level
//!   ignoring `AtBConf` (PDDLStream's `ABSTRIPSLayer(pos_pre=['AtBConf'])`),
//!   co-location applied once per object for objects in the line of sight of the
//!   inspected surface, and a cap of 300 replans instead of none.

use crate::executive::EpisodeParams;
use serde::{Deserialize, Serialize};
use world::{GenerationParams, Geometry, Layout, Placement, PlacementValues};

/// A setup (see the module's documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Setup {
    /// Walls, RRT, noise: today's world.
    #[default]
    Realistic,
    /// The authors' simulation.
    Paper,
}

/// Detect-cost tie-break of the paper setup, per metre (a look's cost is at least 1,
/// so 30 m of house adds at most 0.03).
pub const PAPER_TIE_BREAK: f64 = 0.001;

impl Setup {
    /// Every setup, by name.
    pub const ALL: [(&'static str, Setup); 2] =
        [("realistic", Setup::Realistic), ("paper", Setup::Paper)];

    /// Parses `realistic` or `paper`.
    pub fn parse(s: &str) -> Result<Setup, String> {
        Setup::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, v)| *v)
            .ok_or_else(|| format!("unknown setup `{s}`: expected realistic or paper"))
    }

    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            Setup::Realistic => "realistic",
            Setup::Paper => "paper",
        }
    }

    /// Whether this is the default setup.
    pub fn is_realistic(&self) -> bool {
        *self == Setup::Realistic
    }

    /// How the household of `layout` and `seed` is generated.
    pub fn generation(&self, layout: Layout, seed: u64, placement: Placement) -> GenerationParams {
        let base = GenerationParams {
            placement,
            ..GenerationParams::new(layout, seed)
        };
        match self {
            Setup::Realistic => base,
            Setup::Paper => GenerationParams {
                values: PlacementValues::Positive,
                duplicates: true,
                geometry: Geometry::Paper,
                ..base
            },
        }
    }

    /// The episode parameters it starts from.
    pub fn episode(&self) -> EpisodeParams {
        let base = EpisodeParams::default();
        match self {
            Setup::Realistic => base,
            Setup::Paper => {
                let mut p = base;
                p.max_replans = self.max_replans();
                p.belief.particles.count = 9000;
                p.sim.p_fn = 0.0;
                p.sim.p_fp = 0.0;
                p.motion.teleport = true;
                p.hierarchy = vec![planner::Layer::positive(&["atbconf"])];
                p.colocation_once = true;
                p.detect_tie_break = PAPER_TIE_BREAK;
                p
            }
        }
    }

    /// Its replan cap.
    pub fn max_replans(&self) -> usize {
        match self {
            Setup::Realistic => 100,
            Setup::Paper => 300,
        }
    }
}

impl std::fmt::Display for Setup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setups_parse_by_name_and_differ_where_documented() {
        assert_eq!(Setup::parse("paper").unwrap(), Setup::Paper);
        assert!(Setup::parse("Paper").is_err());
        assert_eq!(Setup::Realistic.episode(), EpisodeParams::default());
        let p = Setup::Paper.episode();
        assert_eq!((p.sim.p_fn, p.sim.p_fp), (0.0, 0.0));
        assert!(p.motion.teleport && p.colocation_once);
        assert_eq!(p.belief.particles.count, 9000);
        let g = Setup::Paper.generation(Layout::PAPER[0], 3, Placement::Commonsense);
        assert_eq!(g.geometry, Geometry::Paper);
        assert!(g.duplicates);
    }
}
