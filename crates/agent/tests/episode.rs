//! Whole episodes in simulated households.

use agent::executive::{run_episode, EpisodeParams, EpisodeRecord, Priors};
use world::{Household, Layout};

fn house(layout: &str, seed: u64) -> Household {
    Household::sample(Layout::parse(layout).unwrap(), seed).unwrap()
}

/// Priors that put `mass` on the target's true room and surface.
fn informed(h: &Household, mass: f64) -> Priors {
    let truth = h.surface_of(&h.target).unwrap().name.clone();
    let mut p = Priors::uniform(h);
    for (ri, r) in h.rooms.iter().enumerate() {
        for (si, s) in r.surfaces.iter().enumerate() {
            if s.name == truth {
                p.rooms[ri] = mass * 10.0;
                p.surfaces[ri][si] = mass * 10.0;
            }
        }
    }
    p
}

fn without_wall_clock(mut r: EpisodeRecord) -> EpisodeRecord {
    r.planning_time = 0.0;
    r.plan_times.clear();
    r
}

#[test]
fn a_two_room_episode_succeeds_and_replays_bit_for_bit() {
    let h = house("2/4", 1);
    let params = EpisodeParams::default();
    let r = run_episode(&h, &Priors::uniform(&h), &params, None);
    assert!(r.success, "{r:#?}");
    assert!(r.detects >= 1 && r.replans >= r.detects);
    assert!(r.execution_time > 0.0 && r.base_distance > 0.0);
    let kinds: Vec<&str> = r.steps.iter().map(|s| s.action.as_str()).collect();
    assert_eq!(
        kinds.iter().filter(|k| **k == "pick").count(),
        1,
        "{kinds:?}"
    );
    assert_eq!(kinds.last(), Some(&"place"));
    let again = run_episode(&h, &Priors::uniform(&h), &params, None);
    assert_eq!(without_wall_clock(again), without_wall_clock(r));
}

#[test]
fn a_confident_prior_sends_the_robot_to_the_right_surface_first() {
    let h = house("4/8", 2);
    let truth = h.surface_of(&h.target).unwrap().name.clone();
    let r = run_episode(&h, &informed(&h, 1000.0), &EpisodeParams::default(), None);
    assert!(r.success, "{r:#?}");
    let detects: Vec<&str> = r
        .steps
        .iter()
        .filter(|s| s.action == "detect")
        .map(|s| s.detail.as_str())
        .collect();
    // One look covers part of a 2.8 m surface; the particle filter sends the next
    // look to the part not yet seen.
    assert!(
        detects.iter().all(|d| d.starts_with(&format!("{truth}:"))),
        "{detects:?}"
    );
    assert!(detects.len() <= 3, "{detects:?}");
    let uniform = run_episode(&h, &Priors::uniform(&h), &EpisodeParams::default(), None);
    assert!(uniform.success);
    assert!(
        uniform.detects >= r.detects,
        "{} vs {}",
        uniform.detects,
        r.detects
    );
}

#[test]
fn an_unreachable_goal_surface_ends_in_a_clear_failure() {
    let mut h = house("2/4", 1);
    // Move the goal surface inside a wall-enclosed pocket: outside every room, where
    // no base configuration can stand.
    let goal = h.goal_surface.clone();
    for s in h.rooms.iter_mut().flat_map(|r| &mut r.surfaces) {
        if s.name == goal {
            let dy = 30.0;
            s.body.center[1] += dy;
            for o in s
                .occluders
                .iter_mut()
                .map(|o| &mut o.center)
                .chain(s.objects.iter_mut().map(|o| &mut o.pose.center))
            {
                o[1] += dy;
            }
        }
    }
    // Generation never puts the target on the goal surface.
    assert_ne!(h.surface_of(&h.target).map(|s| s.name.clone()), Some(goal));
    let params = EpisodeParams {
        plan_time_limit: 5.0,
        ..EpisodeParams::default()
    };
    let t = std::time::Instant::now();
    let r = run_episode(&h, &informed(&h, 1000.0), &params, None);
    assert!(!r.success);
    let why = r.failure.unwrap();
    assert!(why.contains("no plan"), "{why}");
    assert!(t.elapsed().as_secs() < 120);
}

