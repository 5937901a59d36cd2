//! Property tests and hand-computed examples of the belief updates.

use belief::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn face() -> Region {
    Region::inset([0.0, 0.0], [0.7, 2.8], 0.735, 0.035)
}

/// Two rooms with two surfaces each.
fn layout() -> Vec<RoomLayout> {
    let room = |n: &str, a: &str, b: &str| RoomLayout {
        name: n.into(),
        surfaces: vec![(a.into(), face()), (b.into(), face())],
    };
    vec![
        room("kitchen", "table", "counter"),
        room("living_room", "sofa", "shelf"),
    ]
}

fn params() -> BeliefParams {
    BeliefParams {
        particles: ParticleParams {
            count: 200,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn sums_to_one(c: &Categorical) -> bool {
    (c.probs().iter().sum::<f64>() - 1.0).abs() < 1e-9
}

#[test]
fn hand_computed_full_view_failed_detect() {
    let p = params();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut b = TargetBelief::new(
        "apple",
        &layout(),
        &[0.5, 0.5],
        &[vec![0.5, 0.5], vec![0.5, 0.5]],
        &p,
        &mut rng,
    )
    .unwrap();
    let obs = Observation {
        room: 0,
        surface: 0,
        detected: None,
        co_detected: vec![],
    };
    b.update(&obs, &p, &mut rng, |_| true).unwrap();
    // Surface level, v_s = 1: table 0.5·(1 − 0.99) vs counter 0.5·(1 − 0.01).
    let (t, c) = (0.5 * 0.01, 0.5 * 0.99);
    assert!((b.surfaces(0).prob(0) - t / (t + c)).abs() < 1e-12);
    // Room level, v_r = 1/2 (one of two surfaces seen): kitchen 0.5·(1 − 0.99·0.5),
    // living room 0.5·(1 − 0.01·0.5).
    let (k, l) = (0.5 * (1.0 - 0.99 * 0.5), 0.5 * (1.0 - 0.01 * 0.5));
    assert!((b.rooms().prob(0) - k / (k + l)).abs() < 1e-12);
    assert!((b.detect_probability(0, 1) - b.surfaces(0).prob(1) * b.rooms().prob(0)).abs() < 1e-15);
    assert!((b.detect_cost(0, 1, &p) - 1.0 / b.detect_probability(0, 1)).abs() < 1e-9);
}

#[test]
fn hand_computed_colocation() {
    let p = params();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut b = TargetBelief::uniform("apple", &layout(), &p, &mut rng).unwrap();
    b.apply_colocation(1, 1, 0.6).unwrap();
    // Surface level over 2 surfaces: shelf 0.6 + 0.4/2 = 0.8, sofa 0.2.
    assert!((b.surfaces(1).prob(1) - 0.8).abs() < 1e-12);
    // Room level likewise.
    assert!((b.rooms().prob(1) - 0.8).abs() < 1e-12);
    b.apply_colocation(0, 0, -0.5).unwrap();
    // s < 0: kitchen table gets (1 − 0.5)/2 = 0.25, counter 0.5 + 0.25 = 0.75, normalised.
    assert!((b.surfaces(0).prob(0) - 0.25).abs() < 1e-12);
}

#[test]
fn co_detections_of_spread_classes_and_the_target_are_ignored() {
    let mut p = params();
    p.spread_classes.insert("light_switch".into());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut b = TargetBelief::uniform("apple", &layout(), &p, &mut rng).unwrap();
    let obs = Observation {
        room: 0,
        surface: 0,
        detected: None,
        co_detected: vec![
            CoDetection {
                class: "light_switch".into(),
                strength: 0.9,
            },
            CoDetection {
                class: "banana".into(),
                strength: 0.5,
            },
        ],
    };
    let applied = b.update(&obs, &p, &mut rng, |_| false).unwrap();
    assert_eq!(
        applied,
        vec![AppliedFactor {
            class: "banana".into(),
            strength: 0.5
        }]
    );
}

#[derive(Clone, Debug)]
enum Step {
    Detect {
        room: usize,
        surface: usize,
        found: bool,
        seen_below: f64,
        co: Vec<f64>,
    },
    External {
        weights: Vec<f64>,
    },
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        (
            0..2usize,
            0..2usize,
            any::<bool>(),
            0.0..3.0f64,
            prop::collection::vec(-1.0..1.0f64, 0..3)
        )
            .prop_map(|(room, surface, found, seen_below, co)| Step::Detect {
                room,
                surface,
                found,
                seen_below,
                co
            }),
        prop::collection::vec(0.0..1.0f64, 2).prop_map(|weights| Step::External { weights }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn beliefs_stay_normalised(steps in prop::collection::vec(step(), 1..8), seed in 0u64..1000) {
        let p = params();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = TargetBelief::uniform("apple", &layout(), &p, &mut rng).unwrap();
        for s in steps {
            match s {
                Step::Detect { room, surface, found, seen_below, co } => {
                    let obs = Observation {
                        room, surface,
                        detected: found.then_some([0.3, 1.0, 0.735]),
                        co_detected: co.iter().enumerate().map(|(i, &s)| CoDetection { class: format!("o{i}"), strength: s }).collect(),
                    };
                    b.update(&obs, &p, &mut rng, |q| q[1] < seen_below).unwrap();
                    if found {
                        prop_assert_eq!(b.rooms().prob(room), 1.0);
                        prop_assert_eq!(b.surfaces(room).prob(surface), 1.0);
                    }
                }
                Step::External { weights } => b.set_rooms(&weights, 0.01).unwrap(),
            }
            prop_assert!(sums_to_one(b.rooms()));
            for r in 0..2 {
                prop_assert!(sums_to_one(b.surfaces(r)));
            }
        }
    }

    #[test]
    fn nothing_seen_changes_nothing(seed in 0u64..1000, co in prop::collection::vec(0.0..0.0001f64, 0..1)) {
        let mut p = params();
        p.colocation = co.is_empty();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = TargetBelief::new("apple", &layout(), &[0.3, 0.7], &[vec![0.2, 0.8], vec![0.5, 0.5]], &p, &mut rng).unwrap();
        let (rooms, surf) = (b.rooms().clone(), b.surfaces(0).clone());
        let obs = Observation { room: 0, surface: 1, detected: None, co_detected: vec![] };
        b.update(&obs, &p, &mut rng, |_| false).unwrap();
        prop_assert_eq!(b.rooms(), &rooms);
        prop_assert_eq!(b.surfaces(0), &surf);
    }

    #[test]
    fn colocation_strength_moves_belief_the_right_way(s in -0.9..0.95f64, r in 0..2usize, l in 0..2usize) {
        let p = params();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut b = TargetBelief::new("apple", &layout(), &[0.4, 0.6], &[vec![0.3, 0.7], vec![0.6, 0.4]], &p, &mut rng).unwrap();
        let before = (b.rooms().prob(r), b.surfaces(r).prob(l));
        b.apply_colocation(r, l, s).unwrap();
        let after = (b.rooms().prob(r), b.surfaces(r).prob(l));
        if s.abs() < 1e-12 {
            prop_assert!((after.0 - before.0).abs() < 1e-12 && (after.1 - before.1).abs() < 1e-12);
        } else if s > 0.0 {
            prop_assert!(after.0 > before.0 && after.1 > before.1);
        } else {
            prop_assert!(after.0 < before.0 && after.1 < before.1);
        }
    }
}

#[test]
fn zero_strength_changes_nothing() {
    let p = params();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut b = TargetBelief::new(
        "apple",
        &layout(),
        &[0.4, 0.6],
        &[vec![0.3, 0.7], vec![0.6, 0.4]],
        &p,
        &mut rng,
    )
    .unwrap();
    let before = b.clone();
    b.apply_colocation(1, 0, 0.0).unwrap();
    assert!((b.rooms().prob(0) - before.rooms().prob(0)).abs() < 1e-15);
    assert!((b.surfaces(1).prob(0) - before.surfaces(1).prob(0)).abs() < 1e-15);
}
