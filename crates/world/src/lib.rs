//! The household world of cocotamp: the Housekeep placement data, and households
//! generated from it (rooms, surfaces, occluders, objects, target and goal) as values
//! that serialise to readable JSON. Geometry queries, the robot and the simulator build
//! on these.

pub mod household;
pub mod housekeep;
pub mod render;

pub use household::{GenerationParams, Household, Layout, Placement};
pub use housekeep::Housekeep;
