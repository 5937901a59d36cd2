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
    /// The setup: realistic (walls, doorways, RRT paths, a noisy detector) or paper
    /// (the authors' simulation: no walls, straight-line motion, an exact detector,
    /// positively scored placements with duplicate types; README, "Two setups").
    #[arg(long, default_value = "realistic", value_parser = agent::Setup::parse)]
    pub setup: agent::Setup,
    /// How annotator scores become placement values, instead of the setup's:
    /// min-max, positive, top-K or power-E.
    #[arg(long, value_parser = world::PlacementValues::parse)]
    values: Option<world::PlacementValues>,
}

impl GenerateArgs {
    /// The generation parameters.
    pub fn params(&self) -> GenerationParams {
        let placement = if self.randomized {
            Placement::Randomized
        } else {
            Placement::Commonsense
        };
        let base = self.setup.generation(self.layout, self.seed, placement);
        GenerationParams {
            objects_per_surface: self.objects_per_surface,
            values: self.values.unwrap_or(base.values),
            ..base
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
    /// Write the household as JSON here (`-`: standard output, the JSON alone).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Draw the household top-down (PNG, or SVG by the extension).
    #[arg(long, value_parser = crate::image_path)]
    render: Option<PathBuf>,
}

/// Runs `cocotamp household`.
pub fn run(args: HouseholdArgs) -> Result<u8> {
    let params = args.generate.params();
    let h = args.generate.generate()?;
    if let Some(path) = args
        .output
        .as_deref()
        .filter(|p| crate::output::is_stdout(p))
    {
        // The JSON alone on standard output, for a pipe.
        crate::output::write(path, h.to_json().as_bytes())?;
        return Ok(exit::OK);
    }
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
        crate::output::write(path, h.to_json().as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(exit::OK)
}
