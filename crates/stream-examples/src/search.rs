//! The belief-space search of the CoCo-TAMP paper's appendix A in miniature: an item is in one
//! of three rooms with known probabilities; detecting in room r costs 1 / p(r); the
//! robot samples a viewpoint per room and moves at cost 1 + distance.

use crate::Example;
use rand::{Rng, SeedableRng};
use streams::{from_fn, StreamMap, StreamProblem, Value};

/// A 2-D configuration in centimetres (integers, so values compare exactly).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Conf(pub i64, pub i64);

const ROOMS: [(&str, (i64, i64), f64); 3] = [
    ("kitchen", (800, 0), 0.6),
    ("living_room", (0, 600), 0.3),
    ("bathroom", (-300, 0), 0.1),
];

/// The apple, three rooms; the robot starts at the origin.
pub fn build(seed: u64) -> Example {
    let (d, s) = crate::parse(
        include_str!("../pddl/search/domain.pddl"),
        include_str!("../pddl/search/stream.pddl"),
        "search",
    );
    let mut p = StreamProblem::new(d, s);
    let apple = p.object("apple", Value::new("apple".to_string()));
    p.init("item", &[apple]).expect("declared");
    for (name, _, _) in ROOMS {
        let r = p.object(name, Value::new(name.to_string()));
        p.init("room", &[r]).expect("declared");
    }
    let start = p.object("start", Value::new(Conf(0, 0)));
    p.init("conf", &[start]).expect("declared");
    p.init("at", &[start]).expect("declared");
    p.goal_facts(&[("found", &[apple])]).expect("declared");
    let map = StreamMap::new()
        .stream(
            "sample-view",
            from_fn::<1, 1>(move |[r]| {
                let name = r.get::<String>()?;
                let (i, (_, (x, y), _)) =
                    ROOMS.iter().enumerate().find(|(_, (n, _, _))| n == name)?;
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                    seed.wrapping_mul(31).wrapping_add(i as u64),
                );
                Some([Value::new(Conf(
                    x + rng.random_range(-50..=50),
                    y + rng.random_range(-50..=50),
                ))])
            }),
        )
        .function("movecost", |v| {
            let (a, b) = (
                v[0].get::<Conf>().expect("conf"),
                v[1].get::<Conf>().expect("conf"),
            );
            1.0 + (((a.0 - b.0).pow(2) + (a.1 - b.1).pow(2)) as f64).sqrt() / 100.0
        })
        .function("detectcost", |v| {
            let room = v[1].get::<String>().expect("room");
            let p = ROOMS
                .iter()
                .find(|(n, _, _)| n == room)
                .map_or(0.0, |r| r.2);
            (1.0 / p.max(1e-3)).min(1e3)
        });
    Example { problem: p, map }
}
