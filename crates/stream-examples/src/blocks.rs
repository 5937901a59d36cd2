//! Blocksworld with a trivial stream: `placeable ?x ?y` holds for distinct blocks.

use crate::Example;
use streams::{from_test, StreamMap, StreamProblem, Value};

/// Four blocks, a-on-b-on-c-on-d wanted from a reversed tower.
pub fn build(_seed: u64) -> Example {
    let (d, s) = crate::parse(
        include_str!("../pddl/blocks/domain.pddl"),
        include_str!("../pddl/blocks/stream.pddl"),
        "blocks",
    );
    let mut p = StreamProblem::new(d, s);
    let names = ["a", "b", "c", "d"];
    let ids: Vec<_> = names
        .iter()
        .map(|n| p.object(n, Value::new(n.to_string())))
        .collect();
    for &b in &ids {
        p.init("block", &[b]).expect("declared");
    }
    p.init("handempty", &[]).expect("declared");
    p.init("ontable", &[ids[0]]).expect("declared");
    for w in ids.windows(2) {
        p.init("on", &[w[1], w[0]]).expect("declared");
    }
    p.init("clear", &[ids[3]]).expect("declared");
    p.goal_facts(&[
        ("on", &[ids[0], ids[1]]),
        ("on", &[ids[1], ids[2]]),
        ("on", &[ids[2], ids[3]]),
    ])
    .expect("declared");
    let map = StreamMap::new().stream("placeable", from_test::<2>(|[x, y]| x != y));
    Example { problem: p, map }
}
