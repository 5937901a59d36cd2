//! Belief update benchmarks: a failed detection on 9000 particles (jitter, visibility
//! bookkeeping, down-weighting, resampling; visibility given by a cheap predicate),
//! and one detect update of the room and surface beliefs with 10 co-detections.

use belief::*;
use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn face() -> Region {
    Region::inset([0.0, 0.0], [0.7, 2.8], 0.735, 0.035)
}

fn failed_detection(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let params = ParticleParams::default();
    let base = Particles::uniform(face(), params.count, &mut rng);
    c.bench_function("particles/failed_detection_9000", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |p| {
                p.record_view(|q| q[1] > 0.5 && q[1] < 2.3);
                p.failed_detection(&params, &mut rng, |q| q[1] > 0.5 && q[1] < 2.3)
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

fn categorical_detect(c: &mut Criterion) {
    // 8 rooms x 4 surfaces (the 8/32 layout); particles kept to one per surface so
    // the measurement is the room and surface update with co-location.
    let layout: Vec<RoomLayout> = (0..8)
        .map(|r| RoomLayout {
            name: format!("room{r}"),
            surfaces: (0..4).map(|s| (format!("s{s}"), face())).collect(),
        })
        .collect();
    let params = BeliefParams {
        particles: ParticleParams {
            count: 1,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let base = TargetBelief::uniform("apple", &layout, &params, &mut rng).unwrap();
    let obs = Observation {
        room: 3,
        surface: 1,
        detected: None,
        co_detected: (0..10)
            .map(|i| CoDetection {
                class: format!("o{i}"),
                strength: 0.1 * i as f64 - 0.4,
            })
            .collect(),
    };
    c.bench_function("belief/detect_update_10_codetections", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |bel| {
                bel.update(black_box(&obs), &params, &mut rng, |_| true)
                    .unwrap()
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

/// The benchmark group.
mod group {
    #![allow(missing_docs)]
    use super::*;
    criterion_group!(benches, failed_detection, categorical_detect);
}
use group::benches;
criterion_main!(benches);
