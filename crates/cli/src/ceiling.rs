//! `cocotamp ceiling`: how much a prior could know in a setup, without running an
//! episode: per layout, the mean rank of the target's true surface (1 = the most
//! likely of all) under the household generator's exact odds, under the oracle
//! prior (Housekeep's placement values) and under a uniform belief, for one or more
//! readings of the annotator scores.

use crate::exit;
use anyhow::Result;
use clap::Args;
use world::{Household, Housekeep, Layout, Placement, PlacementValues};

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

/// Mean ranks of one layout and reading.
struct Row {
    posterior: f64,
    oracle: f64,
    uniform: f64,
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
            let r = row(&args, &data, *l, *v)?;
            println!(
                "| {l} | {v} | {:.2} | {:.2} | {:.2} |",
                r.posterior, r.oracle, r.uniform
            );
        }
    }
    Ok(exit::OK)
}

fn row(args: &CeilingArgs, data: &Housekeep, l: Layout, v: PlacementValues) -> Result<Row> {
    let (mut p, mut o, mut u) = (0.0, 0.0, 0.0);
    for k in 0..args.problems {
        let params = world::GenerationParams {
            values: v,
            ..args
                .setup
                .generation(l, args.seed + k, Placement::Commonsense)
        };
        let h = Household::generate(data, &params)?;
        p += rank(&h, &cocotamp::posterior(&h))?;
        o += rank(&h, &cocotamp::oracle(&h))?;
        u += rank(&h, &agent::executive::Priors::uniform(&h))?;
    }
    let n = args.problems.max(1) as f64;
    Ok(Row {
        posterior: p / n,
        oracle: o / n,
        uniform: u / n,
    })
}

/// The rank of `h`'s target's surface under `priors`.
fn rank(h: &Household, priors: &agent::executive::Priors) -> Result<f64> {
    let at = h
        .place_of(&h.target)
        .ok_or_else(|| anyhow::anyhow!("the target is on no surface"))?;
    experiments::belief_rank(&priors.rooms, &priors.surfaces, at)
        .map(|(_, _, r)| r)
        .ok_or_else(|| anyhow::anyhow!("a prior without weight"))
}
