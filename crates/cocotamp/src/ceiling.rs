//! How much a prior could know in a setup, without running an episode: the mean rank
//! of the target's true surface (1 = the most likely of all) under the household
//! generator's exact odds, under the oracle prior (Housekeep's placement values) and
//! under a uniform belief (`cocotamp ceiling`).

use crate::{oracle, posterior, Error};
use agent::executive::Priors;
use agent::Setup;
use world::{GenerationParams, Household, Housekeep, Layout, Placement, PlacementValues};

/// Mean ranks of the target's true surface over a layout's households.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ceiling {
    /// Under the generator's exact odds.
    pub posterior: f64,
    /// Under the oracle prior.
    pub oracle: f64,
    /// Under a uniform belief.
    pub uniform: f64,
}

/// The mean ranks over households `seed .. seed + problems` of `layout` in `setup`,
/// their placements drawn with `values` (from `data`, read with them).
pub fn ceiling(
    setup: Setup,
    data: &Housekeep,
    layout: Layout,
    values: PlacementValues,
    seed: u64,
    problems: u64,
) -> Result<Ceiling, Error> {
    let (mut p, mut o, mut u) = (0.0, 0.0, 0.0);
    for k in 0..problems {
        let params = GenerationParams {
            values,
            ..setup.generation(layout, seed + k, Placement::Commonsense)
        };
        let h = Household::generate(data, &params).map_err(|e| Error::Household(e.to_string()))?;
        p += rank(&h, &posterior(&h))?;
        o += rank(&h, &oracle(&h))?;
        u += rank(&h, &Priors::uniform(&h))?;
    }
    let n = problems.max(1) as f64;
    Ok(Ceiling {
        posterior: p / n,
        oracle: o / n,
        uniform: u / n,
    })
}

/// The rank of `h`'s target's surface under `priors`.
fn rank(h: &Household, priors: &Priors) -> Result<f64, Error> {
    let at = h
        .place_of(&h.target)
        .ok_or_else(|| Error::Household("the target is on no surface".into()))?;
    experiments::belief_rank(&priors.rooms, &priors.surfaces, at)
        .map(|(_, _, r)| r)
        .ok_or_else(|| Error::Household("a prior without weight".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exact_odds_rank_the_true_surface_above_uniform() {
        let values = PlacementValues::Positive;
        let data = Housekeep::embedded_with(values);
        let l = Layout::parse("4/8").unwrap();
        let c = ceiling(Setup::Paper, &data, l, values, 0, 10).unwrap();
        assert!((c.uniform - 4.5).abs() < 1e-9, "{c:?}");
        assert!(c.posterior < c.uniform && c.oracle < c.uniform, "{c:?}");
        assert!(c.posterior >= 1.0);
    }
}
