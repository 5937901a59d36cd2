//! Observation and co-location models (the CoCo-TAMP paper's eq. 25–28, figures 6 and 7).

use serde::{Deserialize, Serialize};

/// The detector's error rates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectionModel {
    /// Probability of missing a visible object.
    pub p_fn: f64,
    /// Probability of reporting an absent object.
    pub p_fp: f64,
}

impl Default for DetectionModel {
    /// The authors' values: 0.01 and 0.01.
    fn default() -> Self {
        DetectionModel {
            p_fn: 0.01,
            p_fp: 0.01,
        }
    }
}

impl DetectionModel {
    /// P(z | location) with visibility `v` (eq. 26, 27). `here`: the object is at the
    /// inspected location. The "not detected, here" entry is 1 − (1 − p_fn)·v (the
    /// seed prints p_fn·v, a typo: the two entries must sum to one).
    pub fn likelihood(&self, here: bool, detected: bool, v: f64) -> f64 {
        let p_detect = if here {
            (1.0 - self.p_fn) * v
        } else {
            self.p_fp * v
        };
        if detected {
            p_detect
        } else {
            1.0 - p_detect
        }
    }
}

/// The mapping from embedding similarity to the co-location strength s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimilarityMap {
    /// Cosine similarity that maps to s = 0.
    pub offset: f64,
    /// Slope.
    pub scale: f64,
    /// |s| is clipped to this.
    pub clip: f64,
    /// s for two objects of the same class.
    pub same_class: f64,
}

impl Default for SimilarityMap {
    /// The authors' constants: clip(2·(cos − 0.57), −0.9, 0.9), same class 0.95.
    fn default() -> Self {
        SimilarityMap {
            offset: 0.57,
            scale: 2.0,
            clip: 0.9,
            same_class: 0.95,
        }
    }
}

impl SimilarityMap {
    /// s from a cosine similarity.
    pub fn strength(&self, cosine: f64, same_class: bool) -> f64 {
        if same_class {
            return self.same_class;
        }
        (self.scale * (cosine - self.offset)).clamp(-self.clip, self.clip)
    }
}

/// P(x_target = ℓ | x_j = ℓ_j) over `n` locations, for strength `s` (figures 6, 7):
/// s·[ℓ = ℓ_j] + (1 − s)/n for s ≥ 0, and |s|·[ℓ ≠ ℓ_j] + (1 − |s|)/n for s < 0.
pub fn colocation_factor(s: f64, n: usize, l: usize, l_j: usize) -> f64 {
    let n = n as f64;
    if s >= 0.0 {
        s * f64::from(u8::from(l == l_j)) + (1.0 - s) / n
    } else {
        s.abs() * f64::from(u8::from(l != l_j)) + (1.0 - s.abs()) / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_likelihoods_sum_to_one() {
        let m = DetectionModel::default();
        for &here in &[true, false] {
            for &v in &[0.0, 0.3, 1.0] {
                let s = m.likelihood(here, true, v) + m.likelihood(here, false, v);
                assert!((s - 1.0).abs() < 1e-12);
            }
        }
        assert!((m.likelihood(true, false, 1.0) - 0.01).abs() < 1e-12);
        assert_eq!(m.likelihood(true, false, 0.0), 1.0);
    }

    #[test]
    fn similarity_mapping_uses_the_paper_constants() {
        let m = SimilarityMap::default();
        assert!((m.strength(0.77, false) - 0.4).abs() < 1e-12);
        assert_eq!(m.strength(0.0, false), -0.9);
        assert!((m.strength(1.0, false) - 0.86).abs() < 1e-12);
        assert_eq!(m.strength(0.1, true), 0.95);
    }

    #[test]
    fn colocation_factor_is_a_distribution_over_locations() {
        for &s in &[-0.9, -0.3, 0.0, 0.5, 0.95] {
            let total: f64 = (0..4).map(|l| colocation_factor(s, 4, l, 2)).sum();
            let expected = if s >= 0.0 { 1.0 } else { 1.0 + 2.0 * s.abs() };
            assert!((total - expected).abs() < 1e-12, "s = {s}");
        }
        assert_eq!(
            colocation_factor(0.0, 4, 0, 2),
            colocation_factor(0.0, 4, 2, 2)
        );
    }
}
