//! World benchmarks: footprint collision checks per second, batched visibility on a
//! surface, and RRT-Connect between the two farthest rooms of 8-room houses (median
//! time and path length over 50 seeds, success rate). Run with
//! `cargo bench -p world --bench motion`.

use std::hint::black_box;
use std::time::Instant;
use world::motion::BaseSpace;
use world::RobotModel;
use world::{Config, HouseScene, Household, Layout, MotionParams};

fn house(seed: u64) -> Household {
    Household::sample(Layout::parse("8/32").unwrap(), seed).unwrap()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn collision_checks(model: &RobotModel) {
    let h = house(0);
    let scene = HouseScene::new(&h);
    let n = 2_000_000;
    let (lo, hi) = scene.floor;
    let t = Instant::now();
    let mut hits = 0usize;
    for i in 0..n {
        let f = (i as f64 * 0.618_033_988_7).fract();
        let g = (i as f64 * 0.754_877_666_2).fract();
        let q = Config::new(
            lo[0] + f * (hi[0] - lo[0]),
            lo[1] + g * (hi[1] - lo[1]),
            0.0,
        );
        hits += usize::from(scene.base_collides(model, black_box(&q), None));
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "footprint checks (8/32, {} bodies): {:.1} M/s ({:.0} ns each, {:.0}% in collision)",
        scene.scene.len(),
        n as f64 / s / 1e6,
        s / n as f64 * 1e9,
        100.0 * hits as f64 / n as f64
    );
    let t = Instant::now();
    let m = n / 10;
    for i in 0..m {
        let f = (i as f64 * 0.618_033_988_7).fract();
        let g = (i as f64 * 0.754_877_666_2).fract();
        let q = Config::new(lo[0] + f * (hi[0] - lo[0]), lo[1] + g * (hi[1] - lo[1]), f);
        hits += usize::from(scene.base_collides(model, black_box(&q), Some([0.07; 3])));
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "footprint + held object checks: {:.2} M/s ({:.0} ns each)",
        m as f64 / s / 1e6,
        s / m as f64 * 1e9
    );
    black_box(hits);
}

fn visibility() {
    let h = house(0);
    let scene = HouseScene::new(&h);
    let surf = &h.rooms[0].surfaces[0];
    let support = scene.surface(&surf.name).unwrap();
    let b = surf.body;
    let top = b.center[2] + b.size[2] / 2.0 + 0.035;
    let points: Vec<[f64; 3]> = (0..9000)
        .map(|i| {
            let f = (i as f64 * 0.618_033_988_7).fract();
            let g = (i as f64 * 0.754_877_666_2).fract();
            [
                b.center[0] + (f - 0.5) * b.size[0],
                b.center[1] + (g - 0.5) * b.size[1],
                top,
            ]
        })
        .collect();
    let cam = geom::Camera::looking_at([b.center[0], b.center[1] - 1.3, 1.35], b.center);
    let mut out = Vec::with_capacity(9000);
    let reps = 200;
    let t = Instant::now();
    for _ in 0..reps {
        out.clear();
        scene
            .scene
            .visible_batch(&cam, black_box(&points), &[support], &mut out);
    }
    let s = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "visibility of 9000 points on a surface (8/32 scene): {:.2} ms per query, {:.1} M rays/s, {} visible",
        s * 1e3,
        9000.0 / s / 1e6,
        out.iter().filter(|&&v| v).count()
    );
}

fn cross_house(model: &RobotModel) {
    let params = MotionParams::default();
    let (mut times, mut lengths) = (Vec::new(), Vec::new());
    let mut ok = 0;
    for seed in 0..50 {
        let h = house(seed);
        let scene = HouseScene::new(&h);
        let space = BaseSpace {
            scene: &scene,
            model,
            held: None,
            params: &params,
        };
        let (a, b) = (h.rooms[0].center, h.rooms[7].center);
        let t = Instant::now();
        let r = space.plan(
            Config::new(a[0], a[1], 0.0),
            Config::new(b[0], b[1], 0.0),
            seed,
        );
        times.push(t.elapsed().as_secs_f64());
        if let Ok(p) = r {
            ok += 1;
            lengths.push(p.length());
        }
    }
    let worst = times.iter().copied().fold(0.0, f64::max);
    println!(
        "RRT-Connect room 0 -> room 7 of 8/32 houses, 50 seeds: success {}/50, median {:.1} ms (max {:.1} ms), median path {:.1} m",
        ok,
        median(&mut times) * 1e3,
        worst * 1e3,
        median(&mut lengths)
    );
}

fn main() {
    let model = RobotModel::default();
    collision_checks(&model);
    visibility();
    cross_house(&model);
}
