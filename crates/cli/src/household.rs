//! `cocotamp household`: generate a household from (layout, seed).

use crate::exit;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use world::{GenerationParams, Household, Housekeep, Layout, Placement};

/// How to generate a household (shared by `household` and `render`).
#[derive(Args)]
pub struct GenerateArgs {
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
}

impl GenerateArgs {
    /// The generation parameters.
    pub fn params(&self) -> GenerationParams {
        GenerationParams {
            layout: self.layout,
            objects_per_surface: self.objects_per_surface,
            placement: if self.randomized {
                Placement::Randomized
            } else {
                Placement::Commonsense
            },
            seed: self.seed,
        }
    }

    /// Generates the household.
    pub fn generate(&self) -> Result<Household> {
        Ok(Household::generate(&Housekeep::embedded(), &self.params())?)
    }
}

/// Arguments of `cocotamp household`.
#[derive(Args)]
pub struct HouseholdArgs {
    #[command(flatten)]
    generate: GenerateArgs,
    /// Write the household as JSON here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Draw the household top-down (PNG, or SVG by the extension).
    #[arg(long)]
    render: Option<PathBuf>,
}

/// Runs `cocotamp household`.
pub fn run(args: HouseholdArgs) -> Result<u8> {
    let params = args.generate.params();
    let h = args.generate.generate()?;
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
