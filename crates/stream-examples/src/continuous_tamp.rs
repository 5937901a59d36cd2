//! Continuous 2-D TAMP (after PDDLStream's `continuous_tamp`): three blocks of different
//! sizes stand on a floor line; block A must go into the red region, where block B
//! stands, so B has to be moved away first. A tall block C stands between them: a
//! gripper moving low, or carrying a block low, hits it, so motions have to lift over.
//! Placements are sampled in regions, grasp configurations come from inverse
//! kinematics, motions are straight or lifted paths, and placements and swept motions
//! are checked for collisions. Lengths are millimetres; the seed drives every sampler
//! and shifts A and C a little.

use crate::Example;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use streams::{from_fn, from_gen_fn, from_test, StreamMap, StreamProblem, Value};

/// Blocks: name, width, height (mm).
const BLOCKS: [(&str, i64, i64); 3] = [("a", 1000, 800), ("b", 1200, 1600), ("c", 800, 2200)];
/// Regions on the floor: name, [lo, hi] (mm).
const REGIONS: [(&str, i64, i64); 2] = [("grey", -9000, 2500), ("red", 3500, 5500)];
/// The gripper: width and height of its box, whose bottom centre is the configuration.
const GRIPPER: (i64, i64) = (500, 300);
/// Nothing may rise above this.
const CEILING: i64 = 4500;
/// Lifted paths at sampled heights a motion stream offers after the highest and the
/// straight one.
const LIFTS: usize = 4;

/// A value of the 2-D world.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum V {
    /// A block's pose: the centre of its bottom edge.
    Pose(i64, i64),
    /// A gripper configuration: the centre of its bottom edge.
    Conf(i64, i64),
    /// A path of configurations, with the held block's (width, height) if any.
    Traj(Vec<(i64, i64)>, Option<(i64, i64)>),
}

fn point(v: &Value) -> Option<(i64, i64)> {
    match v.get::<V>()? {
        V::Pose(x, y) | V::Conf(x, y) => Some((*x, *y)),
        V::Traj(..) => None,
    }
}

fn size(block: &Value) -> Option<(i64, i64)> {
    let name = block.get::<String>()?;
    BLOCKS
        .iter()
        .find(|(n, _, _)| n == name)
        .map(|&(_, w, h)| (w, h))
}

/// A deterministic generator for a stream's inputs.
fn rng_for(seed: u64, parts: &[&Value]) -> ChaCha8Rng {
    let mut h = 0xcbf2_9ce4_8422_2325u64 ^ seed;
    for p in parts {
        for b in format!("{p:?}").bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
        }
    }
    ChaCha8Rng::seed_from_u64(h)
}

/// The blocking problem for `seed`.
pub fn build(seed: u64) -> Example {
    build_with(seed, &REGIONS)
}

/// A deliberately unsolvable variant: the red region is narrower than block A, so
/// no placement of A in it exists (for the diagnostics).
pub fn build_narrow(seed: u64) -> Example {
    let (red_lo, _) = (REGIONS[1].1, REGIONS[1].2);
    build_with(seed, &[REGIONS[0], ("red", red_lo, red_lo + 900)])
}

