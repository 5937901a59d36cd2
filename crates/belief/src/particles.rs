//! Occlusion-aware pose particles on one surface (the CoCo-TAMP paper's Algorithm 1).
//!
//! Storage is structure-of-arrays. A failed detection jitters every particle
//! (σ = 0.05, 0.05, 0.001 m by default), gives the particles the camera saw a weight
//! of ~0 and resamples, so the mass moves to where the camera could not see — behind
//! occluders. A fixed set of reference points (the initial particles) records which
//! parts of the surface have ever been seen: their seen fraction is the surface's
//! visibility v_s.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// An axis-aligned top face: the region particles live in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Minimum corner (x, y).
    pub min: [f64; 2],
    /// Maximum corner (x, y).
    pub max: [f64; 2],
    /// Height of the particles (surface top + half the object size).
    pub z: f64,
}

impl Region {
    /// A surface's top face inset by `inset` on every side (half the object's size).
    pub fn inset(min: [f64; 2], max: [f64; 2], z: f64, inset: f64) -> Self {
        let mid = |a: f64, b: f64| (a + b) / 2.0;
        let lo = |a: f64, b: f64| (a + inset).min(mid(a, b));
        let hi = |a: f64, b: f64| (b - inset).max(mid(a, b));
        Region {
            min: [lo(min[0], max[0]), lo(min[1], max[1])],
            max: [hi(min[0], max[0]), hi(min[1], max[1])],
            z,
        }
    }

    fn clamp(&self, x: f64, y: f64) -> (f64, f64) {
        (
            x.clamp(self.min[0], self.max[0]),
            y.clamp(self.min[1], self.max[1]),
        )
    }
}

/// Parameters of the particle filter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleParams {
    /// Particles per (target, surface); the authors used 9000.
    pub count: usize,
    /// Jitter standard deviations (x, y, z), metres.
    pub sigma: [f64; 3],
    /// Weight given to a particle the camera saw without detecting the object.
    pub seen_weight: f64,
    /// How a failed detection updates the particles.
    #[serde(default)]
    pub update: ParticleUpdate,
}

/// How a failed detection updates the particles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleUpdate {
    /// Jitter (kept on the surface), weigh what the camera saw down, resample; the
    /// surface's visibility is the share of its reference points ever seen.
    #[default]
    Resample,
    /// The authors' simulation (`CoDetect.failed_update`): the particles the camera
    /// saw, judged where they were, are removed and the others jittered (not kept on
    /// the surface), never resampled; the visibility is the removed share of the
    /// initial particles (their `calculate_vis` count).
    Remove,
}

impl Default for ParticleParams {
    fn default() -> Self {
        ParticleParams {
            count: 9000,
            sigma: [0.05, 0.05, 0.001],
            seen_weight: 1e-6,
            update: ParticleUpdate::Resample,
        }
    }
}

/// Particles of one target on one surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    region: Region,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    ref_x: Vec<f64>,
    ref_y: Vec<f64>,
    ref_seen: Vec<bool>,
    seen_count: usize,
    collapsed: bool,
    /// Particles removed by [`ParticleUpdate::Remove`] updates, if any ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    removed: Option<usize>,
}

