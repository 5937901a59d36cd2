//! Heuristic implementations, one per file.

mod blind;
mod dtg;
mod goal_count;
mod landmarks;
mod reasonable;
mod relaxed;

pub use blind::Blind;
pub use goal_count::GoalCount;
pub use landmarks::{Landmark, LandmarkCount, LandmarkGraph};
pub use relaxed::{Relaxed, RelaxedKind};
