//! The household world of cocotamp: the Housekeep placement data; households generated
//! from it (rooms, surfaces, occluders, objects, target and goal) as values that
//! serialise to readable JSON; their walls and doorways and geometry; a PR2-like robot,
//! base motion planning with RRT-Connect, and a simulator of the robot's commands.

pub mod architecture;
pub mod household;
pub mod household_file;
pub mod housekeep;
pub mod motion;
pub mod render;
pub mod robot;
pub mod scenario;
pub mod scene;
pub mod sim;

pub use architecture::{Architecture, Doorway};
pub use household::{class_of, GenerationParams, Geometry, Household, Layout, Placement};
pub use housekeep::{Housekeep, PlacementValues};
pub use motion::{MotionError, MotionParams, Path};
pub use robot::{Config, RobotModel};
pub use scene::HouseScene;
pub use sim::{Detection, Detector, SimError, SimParams, Simulator};
