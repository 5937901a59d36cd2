//! `cocotamp ceiling`: how much a prior could know in a setup, without running an
//! episode: per layout, the mean rank of the target's true surface (1 = the most
//! likely of all) under the household generator's exact odds, under the oracle
//! prior (Housekeep's placement values) and under a uniform belief, for one or more
//! readings of the annotator scores.

use crate::exit;
use anyhow::Result;
use clap::Args;
use world::{Housekeep, Layout, Placement, PlacementValues};

/// Arguments of `cocotamp ceiling`.
#[derive(Args)]
pub struct CeilingArgs {
    /// The setup whose households are generated: realistic or paper.
    #[arg(long, default_value = "paper", value_parser = agent::Setup::parse)]
    setup: agent::Setup,
    /// Placement values to compare, comma-separated (default: the setup's):
    /// min-max, positive, top-K, power-E.
    #[arg(long, value_delimiter = ',', value_parser = PlacementValues::parse)]
    values: Vec<PlacementValues>,
    /// Layouts, comma-separated (default: the paper's six).
    #[arg(long, value_delimiter = ',', value_parser = Layout::parse)]
    layouts: Vec<Layout>,
    /// Households per layout (seeds SEED, SEED + 1, …).
    #[arg(long, default_value_t = 50)]
    problems: u64,
    /// The first household's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Runs `cocotamp ceiling`.
pub fn run(args: CeilingArgs) -> Result<u8> {
    let layouts = if args.layouts.is_empty() {
        Layout::PAPER.to_vec()
    } else {
        args.layouts.clone()
    };
    let values = if args.values.is_empty() {
        let l = Layout::PAPER[0];
        vec![args.setup.generation(l, 0, Placement::Commonsense).values]
    } else {
        args.values.clone()
    };
    println!(
        "Mean rank of the target's true surface, {} households per layout ({} setup; 1 = first looked at):\n",
        args.problems, args.setup
    );
    println!("| layout | values | exact posterior | oracle prior | uniform |");
    println!("| --- | --- | --- | --- | --- |");
    for v in &values {
        let data = Housekeep::embedded_with(*v);
        for l in &layouts {
            let r = cocotamp::ceiling(args.setup, &data, *l, *v, args.seed, args.problems)?;
            println!(
                "| {l} | {v} | {:.2} | {:.2} | {:.2} |",
                r.posterior, r.oracle, r.uniform
            );
        }
    }
    Ok(exit::OK)
}
