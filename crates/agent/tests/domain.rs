//! The household domain and stream files, solved by the stream planner on a toy
//! world with one-dimensional geometry: two surfaces in two rooms, the target's
//! location uncertain, belief 0.95 on the farther surface. Checks the domain's logic
//! (detect before pick, pick before place, the cheaper detect first) before the world
//! is wired in.

use streams::{
    from_fn, solve_focused, solve_incremental, Options, Outcome, StreamMap, StreamProblem, Value,
};

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum V {
    Name(String),
    /// A pose on a surface (surface index, slot).
    Pose(usize, i64),
    Grasp,
    /// A base configuration (x in decimetres).
    Conf(i64),
    Head(i64),
    Traj(i64, i64),
}

const SURFACES: [(&str, &str, i64, f64); 2] = [
    ("table", "kitchen", 40, 0.05),
    ("desk", "office", -30, 0.95),
];

fn surface_x(i: usize) -> i64 {
    SURFACES[i].2
}

fn problem() -> (StreamProblem, StreamMap) {
    let (d, s) = agent::domain().expect("the shipped files parse");
    let mut p = StreamProblem::new(d, s);
    let name = |p: &mut StreamProblem, n: &str| p.object(n, Value::new(V::Name(n.to_string())));
    let apple = name(&mut p, "apple");
    p.init("item", &[apple]).unwrap();
    p.init("uncertain", &[apple]).unwrap();
    let mut goal = None;
    for (s, r, _, _) in SURFACES {
        let so = name(&mut p, s);
        let ro = name(&mut p, r);
        p.init("surface", &[so]).unwrap();
        p.init("room", &[ro]).unwrap();
        p.init("inroom", &[so, ro]).unwrap();
        goal.get_or_insert(so);
    }
    // The goal surface is a third one, known to be empty.
    let shelf = name(&mut p, "shelf");
    p.init("surface", &[shelf]).unwrap();
    p.init("stackable", &[apple, shelf]).unwrap();
    let q0 = p.object("q0", Value::new(V::Conf(0)));
    p.init("bconf", &[q0]).unwrap();
    p.init("atbconf", &[q0]).unwrap();
    p.init("handempty", &[]).unwrap();
    p.goal_facts(&[("on", &[apple, shelf])]).unwrap();
    let index = |v: &Value| {
        let V::Name(n) = v.get::<V>()? else {
            return None;
        };
        SURFACES
            .iter()
            .position(|s| s.0 == n)
            .or((n == "shelf").then_some(2))
    };
    let pose_x = |v: &Value| match v.get::<V>()? {
        V::Pose(s, slot) => Some(if *s == 2 { 90 } else { surface_x(*s) } + slot),
        _ => None,
    };
    let conf_x = |v: &Value| match v.get::<V>()? {
        V::Conf(x) => Some(*x),
        _ => None,
    };
    let map = StreamMap::new()
        .stream(
            "sample-pose",
            from_fn::<2, 1>(move |[_, s]| Some([Value::new(V::Pose(index(s)?, 1))])),
        )
        .stream(
            "sample-grasp",
            from_fn::<1, 1>(|_| Some([Value::new(V::Grasp)])),
        )
        .stream(
            "inverse-kinematics",
            from_fn::<3, 1>(move |[_, p, _]| Some([Value::new(V::Conf(pose_x(p)? - 5))])),
        )
        .stream(
            "plan-base-motion",
            from_fn::<2, 1>(move |[a, b]| Some([Value::new(V::Traj(conf_x(a)?, conf_x(b)?))])),
        )
        .stream(
            "sample-bpose",
            from_fn::<2, 1>(move |[_, s]| Some([Value::new(V::Pose(index(s)?, 0))])),
        )
        .stream(
            "inverse-visibility",
            from_fn::<3, 3>(move |[_, p, _]| {
                let x = pose_x(p)?;
                Some([
                    Value::new(V::Conf(x - 10)),
                    Value::new(V::Head(x)),
                    Value::new(V::Traj(x, x)),
                ])
            }),
        )
        .function("movecost", move |v| {
            1.0 + (conf_x(&v[0]).unwrap_or(0) - conf_x(&v[1]).unwrap_or(0)).abs() as f64 / 10.0
        })
        .function("detectcost", move |v| {
            let i = index(&v[1]).expect("a surface");
            1.0 / SURFACES[i].3
        });
    (p, map)
}

fn actions(plan: &streams::Plan, p: &StreamProblem) -> Vec<String> {
    plan.steps
        .iter()
        .map(|s| {
            let args: Vec<&str> = s
                .args
                .iter()
                .map(|&o| p.objects.get(o).name.as_str())
                .collect();
            format!("{} {}", s.action, args.join(" "))
        })
        .collect()
}

#[test]
fn the_plan_detects_where_the_belief_is_highest_then_picks_and_places() {
    for solve in [solve_focused, solve_incremental] {
        let (mut p, map) = problem();
        let report = solve(&mut p, &map, &Options::default()).unwrap();
        let Outcome::Solved(plan) = &report.outcome else {
            panic!("{:?}", report.outcome)
        };
        let a = actions(plan, &p);
        let kinds: Vec<&str> = a
            .iter()
            .map(|s| s.split(' ').next().unwrap())
            .filter(|k| *k != "move_base")
            .collect();
        assert_eq!(kinds, vec!["detect", "pick", "place"], "{a:?}");
        let detect = a.iter().find(|s| s.starts_with("detect")).unwrap();
        assert!(
            detect.contains(" desk office "),
            "the 0.95 surface first, though farther: {a:?}"
        );
    }
}
