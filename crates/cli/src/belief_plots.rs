//! `cocotamp belief-plots`: the co-location model (the CoCo-TAMP paper's figures 6 and 7) and the
//! occlusion-aware particle filter after a failed detection (figure 8).

use anyhow::{Context, Result};
use clap::Args;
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
            &cocotamp::figures::colocation_chart(&strengths, which).render(640, 400),
            &args.out,
            name,
        )?;
    }
    save(
        &cocotamp::figures::particle_map(args.seed).render(360, 900),
        &args.out,
        "fig8_particles",
    )?;
    println!("wrote fig6_colocation_positive, fig7_colocation_negative, fig8_particles (.png, .svg) to {}", args.out.display());
    Ok(crate::exit::OK)
}

fn save(c: &canvas::Canvas, dir: &std::path::Path, name: &str) -> Result<()> {
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{name}.{ext}"));
        c.save(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