impl Particles {
    /// `count` particles uniform on `region`.
    pub fn uniform(region: Region, count: usize, rng: &mut ChaCha8Rng) -> Self {
        let count = count.max(1);
        let mut x = Vec::with_capacity(count);
        let mut y = Vec::with_capacity(count);
        for _ in 0..count {
            x.push(rng.random_range(region.min[0]..=region.max[0]));
            y.push(rng.random_range(region.min[1]..=region.max[1]));
        }
        Particles {
            region,
            ref_x: x.clone(),
            ref_y: y.clone(),
            ref_seen: vec![false; count],
            seen_count: 0,
            z: vec![region.z; count],
            w: vec![1.0 / count as f64; count],
            x,
            y,
            collapsed: false,
            removed: None,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles (only after [`ParticleUpdate::Remove`] updates
    /// removed them all).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Particle `i` as (x, y, z, weight).
    pub fn get(&self, i: usize) -> (f64, f64, f64, f64) {
        (self.x[i], self.y[i], self.z[i], self.w[i])
    }

    /// The fraction of the surface seen so far (v_s).
    pub fn visibility(&self) -> f64 {
        let (seen, total) = self.seen_counts();
        seen as f64 / total as f64
    }

    /// Number of reference points seen, and their total (to pool v_r over a room);
    /// after [`ParticleUpdate::Remove`] updates, the particles removed and the initial
    /// count.
    pub fn seen_counts(&self) -> (usize, usize) {
        (self.removed.unwrap_or(self.seen_count), self.ref_seen.len())
    }

    /// Whether a detection collapsed the particles onto a pose.
    pub fn is_collapsed(&self) -> bool {
        self.collapsed
    }

    /// Records which reference points `visible` says the camera sees, and returns the
    /// fraction of the surface visible from this view.
    pub fn record_view(&mut self, mut visible: impl FnMut([f64; 3]) -> bool) -> f64 {
        let mut in_view = 0;
        for i in 0..self.ref_x.len() {
            if visible([self.ref_x[i], self.ref_y[i], self.region.z]) {
                in_view += 1;
                if !self.ref_seen[i] {
                    self.ref_seen[i] = true;
                    self.seen_count += 1;
                }
            }
        }
        in_view as f64 / self.ref_x.len() as f64
    }

    /// Algorithm 1 after a failed detection: jitter, down-weight what the camera saw,
    /// resample (systematic), renormalise. Returns the mass (before the update) that
    /// was visible.
    pub fn failed_detection(
        &mut self,
        params: &ParticleParams,
        rng: &mut ChaCha8Rng,
        mut visible: impl FnMut([f64; 3]) -> bool,
    ) -> f64 {
        if self.collapsed {
            return 0.0;
        }
        if params.update == ParticleUpdate::Remove {
            return self.remove_seen(params, rng, visible);
        }
        let n = self.len();
        let normal = |s: f64| Normal::new(0.0, s.max(1e-12)).expect("finite sigma");
        let (nx, ny, nz) = (
            normal(params.sigma[0]),
            normal(params.sigma[1]),
            normal(params.sigma[2]),
        );
        let mut seen_mass = 0.0;
        for i in 0..n {
            let (x, y) = self
                .region
                .clamp(self.x[i] + nx.sample(rng), self.y[i] + ny.sample(rng));
            self.x[i] = x;
            self.y[i] = y;
            self.z[i] = self.region.z + nz.sample(rng);
            if visible([x, y, self.z[i]]) {
                seen_mass += self.w[i];
                self.w[i] *= params.seen_weight;
            }
        }
        self.resample(rng);
        seen_mass
    }

    /// [`ParticleUpdate::Remove`]: the particles `visible` sees where they are go, the
    /// others are jittered; returns the mass seen.
    fn remove_seen(
        &mut self,
        params: &ParticleParams,
        rng: &mut ChaCha8Rng,
        mut visible: impl FnMut([f64; 3]) -> bool,
    ) -> f64 {
        let [nx, ny, nz] = params
            .sigma
            .map(|s| Normal::new(0.0, s.max(1e-12)).expect("finite sigma"));
        let (mut seen_mass, mut kept) = (0.0, 0);
        for i in 0..self.len() {
            if visible([self.x[i], self.y[i], self.z[i]]) {
                seen_mass += self.w[i];
                continue;
            }
            self.x[kept] = self.x[i] + nx.sample(rng);
            self.y[kept] = self.y[i] + ny.sample(rng);
            self.z[kept] = self.z[i] + nz.sample(rng);
            kept += 1;
        }
        *self.removed.get_or_insert(0) += self.len() - kept;
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.w] {
            v.truncate(kept);
        }
        self.w.fill(1.0 / kept.max(1) as f64);
        seen_mass
    }

    fn resample(&mut self, rng: &mut ChaCha8Rng) {
        let n = self.len();
        let total: f64 = self.w.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            self.w.fill(1.0 / n as f64);
            return;
        }
        let step = total / n as f64;
        let mut u = rng.random_range(0.0..step);
        let (mut cum, mut j) = (self.w[0], 0);
        let (mut x, mut y, mut z) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for _ in 0..n {
            while u > cum && j + 1 < n {
                j += 1;
                cum += self.w[j];
            }
            x.push(self.x[j]);
            y.push(self.y[j]);
            z.push(self.z[j]);
            u += step;
        }
        self.x = x;
        self.y = y;
        self.z = z;
        self.w.fill(1.0 / n as f64);
    }

    /// A successful detection: every particle at the observed pose.
    pub fn collapse(&mut self, pose: [f64; 3]) {
        if self.is_empty() {
            for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.w] {
                v.push(0.0);
            }
        }
        self.x.fill(pose[0]);
        self.y.fill(pose[1]);
        self.z.fill(pose[2]);
        let n = self.len();
        self.w.fill(1.0 / n as f64);
        self.collapsed = true;
    }

    /// The highest-weight particle, ties broken uniformly by `rng`: the candidate pose
    /// the planner's `sample-bpose` stream offers first.
    pub fn best_candidate(&self, rng: &mut ChaCha8Rng) -> [f64; 3] {
        let max = self.w.iter().copied().fold(f64::MIN, f64::max);
        let ties: Vec<usize> = (0..self.len())
            .filter(|&i| self.w[i] >= max * (1.0 - 1e-12))
            .collect();
        let i = ties[rng.random_range(0..ties.len())];
        [self.x[i], self.y[i], self.z[i]]
    }

