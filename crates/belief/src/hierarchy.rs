//! The hierarchical belief of one target: bel(room) · bel(surface | room) · particles
//! per (room, surface) (the CoCo-TAMP paper's eq. 17–22, with `x_r, x_s` where it prints
//! `x_r, x_r`).

use crate::categorical::{Categorical, CategoricalError};
use crate::models::{colocation_factor, DetectionModel};
use crate::particles::{ParticleParams, Particles, Region};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// A room and its surfaces, with each surface's top-face region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoomLayout {
    /// Room name.
    pub name: String,
    /// Surface names and their regions.
    pub surfaces: Vec<(String, Region)>,
}

/// Parameters of the belief.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefParams {
    /// The detector's error rates.
    pub detection: DetectionModel,
    /// Particle filter parameters.
    pub particles: ParticleParams,
    /// Whether co-detections update the belief (the co-location model).
    pub colocation: bool,
    /// Classes whose co-detections are ignored (the correlation toggler's output).
    pub spread_classes: BTreeSet<String>,
    /// c_a of the detect cost c_a / p.
    pub detect_cost_base: f64,
    /// Upper clip of the detect cost.
    pub detect_cost_max: f64,
}

impl Default for BeliefParams {
    fn default() -> Self {
        BeliefParams {
            detection: DetectionModel::default(),
            particles: ParticleParams::default(),
            colocation: true,
            spread_classes: BTreeSet::new(),
            detect_cost_base: 1.0,
            detect_cost_max: 1e4,
        }
    }
}

/// A non-target object seen during a detect, with its co-location strength s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoDetection {
    /// Object class.
    pub class: String,
    /// s = sim(target, class), already mapped from the embedding similarity.
    pub strength: f64,
}

/// What one detect at a surface reported about the target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Inspected room index.
    pub room: usize,
    /// Inspected surface index within the room.
    pub surface: usize,
    /// The target's observed pose, when detected.
    pub detected: Option<[f64; 3]>,
    /// Other objects seen.
    pub co_detected: Vec<CoDetection>,
}

/// The co-location factors applied by one update, for traces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AppliedFactor {
    /// The co-detected class.
    pub class: String,
    /// Its strength.
    pub strength: f64,
}

/// The belief about where one target is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetBelief {
    /// The target's class.
    pub target: String,
    rooms: Categorical,
    surfaces: Vec<Categorical>,
    particles: Vec<Vec<Particles>>,
}