#[test]
fn streams_that_fail_often_still_let_the_episode_finish() {
    let h = house("2/4", 1);
    let params = EpisodeParams {
        stream_failure: 0.5,
        ..EpisodeParams::default()
    };
    let r = run_episode(&h, &Priors::uniform(&h), &params, None);
    assert!(r.success, "{r:#?}");
    let (calls, failed) = r.stream_calls;
    assert!(
        failed * 5 > calls,
        "{failed} of {calls} stream calls failed"
    );
    let clean = run_episode(&h, &Priors::uniform(&h), &EpisodeParams::default(), None);
    assert!(
        failed > clean.stream_calls.1,
        "{:?} vs {:?}",
        r.stream_calls,
        clean.stream_calls
    );
}

/// The CoCo-TAMP paper's appendix K: baseline, co-model and MCQA + co-model on the scripted
/// household. The language model's answers are stood in for by what the paper's model
/// said: the banana is like an apple (co-location strength 0.5), the boxes say nothing
/// (0), and an apple belongs in the kitchen (3:1). `cocotamp run --scenario appendix-k`
/// runs the same with the embedded model's real answers.
#[test]
fn appendix_k_co_location_and_priors_need_fewer_detects_than_baseline() {
    let h = world::scenario::appendix_k();
    let strength = |c: &str| if c == "banana" { 0.5 } else { 0.0 };
    let mcqa = Priors {
        rooms: vec![1.0, 3.0],
        surfaces: vec![vec![1.0, 1.0], vec![1.0]],
    };
    let detects = |priors: &Priors, co: bool| -> f64 {
        let seeds = 0..8u64;
        let total: usize = seeds
            .map(|seed| {
                let mut params = EpisodeParams {
                    seed,
                    ..EpisodeParams::default()
                };
                params.belief.colocation = co;
                let s = co.then_some(&strength as &dyn Fn(&str) -> f64);
                let r = run_episode(&h, priors, &params, s);
                assert!(r.success, "{r:#?}");
                r.detects
            })
            .sum();
        total as f64 / 8.0
    };
    let baseline = detects(&Priors::uniform(&h), false);
    let co_model = detects(&Priors::uniform(&h), true);
    let coco = detects(&mcqa, true);
    eprintln!("detects: baseline {baseline}, co-model {co_model}, mcqa+co-model {coco}");
    assert!(
        co_model < baseline,
        "co-model {co_model} vs baseline {baseline}"
    );
    assert!(
        coco < baseline,
        "mcqa+co-model {coco} vs baseline {baseline}"
    );
    assert!(
        coco <= co_model,
        "mcqa+co-model {coco} vs co-model {co_model}"
    );
}

/// A paper-setup household of `layout` and `seed`.
fn paper_house(layout: &str, seed: u64) -> Household {
    let g = agent::Setup::Paper.generation(
        Layout::parse(layout).unwrap(),
        seed,
        world::Placement::Commonsense,
    );
    Household::generate(&world::Housekeep::embedded(), &g).unwrap()
}

/// The surface of the first detect.
fn first_look(r: &EpisodeRecord) -> String {
    let look = r.steps.iter().find_map(|s| s.look.as_ref());
    look.expect("a detect").0.clone()
}

#[test]
fn the_abstract_level_looks_at_the_likeliest_surface_however_far() {
    // The farthest surface from the start is 1.5 times likelier than the others:
    // one level trades that for distance, the paper setup's ABSTRIPS layer does not.
    let h = paper_house("8/16", 4);
    let far = h
        .rooms
        .iter()
        .flat_map(|r| &r.surfaces)
        .max_by(|a, b| a.body.center[0].abs().total_cmp(&b.body.center[0].abs()))
        .unwrap()
        .name
        .clone();
    let (ri, si) = h.place_of(&h.target).unwrap();
    let mut priors = Priors::uniform(&h);
    for (i, r) in h.rooms.iter().enumerate() {
        for (j, s) in r.surfaces.iter().enumerate() {
            if s.name == far {
                priors.rooms[i] = 1.5;
                priors.surfaces[i][j] = 1.5;
            }
        }
    }
    let layered = agent::Setup::Paper.episode();
    let flat = EpisodeParams {
        hierarchy: Vec::new(),
        ..layered.clone()
    };
    let a = run_episode(&h, &priors, &layered, None);
    let b = run_episode(&h, &priors, &flat, None);
    assert!(a.success && b.success, "{:?} {:?}", a.failure, b.failure);
    assert_eq!(first_look(&a), far);
    assert_ne!(first_look(&b), far);
    // Exact detection: the target is found at the first look at its surface.
    let truth = &h.rooms[ri].surfaces[si].name;
    let looks = a.steps.iter().filter_map(|s| s.look.as_ref());
    assert_eq!(looks.filter(|l| &l.0 == truth).count(), 1);
}