fn build_with(seed: u64, regions: &[(&'static str, i64, i64)]) -> Example {
    let (d, s) = crate::parse(
        include_str!("../pddl/continuous-tamp/domain.pddl"),
        include_str!("../pddl/continuous-tamp/stream.pddl"),
        "continuous-tamp",
    );
    let mut p = StreamProblem::new(d, s);
    let init = |p: &mut StreamProblem, pred: &str, args: &[streams::ObjectId]| {
        p.init(pred, args).expect("declared")
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let grasp = p.object("top", Value::new("top-grasp".to_string()));
    for &(name, _, _) in regions {
        let r = p.object(name, Value::new(name.to_string()));
        init(&mut p, "region", &[r]);
    }
    let starts = [
        -6000 + rng.random_range(-10..=10) * 100,
        -500 + rng.random_range(-5..=5) * 100,
    ];
    let mut ids = Vec::new();
    for (k, (name, _, _)) in BLOCKS.iter().enumerate() {
        let x = match *name {
            "a" => starts[0],
            "b" => 4400,
            _ => starts[1],
        };
        let blk = p.object(name, Value::new(name.to_string()));
        let pose = p.object(&format!("p{name}"), Value::new(V::Pose(x, 0)));
        init(&mut p, "block", &[blk]);
        init(&mut p, "grasp", &[blk, grasp]);
        init(&mut p, "pose", &[blk, pose]);
        init(&mut p, "atpose", &[blk, pose]);
        ids.push(blk);
        debug_assert_eq!(ids.len(), k + 1);
    }
    let q0 = p.object("q0", Value::new(V::Conf(-3000, 3500)));
    init(&mut p, "conf", &[q0]);
    init(&mut p, "atconf", &[q0]);
    init(&mut p, "handempty", &[]);
    init(&mut p, "canmove", &[]);
    let red = p.objects.by_name("red").expect("made above");
    p.goal_facts(&[("in", &[ids[0], red])]).expect("declared");
    Example {
        problem: p,
        map: streams(seed, regions.to_vec()),
    }
}

fn streams(seed: u64, regions: Vec<(&'static str, i64, i64)>) -> StreamMap {
    StreamMap::new()
        .stream(
            "sample-pose",
            from_gen_fn::<2, 1, _>(move |[blk, r]: &[Value; 2]| {
                let (w, _) = size(blk).unwrap_or((i64::MAX / 4, 0));
                let name = r.get::<String>().cloned().unwrap_or_default();
                let (lo, hi) = regions
                    .iter()
                    .find(|(n, _, _)| *n == name)
                    .map_or((0, -1), |&(_, lo, hi)| (lo + w / 2, hi - w / 2));
                let mut rng = rng_for(seed, &[blk, r]);
                std::iter::from_fn(move || {
                    (lo <= hi).then(|| vec![[Value::new(V::Pose(rng.random_range(lo..=hi), 0))]])
                })
            }),
        )
        .stream(
            "inverse-kinematics",
            from_fn::<3, 1>(|[blk, pose, _]| {
                let ((x, y), (_, h)) = (point(pose)?, size(blk)?);
                Some([Value::new(V::Conf(x, y + h))])
            }),
        )
        .stream(
            "plan-free-motion",
            from_gen_fn::<2, 1, _>(move |[q1, q2]: &[Value; 2]| motions(seed, q1, q2, None)),
        )
        .stream(
            "plan-holding-motion",
            from_gen_fn::<6, 1, _>(move |[q1, _, q2, _, blk, _]: &[Value; 6]| {
                motions(seed, q1, q2, size(blk))
            }),
        )
        .stream(
            "test-cfree",
            from_test::<4>(|[b1, p1, b2, p2]| apart(b1, p1, b2, p2)),
        )
        .predicate("trajcollision", |v| {
            let (Some(V::Traj(path, held)), Some(at), Some(dims)) =
                (v[0].get::<V>(), point(&v[2]), size(&v[1]))
            else {
                return true;
            };
            !path_clear(path, *held, at, dims)
        })
        // Every motion takes at least its fixed half second.
        .optimistic_cost("duration", 0.5)
        .function("duration", |v| match v[0].get::<V>() {
            Some(V::Traj(path, _)) => 0.5 + length(path) / 1000.0,
            _ => f64::NAN,
        })
}

/// Whether block `b1` at `p1` and `b2` at `p2` do not overlap (a block never collides
/// with itself).
fn apart(b1: &Value, p1: &Value, b2: &Value, p2: &Value) -> bool {
    if b1 == b2 {
        return true;
    }
    let footprints = point(p1).zip(point(p2)).zip(size(b1).zip(size(b2)));
    footprints
        .is_some_and(|(((x1, _), (x2, _)), ((w1, _), (w2, _)))| 2 * (x1 - x2).abs() >= w1 + w2)
}

/// Paths from `q1` to `q2`: first lifted to the highest safe height (clear of every
/// block that fits under the ceiling), then straight, then lifted to sampled heights
/// in between (shorter, but they may hit a block).
fn motions(
    seed: u64,
    q1: &Value,
    q2: &Value,
    held: Option<(i64, i64)>,
) -> impl Iterator<Item = Vec<[Value; 1]>> + Send + 'static {
    let ends = point(q1).zip(point(q2));
    let mut rng = rng_for(seed, &[q1, q2]);
    let top = CEILING - GRIPPER.1;
    (0..=LIFTS + 1).map_while(move |k| {
        let ((x1, y1), (x2, y2)) = ends?;
        let lifted = |h| vec![(x1, y1), (x1, h), (x2, h), (x2, y2)];
        let low = y1.max(y2) + 100;
        let path = match k {
            0 => lifted(top),
            1 => vec![(x1, y1), (x2, y2)],
            _ if low < top => lifted(rng.random_range(low..top)),
            _ => return Some(Vec::new()),
        };
        Some(vec![[Value::new(V::Traj(path, held))]])
    })
}

fn length(path: &[(i64, i64)]) -> f64 {
    path.windows(2)
        .map(|w| ((w[1].0 - w[0].0) as f64).hypot((w[1].1 - w[0].1) as f64))
        .sum()
}

/// Whether the gripper (and the held block below it) moving along `path` stays clear
/// of a block of size `dims` standing at `at`; touching is clear.
fn path_clear(
    path: &[(i64, i64)],
    held: Option<(i64, i64)>,
    at: (i64, i64),
    dims: (i64, i64),
) -> bool {
    let (w, h) = (dims.0 as f64, dims.1 as f64);
    let block = [
        at.0 as f64 - w / 2.0,
        at.1 as f64,
        at.0 as f64 + w / 2.0,
        at.1 as f64 + h,
    ];
    // Moving boxes as (offset of the centre from the configuration, half extents).
    let mut boxes = vec![(
        (0.0, GRIPPER.1 as f64 / 2.0),
        (GRIPPER.0 as f64 / 2.0, GRIPPER.1 as f64 / 2.0),
    )];
    if let Some((hw, hh)) = held {
        boxes.push(((0.0, -hh as f64 / 2.0), (hw as f64 / 2.0, hh as f64 / 2.0)));
    }
    path.windows(2).all(|seg| {
        boxes.iter().all(|&((ox, oy), (hx, hy))| {
            let from = (seg[0].0 as f64 + ox, seg[0].1 as f64 + oy);
            let to = (seg[1].0 as f64 + ox, seg[1].1 as f64 + oy);
            let grown = [block[0] - hx, block[1] - hy, block[2] + hx, block[3] + hy];
            !segment_enters(from, to, grown)
        })
    })
}

/// Whether the segment passes through the open box [x0, y0, x1, y1] (slab test).
fn segment_enters(from: (f64, f64), to: (f64, f64), b: [f64; 4]) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, d, lo, hi) in [
        (from.0, to.0 - from.0, b[0], b[2]),
        (from.1, to.1 - from.1, b[1], b[3]),
    ] {
        if d.abs() < 1e-12 {
            if p <= lo + 1e-6 || p >= hi - 1e-6 {
                return false;
            }
            continue;
        }
        let (a, c) = ((lo - p) / d, (hi - p) / d);
        t0 = t0.max(a.min(c));
        t1 = t1.min(a.max(c));
    }
    t1 - t0 > 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_low_straight_path_hits_the_block_between_and_a_lifted_one_clears_it() {
        let c = (0, 0);
        let dims = (800, 2200);
        assert!(!path_clear(&[(-3000, 800), (3000, 1600)], None, c, dims));
        let lifted = [(-3000, 800), (-3000, 2600), (3000, 2600), (3000, 1600)];
        assert!(path_clear(&lifted, None, c, dims));
        // A held block 800 high hangs below the gripper: 2600 is too low with it.
        assert!(!path_clear(&lifted, Some((1000, 800)), c, dims));
        // Touching from above (the gripper resting on the block) is clear.
        assert!(path_clear(&[(0, 4000), (0, 2200)], None, c, dims));
        assert!(!path_clear(&[(0, 4000), (0, 2100)], None, c, dims));
    }

    #[test]
    fn blocks_are_clear_when_their_footprints_do_not_overlap() {
        let (a, b) = (Value::new("a".to_string()), Value::new("b".to_string()));
        let at = |x| Value::new(V::Pose(x, 0));
        // a is 1000 wide, b 1200: centres 1100 apart touch.
        assert!(apart(&a, &at(0), &b, &at(1100)));
        assert!(!apart(&a, &at(0), &b, &at(1099)));
        assert!(
            apart(&a, &at(0), &a, &at(0)),
            "a block does not collide with itself"
        );
    }
}
