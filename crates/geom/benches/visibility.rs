//! Batched visibility of 9000 points on one surface in an 8-room, 32-surface scene
//! (each surface with two occluders and two objects: 160 boxes).

use criterion::{criterion_group, criterion_main, Criterion};
use geom::{Camera, Scene};
use std::hint::black_box;

fn scene() -> (Scene, usize) {
    let mut s = Scene::default();
    let mut first = 0;
    for (i, (cx, cy)) in [
        (-11.25, -6.0),
        (-3.75, -6.0),
        (3.75, -6.0),
        (11.25, -6.0),
        (-11.25, 6.0),
        (-3.75, 6.0),
        (3.75, 6.0),
        (11.25, 6.0),
    ]
    .into_iter()
    .enumerate()
    {
        for (j, dy) in [-3.75, 3.75, -1.25, 1.25].into_iter().enumerate() {
            let t = s.add_box([cx, cy + dy, 0.35], [2.8, 0.7, 0.7]);
            if i == 0 && j == 2 {
                first = t;
            }
            s.add_box([cx - 1.05, cy + dy, 1.05], [0.07, 0.7, 0.7]);
            s.add_box([cx + 1.05, cy + dy, 1.05], [0.07, 0.7, 0.7]);
            s.add_box([cx - 0.4, cy + dy, 0.735], [0.07; 3]);
            s.add_box([cx + 0.5, cy + dy, 0.735], [0.07; 3]);
        }
    }
    (s, first)
}

fn visibility(c: &mut Criterion) {
    let (s, table) = scene();
    let points: Vec<[f64; 3]> = (0..9000)
        .map(|i| {
            [
                -11.25 - 1.365 + 2.73 * ((i % 90) as f64 / 89.0),
                -7.25 - 0.315 + 0.63 * ((i / 90) as f64 / 99.0),
                0.735,
            ]
        })
        .collect();
    let cam = Camera::looking_at([-11.25, -8.6, 1.3], [-11.25, -7.25, 0.7]);
    let mut out = Vec::with_capacity(9000);
    c.bench_function("visibility/9000_points", |b| {
        b.iter(|| {
            out.clear();
            s.visible_batch(&cam, black_box(&points), &[table], &mut out);
            out.iter().filter(|&&v| v).count()
        })
    });
}

/// The benchmark group.
mod group {
    #![allow(missing_docs)]
    use super::*;
    criterion_group!(benches, visibility);
}
use group::benches;
criterion_main!(benches);
