//! `cocotamp household`: generate a household from (layout, seed).

use crate::exit;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use world::{GenerationParams, Household, Housekeep, Layout, Placement};

/// Arguments of `cocotamp household`.
#[derive(Args)]
pub struct HouseholdArgs {
    /// Rooms / surfaces, as the paper names layouts: 4/8, 4/16, 6/12, 6/24, 8/16, 8/32.
    #[arg(long, default_value = "6/12", value_parser = Layout::parse)]
    layout: Layout,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Place objects uniformly at random instead of by the Housekeep probabilities.
    #[arg(long)]
    randomized: bool,
    /// Objects per surface.
    #[arg(long, default_value_t = 2)]
    objects_per_surface: usize,
    /// Write the household as JSON here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Draw the household top-down (PNG, or SVG by the extension).
    #[arg(long)]
    render: Option<PathBuf>,
}

/// Runs `cocotamp household`.
pub fn run(args: HouseholdArgs) -> Result<u8> {
    let params = GenerationParams {
        layout: args.layout,
        objects_per_surface: args.objects_per_surface,
        placement: if args.randomized {
            Placement::Randomized
        } else {
            Placement::Commonsense
        },
        seed: args.seed,
    };
    let h = Household::generate(&Housekeep::embedded(), &params)?;
    println!(
        "household {} seed {} ({:?} placement): fetch `{}` and put it on `{}`",
        params.layout, params.seed, params.placement, h.target, h.goal_surface
    );
    for r in &h.rooms {
        println!("  {} at ({}, {})", r.name, r.center[0], r.center[1]);
        for s in &r.surfaces {
            let objects: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
            println!("    {:24} {}", s.kind, objects.join(", "));
        }
    }
    if let Some(path) = &args.render {
        world::render::render(&h)
            .save(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("drew {}", path.display());
    }
    if let Some(path) = &args.output {
        std::fs::write(path, h.to_json())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(exit::OK)
}
