//! `cocotamp render`: draw a generated household top-down.

use crate::exit;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use world::Household;

/// Arguments of `cocotamp render`.
#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    generate: crate::household::GenerateArgs,
    /// Read the household from this JSON file instead of generating it.
    #[arg(long, conflicts_with_all = ["layout", "seed", "randomized"])]
    household: Option<PathBuf>,
    /// Output image: PNG, or SVG by the extension.
    #[arg(short, long, default_value = "house.png")]
    output: PathBuf,
}

/// Runs `cocotamp render`.
pub fn run(args: RenderArgs) -> Result<u8> {
    let h = match &args.household {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Household::from_json(&text)
                .with_context(|| format!("{} is not a household file", path.display()))?
        }
        None => args.generate.generate()?,
    };
    world::render::render(&h)
        .save(&args.output)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    println!(
        "drew {}: fetch {} to {}",
        args.output.display(),
        h.target,
        h.goal_surface
    );
    Ok(exit::OK)
}
