//! `cocotamp belief-plots`: the co-location model (the CoCo-TAMP paper's figures 6 and 7) and the
//! occlusion-aware particle filter after a failed detection (figure 8).

use anyhow::{Context, Result};
use belief::{colocation_factor, ParticleParams, Particles, Region};
use canvas::{BarChart, Heatmap, Series};
use clap::Args;
use rand::SeedableRng;
use std::path::PathBuf;

/// Arguments of `cocotamp belief-plots`.
#[derive(Args)]
pub struct PlotArgs {
    /// Output folder (PNG and SVG of each figure).
    #[arg(short, long, default_value = "plots")]
    out: PathBuf,
    /// Seed of the particle filter.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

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

/// Runs `cocotamp belief-plots`.
pub fn run(args: PlotArgs) -> Result<u8> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    for (name, strengths, which) in [
        (
            "fig6_colocation_positive",
            [0.0, 0.3, 0.6, 0.9],
            "similarity s >= 0 (fig. 6)",
        ),
        (
            "fig7_colocation_negative",
            [0.0, -0.3, -0.6, -0.9],
            "similarity s <= 0 (fig. 7)",
        ),
    ] {
        save(
            &colocation_chart(&strengths, which).render(640, 400),
            &args.out,
            name,
        )?;
    }
    save(
        &particle_map(args.seed).render(360, 900),
        &args.out,
        "fig8_particles",
    )?;
    println!("wrote fig6_colocation_positive, fig7_colocation_negative, fig8_particles (.png, .svg) to {}", args.out.display());
    Ok(crate::exit::OK)
}

/// The co-location model's distribution over five locations, the co-detected object
/// at the middle one (`loc_j`), one series per similarity in `strengths`.
fn colocation_chart(strengths: &[f64], which: &str) -> BarChart {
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
fn particle_map(seed: u64) -> Heatmap {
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

fn save(c: &canvas::Canvas, dir: &std::path::Path, name: &str) -> Result<()> {
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{name}.{ext}"));
        c.save(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