impl TargetBelief {
    /// A belief from priors: `room_prior` over rooms and `surface_priors[r]` over room
    /// r's surfaces (weights, normalised here), with uniform particles.
    pub fn new(
        target: &str,
        layout: &[RoomLayout],
        room_prior: &[f64],
        surface_priors: &[Vec<f64>],
        params: &BeliefParams,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, CategoricalError> {
        let rooms = Categorical::from_weights(
            layout.iter().map(|r| r.name.clone()).collect(),
            room_prior.to_vec(),
        )?;
        let surfaces = layout
            .iter()
            .zip(surface_priors)
            .map(|(r, w)| {
                Categorical::from_weights(
                    r.surfaces.iter().map(|s| s.0.clone()).collect(),
                    w.clone(),
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        if surfaces.len() != layout.len() {
            return Err(CategoricalError::Length(surface_priors.len(), layout.len()));
        }
        let particles = layout
            .iter()
            .map(|r| {
                r.surfaces
                    .iter()
                    .map(|(_, reg)| Particles::uniform(*reg, params.particles.count, rng))
                    .collect()
            })
            .collect();
        Ok(TargetBelief {
            target: target.to_string(),
            rooms,
            surfaces,
            particles,
        })
    }

    /// A belief with uniform priors (the Baseline).
    pub fn uniform(
        target: &str,
        layout: &[RoomLayout],
        params: &BeliefParams,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, CategoricalError> {
        let room = vec![1.0; layout.len()];
        let surf: Vec<Vec<f64>> = layout.iter().map(|r| vec![1.0; r.surfaces.len()]).collect();
        Self::new(target, layout, &room, &surf, params, rng)
    }

    /// bel(room).
    pub fn rooms(&self) -> &Categorical {
        &self.rooms
    }

    /// bel(surface | room r).
    pub fn surfaces(&self, r: usize) -> &Categorical {
        &self.surfaces[r]
    }

    /// The particles of (room r, surface s).
    pub fn particles(&self, r: usize, s: usize) -> &Particles {
        &self.particles[r][s]
    }

    /// v_s of (r, s).
    pub fn surface_visibility(&self, r: usize, s: usize) -> f64 {
        self.particles[r][s].visibility()
    }

    /// v_r: the seen fraction pooled over room r's surfaces.
    pub fn room_visibility(&self, r: usize) -> f64 {
        let (seen, total) = self.particles[r]
            .iter()
            .map(Particles::seen_counts)
            .fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
        seen as f64 / total.max(1) as f64
    }

    /// p = bel(s | r) · bel(r): the probability that a detect at (r, s) finds the target.
    pub fn detect_probability(&self, r: usize, s: usize) -> f64 {
        self.surfaces[r].prob(s) * self.rooms.prob(r)
    }

    /// DetectCost = c_a / p, clipped (the self-loop MDP cost of the CoCo-TAMP paper's appendix A).
    pub fn detect_cost(&self, r: usize, s: usize, params: &BeliefParams) -> f64 {
        let p = self.detect_probability(r, s);
        if p <= 0.0 {
            return params.detect_cost_max;
        }
        (params.detect_cost_base / p).min(params.detect_cost_max)
    }

    /// The Bayes update after a detect. `visible` tells whether the camera, from the
    /// pose it had, saw a point (in the frustum, in range, not occluded). Returns the
    /// co-location factors applied.
    pub fn update(
        &mut self,
        obs: &Observation,
        params: &BeliefParams,
        rng: &mut ChaCha8Rng,
        mut visible: impl FnMut([f64; 3]) -> bool,
    ) -> Result<Vec<AppliedFactor>, CategoricalError> {
        let (r, s) = (obs.room, obs.surface);
        let p = &mut self.particles[r][s];
        p.record_view(&mut visible);
        if let Some(pose) = obs.detected {
            p.collapse(pose);
            self.collapse_to(r, s);
            return Ok(Vec::new());
        }
        p.failed_detection(&params.particles, rng, &mut visible);
        let m = params.detection;
        let v_s = self.surface_visibility(r, s);
        let v_r = self.room_visibility(r);
        let ls: Vec<f64> = (0..self.surfaces[r].len())
            .map(|l| m.likelihood(l == s, false, v_s))
            .collect();
        self.surfaces[r].update(&ls)?;
        let lr: Vec<f64> = (0..self.rooms.len())
            .map(|l| m.likelihood(l == r, false, v_r))
            .collect();
        self.rooms.update(&lr)?;
        if !params.colocation {
            return Ok(Vec::new());
        }
        let mut applied = Vec::new();
        for c in &obs.co_detected {
            if c.class == self.target || params.spread_classes.contains(&c.class) {
                continue;
            }
            self.apply_colocation(r, s, c.strength)?;
            applied.push(AppliedFactor {
                class: c.class.clone(),
                strength: c.strength,
            });
        }
        Ok(applied)
    }

    /// Multiplies by the co-location factor for an object seen at (r, s), at surface
    /// level (over room r's surfaces) and at room level.
    pub fn apply_colocation(
        &mut self,
        r: usize,
        s: usize,
        strength: f64,
    ) -> Result<(), CategoricalError> {
        let ns = self.surfaces[r].len();
        let fs: Vec<f64> = (0..ns)
            .map(|l| colocation_factor(strength, ns, l, s))
            .collect();
        self.surfaces[r].update(&fs)?;
        let nr = self.rooms.len();
        let fr: Vec<f64> = (0..nr)
            .map(|l| colocation_factor(strength, nr, l, r))
            .collect();
        self.rooms.update(&fr)
    }

    fn collapse_to(&mut self, r: usize, s: usize) {
        let one_hot = |n: usize, i: usize| {
            (0..n)
                .map(|k| f64::from(u8::from(k == i)))
                .collect::<Vec<_>>()
        };
        let nr = self.rooms.len();
        self.rooms
            .set(&one_hot(nr, r), 0.0)
            .expect("one-hot is valid");
        let ns = self.surfaces[r].len();
        self.surfaces[r]
            .set(&one_hot(ns, s), 0.0)
            .expect("one-hot is valid");
    }

    /// An external update (LGBU): the room belief from someone else's weights, with a floor.
    pub fn set_rooms(&mut self, weights: &[f64], floor: f64) -> Result<(), CategoricalError> {
        self.rooms.set(weights, floor)
    }

    /// An external update (LGBU) of room r's surface belief.
    pub fn set_surfaces(
        &mut self,
        r: usize,
        weights: &[f64],
        floor: f64,
    ) -> Result<(), CategoricalError> {
        self.surfaces[r].set(weights, floor)
    }
}
