//! Discrete TAMP on a 6 × 3 grid: block A must go to the goal cell, where block B
//! stands; B has to be moved away first. The seed chooses the cells of A and B and
//! the goal (in different columns, so that the robot has to drive).

use crate::Example;
use rand::{Rng, SeedableRng};
use streams::{from_fn, from_test, StreamMap, StreamProblem, Value};

/// Columns and rows of the table.
const COLUMNS: i64 = 6;
const ROWS: i64 = 3;

/// A value of the grid world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cell {
    /// A table cell (column, row).
    Pose(i64, i64),
    /// The robot in front of a column.
    Conf(i64),
    /// A run from one column to another.
    Traj(i64, i64),
}

fn column(v: &Value) -> Option<i64> {
    match v.get::<Cell>()? {
        Cell::Pose(c, _) | Cell::Conf(c) => Some(*c),
        Cell::Traj(..) => None,
    }
}

/// The grid problem for `seed`.
pub fn build(seed: u64) -> Example {
    let (d, s) = crate::parse(
        include_str!("../pddl/discrete-tamp/domain.pddl"),
        include_str!("../pddl/discrete-tamp/stream.pddl"),
        "discrete-tamp",
    );
    let mut p = StreamProblem::new(d, s);
    let init = |p: &mut StreamProblem, pred: &str, args: &[streams::ObjectId]| {
        p.init(pred, args).expect("declared")
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut cells = Vec::new();
    for c in 0..COLUMNS {
        for r in 0..ROWS {
            let o = p.object(&format!("c{c}{r}"), Value::new(Cell::Pose(c, r)));
            init(&mut p, "pose", &[o]);
            cells.push((c, r, o));
        }
    }
    // A in the left half, the goal (with B on it) in the right half.
    let pick = |rng: &mut rand_chacha::ChaCha8Rng, cols: std::ops::Range<i64>| {
        let (c, r) = (rng.random_range(cols), rng.random_range(0..ROWS));
        cells
            .iter()
            .find(|x| x.0 == c && x.1 == r)
            .expect("on the grid")
            .2
    };
    let (pa, goal) = (pick(&mut rng, 0..3), pick(&mut rng, 3..COLUMNS));
    let a = p.object("a", Value::new("a".to_string()));
    let b = p.object("b", Value::new("b".to_string()));
    for (blk, pose) in [(a, pa), (b, goal)] {
        init(&mut p, "block", &[blk]);
        init(&mut p, "atpose", &[blk, pose]);
    }
    let q0 = p.object("q0", Value::new(Cell::Conf(rng.random_range(0..COLUMNS))));
    init(&mut p, "conf", &[q0]);
    init(&mut p, "atconf", &[q0]);
    init(&mut p, "handempty", &[]);
    p.goal_facts(&[("atpose", &[a, goal])]).expect("declared");
    let map = StreamMap::new()
        .stream(
            "inverse-kinematics",
            from_fn::<1, 1>(|[pose]| Some([Value::new(Cell::Conf(column(pose)?))])),
        )
        .stream(
            "plan-motion",
            from_fn::<2, 1>(|[q1, q2]| Some([Value::new(Cell::Traj(column(q1)?, column(q2)?))])),
        )
        .stream("test-cfree", from_test::<2>(|[p1, p2]| p1 != p2))
        .function("distance", |v| {
            column(&v[0])
                .zip(column(&v[1]))
                .map_or(0.0, |(u, w)| 1.0 + (u - w).abs() as f64)
        });
    Example { problem: p, map }
}
