//! The belief model's figures of the CoCo-TAMP paper: the co-location model's
//! distribution for positive and negative similarities (figures 6 and 7) and the
//! occlusion-aware particle filter after a failed detection (figure 8), as charts
//! (`cocotamp belief-plots` writes them).

use belief::{colocation_factor, ParticleParams, Particles, Region};
use canvas::{BarChart, Heatmap, Series};
use rand::SeedableRng;

/// Surface top: 0.7 × 2.8 m at height 0.7, objects 7 cm.
const SURFACE: ([f64; 2], [f64; 2], f64) = ([0.0, 0.0], [0.7, 2.8], 0.7);
/// Occluders: 0.07 × 0.7 × 0.7 m boxes standing near the surface's ends.
const OCCLUDERS: [([f64; 3], [f64; 3]); 2] = [
    ([0.0, 0.35, 0.7], [0.7, 0.42, 1.4]),
    ([0.0, 2.38, 0.7], [0.7, 2.45, 1.4]),
];
/// The camera: in front of the surface's middle, at head height.
const CAMERA: [f64; 3] = [1.6, 1.4, 1.3];

/// Whether the segment from the camera to `q` passes through an occluder (slab test).
fn occluded(q: [f64; 3]) -> bool {
    OCCLUDERS.iter().any(|(lo, hi)| {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..3 {
            let d = q[k] - CAMERA[k];
            if d.abs() < 1e-12 {
                if CAMERA[k] < lo[k] || CAMERA[k] > hi[k] {
                    return false;
                }
                continue;
            }
            let (a, b) = ((lo[k] - CAMERA[k]) / d, (hi[k] - CAMERA[k]) / d);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        t0 <= t1 && t1 > 0.0 && t0 < 1.0
    })
}

/// The co-location model's distribution over five locations, the co-detected object
/// at the middle one (`loc_j`), one series per similarity in `strengths`.
pub fn colocation_chart(strengths: &[f64], which: &str) -> BarChart {
    let n = 5;
    let locations: Vec<String> = (0..n)
        .map(|l| {
            if l == 2 {
                "loc_j".into()
            } else {
                format!("loc{l}")
            }
        })
        .collect();
    let series = strengths
        .iter()
        .map(|&s| {
            let f: Vec<f64> = (0..n).map(|l| colocation_factor(s, n, l, 2)).collect();
            let total: f64 = f.iter().sum();
            Series {
                label: format!("s = {s}"),
                values: f.iter().map(|v| v / total).collect(),
                errors: None,
            }
        })
        .collect();
    BarChart {
        title: format!("P(x_i = loc | x_j = loc_j) over {n} locations, {which}"),
        categories: locations,
        series,
        y_label: "probability".into(),
        floor: Some(0.0),
    }
}

/// The weights of 9000 particles on the surface top after a look that did not find
/// the target, summed over a 14 × 56 grid, with the occluders drawn.
pub fn particle_map(seed: u64) -> Heatmap {
    let (min, max, z) = SURFACE;
    let region = Region::inset(min, max, z + 0.035, 0.035);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut p = Particles::uniform(region, 9000, &mut rng);
    let visible = |q: [f64; 3]| !occluded(q);
    p.record_view(visible);
    p.failed_detection(&ParticleParams::default(), &mut rng, visible);
    let (cols, rows) = (14, 56);
    let cell = |v: f64, lo: f64, hi: f64, n: usize| {
        ((v - lo) / (hi - lo) * n as f64).clamp(0.0, n as f64 - 1.0) as usize
    };
    let mut cells = vec![vec![0.0; cols]; rows];
    for i in 0..p.len() {
        let (x, y, _, w) = p.get(i);
        cells[cell(y, min[1], max[1], rows)][cell(x, min[0], max[0], cols)] += w;
    }
    let boxes = OCCLUDERS
        .iter()
        .map(|(lo, hi)| {
            (
                0.0,
                lo[1] / max[1],
                1.0,
                hi[1] / max[1],
                "occluder".to_string(),
            )
        })
        .collect();
    Heatmap {
        title: format!(
            "particles after a failed detect\n9000 particles, v_s = {:.2} (fig. 8)",
            p.visibility()
        ),
        cells,
        boxes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_similarity_is_a_distribution_peaked_where_its_sign_says() {
        let c = colocation_chart(&[0.0, 0.9, -0.9], "test");
        for s in &c.series {
            assert!((s.values.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
        let peak = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
        assert!(
            (c.series[0].values[2] - 0.2).abs() < 1e-9,
            "s = 0 is uniform"
        );
        assert_eq!(c.series[1].values[2], peak(&c.series[1].values));
        assert!(c.series[2].values[2] < 0.2, "a negative similarity repels");
    }

    #[test]
    fn the_particles_behind_the_occluders_keep_their_weight() {
        let m = particle_map(0);
        let total: f64 = m.cells.iter().flatten().sum();
        assert!((total - 1.0).abs() < 1e-6, "{total}");
        // The rows at the surface's ends (behind the occluders) hold more weight per
        // row than the middle, which the camera saw.
        let row = |r: usize| m.cells[r].iter().sum::<f64>();
        assert!(row(0) > row(28), "{} vs {}", row(0), row(28));
    }
}
