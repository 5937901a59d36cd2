//! The hierarchical belief of CoCo-TAMP: where is the target? A room belief, a surface
//! belief per room, and occlusion-aware pose particles per (room, surface), updated by
//! a visibility-aware Bayes filter and, optionally, a co-location model that learns
//! from the *other* objects the robot sees. The crate knows nothing of planners, worlds
//! or language models: priors, similarities and visibility come in as numbers.
//!
//! ```
//! use belief::{BeliefParams, Observation, Region, RoomLayout, TargetBelief};
//! use rand::SeedableRng;
//! let face = Region::inset([0.0, 0.0], [0.7, 2.8], 0.735, 0.035);
//! let layout = vec![
//!     RoomLayout { name: "kitchen".into(), surfaces: vec![("table".into(), face), ("counter".into(), face)] },
//!     RoomLayout { name: "living_room".into(), surfaces: vec![("coffee_table".into(), face)] },
//! ];
//! let params = BeliefParams { particles: belief::ParticleParams { count: 500, ..Default::default() }, ..Default::default() };
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let mut b = TargetBelief::uniform("apple", &layout, &params, &mut rng).unwrap();
//! // Look at the whole kitchen table: no apple, but a banana (similar, s = 0.6).
//! let obs = Observation { room: 0, surface: 0, detected: None,
//!     co_detected: vec![belief::CoDetection { class: "banana".into(), strength: 0.6 }] };
//! b.update(&obs, &params, &mut rng, |_| true).unwrap();
//! assert!(b.surfaces(0).prob(0) < 0.5);        // the table was searched...
//! assert!(b.rooms().prob(0) > 0.5);            // ...but the banana says "kitchen"
//! ```

mod categorical;
mod hierarchy;
mod models;
mod particles;

pub use categorical::{Categorical, CategoricalError};
pub use hierarchy::{
    AppliedFactor, BeliefParams, CoDetection, Observation, RoomLayout, TargetBelief,
};
pub use models::{colocation_factor, DetectionModel, SimilarityMap};
pub use particles::{ParticleParams, ParticleUpdate, Particles, Region};
