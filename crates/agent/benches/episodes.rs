//! Agent benchmark: planning time per replan (median and 95th percentile) and whole
//! episodes per second, baseline method (no language model).
//! `cargo bench -p agent --bench episodes -- [HOUSES] [LAYOUT...]` (default: 5 houses
//! each of 4/8, 6/12 and 8/32).

use agent::executive::{run_episode, EpisodeParams, Priors};

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use std::time::Instant;
use world::{Household, Layout};

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    // As the `cocotamp` binary does (its main.rs says why).
    #[cfg(target_os = "linux")]
    nix::sys::prctl::set_thp_disable(true).expect("prctl(PR_SET_THP_DISABLE)");
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let houses: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(5);
    let mut layouts: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    if layouts.is_empty() {
        layouts = vec!["4/8", "6/12", "8/32"];
    }
    for layout in layouts {
        let (mut plans, mut ok, mut n) = (Vec::new(), 0, 0);
        let t = Instant::now();
        for seed in 0..houses {
            let h = Household::sample(Layout::parse(layout).unwrap(), seed).unwrap();
            let params = EpisodeParams {
                seed,
                ..EpisodeParams::default()
            };
            let r = run_episode(&h, &Priors::uniform(&h), &params, None);
            ok += usize::from(r.success);
            n += 1;
            plans.extend(r.plan_times);
        }
        let wall = t.elapsed().as_secs_f64();
        let count = plans.len();
        println!(
            "{layout}: {ok}/{n} episodes succeeded, {count} plans, planning per replan median {:.1} ms, p95 {:.1} ms, {:.2} episodes/s",
            quantile(&mut plans, 0.5) * 1e3,
            quantile(&mut plans, 0.95) * 1e3,
            n as f64 / wall
        );
    }
}