    /// Every particle's position, highest weight first, ties in an order drawn from
    /// `rng`: the candidate poses in the order the planner should consider them.
    pub fn ranked(&self, rng: &mut ChaCha8Rng) -> Vec<[f64; 3]> {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.shuffle(rng);
        order.sort_by(|&a, &b| self.w[b].total_cmp(&self.w[a]));
        order
            .into_iter()
            .map(|i| [self.x[i], self.y[i], self.z[i]])
            .collect()
    }

    /// Mean position of the particles.
    pub fn mean(&self) -> [f64; 3] {
        let s = |v: &[f64], w: &[f64]| v.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
        let tw: f64 = self.w.iter().sum();
        [
            s(&self.x, &self.w) / tw,
            s(&self.y, &self.w) / tw,
            s(&self.z, &self.w) / tw,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn surface() -> Region {
        Region::inset([0.0, 0.0], [0.7, 2.8], 0.735, 0.035)
    }

    #[test]
    fn the_authors_update_removes_what_was_seen_and_counts_it_as_visibility() {
        let mut r = ChaCha8Rng::seed_from_u64(5);
        let mut p = Particles::uniform(surface(), 1000, &mut r);
        let params = ParticleParams {
            update: ParticleUpdate::Remove,
            ..Default::default()
        };
        let near = |q: [f64; 3]| q[1] < 1.4;
        let seen = p.failed_detection(&params, &mut r, near);
        let kept = p.len();
        assert!((400..600).contains(&kept), "about half seen: {kept} kept");
        assert!((seen - (1000 - kept) as f64 / 1000.0).abs() < 1e-9);
        assert!(
            (p.visibility() - seen).abs() < 1e-9,
            "v_s: the removed share"
        );
        assert!((0..kept).all(|i| p.get(i).3 == 1.0 / kept as f64));
        let drifted = (0..kept).filter(|&i| p.get(i).1 < 1.4).count();
        assert!(
            drifted > 0,
            "survivors are jittered after the test, into the seen half too"
        );
        p.failed_detection(&params, &mut r, |_| true);
        assert!(
            p.is_empty() && p.visibility() == 1.0,
            "a look that sees all removes all"
        );
        p.collapse([0.3, 1.0, 0.735]);
        assert_eq!(p.len(), 1, "a detection still gives the pose");
    }

    #[test]
    fn ranked_puts_heavier_particles_first() {
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let mut p = Particles::uniform(surface(), 50, &mut r);
        p.w[7] = 2.0;
        p.w[9] = 1.5;
        let ranked = p.ranked(&mut r);
        assert_eq!(ranked.len(), 50);
        assert_eq!(ranked[0], [p.x[7], p.y[7], p.z[7]]);
        assert_eq!(ranked[1], [p.x[9], p.y[9], p.z[9]]);
        let again = p.ranked(&mut ChaCha8Rng::seed_from_u64(4));
        assert_eq!(&again[..2], &ranked[..2]);
        assert_ne!(again[2..], ranked[2..], "ties are ordered by the generator");
    }

    #[test]
    fn initial_particles_lie_on_the_inset_face() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let p = Particles::uniform(surface(), 1000, &mut rng);
        for i in 0..p.len() {
            let (x, y, _, w) = p.get(i);
            assert!((0.035..=0.665).contains(&x) && (0.035..=2.765).contains(&y));
            assert!((w - 1e-3).abs() < 1e-15);
        }
    }

    #[test]
    fn failed_detection_moves_mass_behind_an_occluder() {
        // The camera sees everything except y > 2.0 (behind an occluder).
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut p = Particles::uniform(surface(), 2000, &mut rng);
        let visible = |q: [f64; 3]| q[1] <= 2.0;
        let v = p.record_view(visible);
        assert!(v > 0.6 && v < 0.8, "{v}");
        p.failed_detection(&ParticleParams::default(), &mut rng, visible);
        let hidden = (0..p.len()).filter(|&i| p.get(i).1 > 2.0).count();
        assert!(hidden as f64 / p.len() as f64 > 0.95, "{hidden}");
        assert!((p.visibility() - v).abs() < 1e-12);
        let total: f64 = (0..p.len()).map(|i| p.get(i).3).sum();
        assert!((total - 1.0).abs() < 1e-9);
    }

    #[test]
    fn collapse_and_best_candidate() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut p = Particles::uniform(surface(), 100, &mut rng);
        p.collapse([0.3, 1.0, 0.735]);
        assert_eq!(p.best_candidate(&mut rng), [0.3, 1.0, 0.735]);
        assert!(p.is_collapsed());
    }

    #[test]
    fn same_seed_same_particles() {
        let run = || {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let mut p = Particles::uniform(surface(), 500, &mut rng);
            p.failed_detection(&ParticleParams::default(), &mut rng, |q| q[0] < 0.3);
            p
        };
        assert_eq!(run(), run());
    }
}