#[test]
fn paper_co_location_counts_each_object_once_in_the_line_of_sight() {
    let h = paper_house("6/12", 2);
    let strength = |_: &str| 0.5;
    let params = agent::Setup::Paper.episode();
    let r = run_episode(&h, &Priors::uniform(&h), &params, Some(&strength));
    assert!(r.success, "{:?}", r.failure);
    let mut applied: Vec<&str> = Vec::new();
    for s in r.steps.iter().filter(|s| s.look.is_some()) {
        for (name, _) in &s.factors {
            assert!(!applied.contains(&name.as_str()), "{name} counted twice");
            assert!(s.seen.contains(name), "{name} was seen");
            applied.push(name);
        }
    }
    assert!(!applied.is_empty());
    let every = EpisodeParams {
        colocation_once: false,
        ..params.clone()
    };
    let r2 = run_episode(&h, &Priors::uniform(&h), &every, Some(&strength));
    let n2: usize = r2.steps.iter().map(|s| s.factors.len()).sum();
    let seen2: usize = r2
        .steps
        .iter()
        .filter(|s| s.look.is_some())
        .map(|s| s.seen.len())
        .sum();
    // Counted at every look, objects seen again count again.
    assert!(n2 > applied.len(), "{n2} vs {}", applied.len());
    assert!(n2 <= seen2);
}

#[test]
fn a_failing_belief_advisor_ends_the_episode_with_its_own_error() {
    use agent::executive::{run_episode_with, Advice, Consultation, Hooks};
    use agent::AdviceError;
    // Uniform priors in 4/8: the first look misses with near certainty, so the advisor
    // is consulted.
    let h = house("4/8", 3);
    let params = EpisodeParams::default();
    let mut asked = 0;
    let mut broken = |_: &Consultation| -> Result<Advice, AdviceError> {
        asked += 1;
        Err("the model server is down".into())
    };
    let hooks = Hooks {
        advisor: Some(&mut broken),
        ..Hooks::default()
    };
    let (r, _) = run_episode_with(&h, &Priors::uniform(&h), &params, hooks);
    assert_eq!(asked, 1);
    assert!(!r.success);
    assert_eq!(r.failure.as_deref(), Some("the model server is down"));

    // An answer of the wrong shape is refused by the belief, and said to be the advice's.
    let mut wrong = |c: &Consultation| -> Result<Advice, AdviceError> {
        Ok(Advice {
            rooms: vec![1.0; c.rooms.len() + 1],
            surfaces: vec![1.0; c.surfaces.len()],
        })
    };
    let hooks = Hooks {
        advisor: Some(&mut wrong),
        ..Hooks::default()
    };
    let (r, _) = run_episode_with(&h, &Priors::uniform(&h), &params, hooks);
    let failure = r.failure.unwrap_or_default();
    assert!(
        failure.starts_with("the belief advisor's answer: "),
        "{failure}"
    );
}

/// A robot that learns the occluders by seeing them (the authors' `task.known`) still
/// finds the target; it may waste looks on views an occluder it has not seen blocks,
/// so over these households it needs no fewer looks than the robot that knew every
/// occluder from the start.
#[test]
fn a_robot_that_discovers_the_occluders_wastes_looks_but_still_finds_the_target() {
    let mut wasted = 0;
    for seed in 0..6 {
        let h = paper_house("4/8", seed);
        let knowing = agent::Setup::Paper.episode();
        let learning = EpisodeParams {
            discover_obstacles: true,
            ..knowing.clone()
        };
        let a = run_episode(&h, &Priors::uniform(&h), &knowing, None);
        let b = run_episode(&h, &Priors::uniform(&h), &learning, None);
        assert!(
            a.success && b.success,
            "seed {seed}: {:?} {:?}",
            a.failure,
            b.failure
        );
        wasted += b.detects as i64 - a.detects as i64;
    }
    assert!(wasted >= 0, "discovering saved looks overall: {wasted}");
}

#[test]
fn a_detector_that_sees_along_the_particles_rays_finds_the_target_deterministically() {
    for seed in 0..4 {
        let h = paper_house("4/8", seed);
        let mut rays = agent::Setup::Paper.episode();
        rays.sim.detector = world::Detector::ParticleRays;
        let b = run_episode(&h, &Priors::uniform(&h), &rays, None);
        assert!(b.success, "seed {seed}: {:?}", b.failure);
        let again = run_episode(&h, &Priors::uniform(&h), &rays, None);
        assert_eq!(without_wall_clock(again), without_wall_clock(b));
    }
}
