//! The CoCo-TAMP agent (the CoCo-TAMP paper's appendix A): the household domain
//! and stream files, read by the general planner; the samplers behind the streams over
//! the world crate ([`samplers`]); the streams bound to them and the planning problem
//! built from the robot's knowledge and belief ([`bindings`]); and the replanning
//! executive that runs an episode in the simulator ([`executive`]).

pub mod bindings;
mod error;
pub mod executive;
pub mod params;
pub mod samplers;
pub mod setup;

pub use error::{AdviceError, EpisodeError};
pub use setup::Setup;

/// The household domain (`pddl/domain.pddl`).
pub const DOMAIN: &str = include_str!("../pddl/domain.pddl");
/// The household streams (`pddl/stream.pddl`).
pub const STREAMS: &str = include_str!("../pddl/stream.pddl");

/// The parsed domain and stream files (they are part of the program: a parse error is
/// a bug, reported with its location).
pub fn domain() -> Result<(pddl::Domain, pddl::StreamFile), pddl::ParseError> {
    let d = pddl::parse_domain(&pddl::Source::new("agent/pddl/domain.pddl", DOMAIN))?;
    let s = pddl::parse_streams(&pddl::Source::new("agent/pddl/stream.pddl", STREAMS), &d)?;
    Ok((d, s))
}
