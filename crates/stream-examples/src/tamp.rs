//! Continuous 1-D TAMP: block A must go into the narrow red region, where block B
//! stands; B has to be moved away first. Positions are millimetres on a line.

use crate::Example;
use rand::{Rng, SeedableRng};
use streams::{from_fn, from_gen_fn, from_test, StreamMap, StreamProblem, Value};

/// Block width, mm.
const WIDTH: i64 = 1000;
/// Regions: name, [lo, hi] in mm.
const REGIONS: [(&str, i64, i64); 2] = [("grey", -8000, 3000), ("red", 4000, 5200)];

/// A pose or configuration on the line (mm), tagged to keep kinds apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Q {
    /// A block position.
    Pose(i64),
    /// A robot configuration above x.
    Conf(i64),
    /// A straight motion.
    Traj(i64, i64),
}

fn x(v: &Value) -> Option<i64> {
    match v.get::<Q>()? {
        Q::Pose(x) | Q::Conf(x) => Some(*x),
        Q::Traj(..) => None,
    }
}

/// The blocking problem.
pub fn build(seed: u64) -> Example {
    let (d, s) = crate::parse(
        include_str!("../pddl/tamp/domain.pddl"),
        include_str!("../pddl/tamp/stream.pddl"),
        "tamp",
    );
    let mut p = StreamProblem::new(d, s);
    let init = |p: &mut StreamProblem, pred: &str, args: &[streams::ObjectId]| {
        p.init(pred, args).expect("declared")
    };
    let a = p.object("a", Value::new("a".to_string()));
    let b = p.object("b", Value::new("b".to_string()));
    let grasp = p.object("top", Value::new("top-grasp".to_string()));
    for (name, _, _) in REGIONS {
        let r = p.object(name, Value::new(name.to_string()));
        init(&mut p, "region", &[r]);
    }
    let pa = p.object("pa", Value::new(Q::Pose(-5000)));
    let pb = p.object("pb", Value::new(Q::Pose(4600)));
    let q0 = p.object("q0", Value::new(Q::Conf(0)));
    for (blk, pose) in [(a, pa), (b, pb)] {
        init(&mut p, "block", &[blk]);
        init(&mut p, "grasp", &[blk, grasp]);
        init(&mut p, "pose", &[blk, pose]);
        init(&mut p, "atpose", &[blk, pose]);
    }
    init(&mut p, "conf", &[q0]);
    init(&mut p, "atconf", &[q0]);
    init(&mut p, "handempty", &[]);
    init(&mut p, "canmove", &[]);
    let red = p.objects.by_name("red").expect("made above");
    p.goal_facts(&[("in", &[a, red])]).expect("declared");
    let map = StreamMap::new()
        .stream(
            "sample-pose",
            from_gen_fn::<2, 1, _>(move |[blk, r]: &[Value; 2]| {
                let name = r.get::<String>().cloned().unwrap_or_default();
                let (_, lo, hi) = REGIONS
                    .iter()
                    .copied()
                    .find(|(n, _, _)| *n == name)
                    .unwrap_or(("", 0, -1));
                let salt =
                    blk.get::<String>().map_or(0, |s| s.len() as u64) * 7919 + name.len() as u64;
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ salt);
                std::iter::repeat_with(move || {
                    if hi - lo < WIDTH {
                        return Vec::new();
                    }
                    vec![[Value::new(Q::Pose(
                        rng.random_range(lo + WIDTH / 2..=hi - WIDTH / 2),
                    ))]]
                })
            }),
        )
        .stream(
            "inverse-kinematics",
            from_fn::<3, 1>(|[_, pose, _]| Some([Value::new(Q::Conf(x(pose)?))])),
        )
        .stream(
            "plan-motion",
            from_fn::<2, 1>(|[q1, q2]| Some([Value::new(Q::Traj(x(q1)?, x(q2)?))])),
        )
        .stream(
            "test-cfree",
            from_test::<4>(|[b1, p1, b2, p2]| {
                b1 == b2
                    || x(p1)
                        .zip(x(p2))
                        .is_some_and(|(u, v)| (u - v).abs() >= WIDTH)
            }),
        )
        .function("distance", |v| {
            x(&v[0])
                .zip(x(&v[1]))
                .map_or(0.0, |(u, w)| (u - w).abs() as f64 / 1000.0 + 1.0)
        });
    Example { problem: p, map }
}
