//! Streams with `:fluents` see the state of the plan step they are evaluated for.

use std::sync::{Arc, Mutex};
use streams::*;

const DOMAIN: &str = "(define (domain corridor)
  (:requirements :action-costs)
  (:constants c0 c1 c2 c3 c4)
  (:predicates (cell ?c) (path ?a ?t ?b) (at ?c) (boxat ?c) (stowed))
  (:functions (total-cost))
  (:action move :parameters (?a ?t ?b) :precondition (and (at ?a) (path ?a ?t ?b))
     :effect (and (at ?b) (not (at ?a)) (increase (total-cost) 1)))
  (:action stow-box :parameters (?c) :precondition (and (boxat ?c) (at STOW))
     :effect (and (not (boxat ?c)) (stowed) (increase (total-cost) 5))))";

/// The motion planner goes straight when no box stands between the cells, in the
/// state the motion is planned for, and around the box otherwise.
const STREAMS: &str = "(define (stream corridor)
  (:stream plan-path :inputs (?a ?b) :domain (and (cell ?a) (cell ?b)) :fluents (boxat)
     :outputs (?t) :certified (path ?a ?t ?b)))";

type Solver = fn(&mut StreamProblem, &StreamMap, &Options) -> Result<Report, SolveError>;
/// (from, to, boxes seen, path) per call.
type Log = Arc<Mutex<Vec<(i64, i64, Vec<i64>, String)>>>;

/// The box can be stowed only from cell `stow` (0: before leaving, 4: on arrival).
fn problem(stow: u32) -> StreamProblem {
    let domain = DOMAIN.replace("STOW", &format!("c{stow}"));
    let d = pddl::parse_domain(&pddl::Source::new("d.pddl", &domain)).unwrap();
    let f = pddl::parse_streams(&pddl::Source::new("s.pddl", STREAMS), &d).unwrap();
    let mut p = StreamProblem::new(d, f);
    let cells: Vec<ObjectId> = (0..5i64)
        .map(|k| p.constant(&format!("c{k}"), Value::new(k)))
        .collect();
    for &c in &cells {
        p.init("cell", &[c]).unwrap();
    }
    p.init("at", &[cells[0]]).unwrap();
    p.init("boxat", &[cells[2]]).unwrap();
    p.goal_facts(&[("at", &[cells[4]]), ("stowed", &[])])
        .unwrap();
    p
}

fn map(log: Log) -> StreamMap {
    StreamMap::new().stream(
        "plan-path",
        from_fluent_fn::<2, 1>(move |[a, b], fluents| {
            let (a, b) = (*a.get::<i64>()?, *b.get::<i64>()?);
            let boxes: Vec<i64> = fluents
                .iter()
                .filter(|(p, _)| p == "boxat")
                .filter_map(|(_, args)| args[0].get::<i64>().copied())
                .collect();
            let (lo, hi) = (a.min(b), a.max(b));
            let clear = !boxes.iter().any(|&x| x >= lo && x <= hi);
            let path = format!("{} {a}-{b}", if clear { "straight" } else { "around" });
            log.lock().unwrap().push((a, b, boxes, path.clone()));
            Some([Value::new(path)])
        }),
    )
}

#[test]
fn a_fluent_motion_stream_is_planned_in_the_state_of_its_step() {
    for (name, solve) in [
        ("focused", solve_focused as Solver),
        ("adaptive", solve_adaptive),
    ] {
        for (stow, expected) in [(0, "straight 0-4"), (4, "around 0-4")] {
            let log: Log = Arc::default();
            let mut p = problem(stow);
            let r = solve(&mut p, &map(log.clone()), &Options::default()).unwrap();
            let Outcome::Solved(plan) = &r.outcome else {
                panic!("{name}: {:?}\n{}", r.outcome, r.stats)
            };
            let text = plan.display(&p.objects);
            assert_eq!(plan.cost, 6.0, "{name}: {text}");
            let stow_at = stow;
            let stow = plan
                .steps
                .iter()
                .position(|s| s.action == "stow-box")
                .unwrap();
            let mv = plan.steps.iter().position(|s| s.action == "move").unwrap();
            let path = p
                .objects
                .get(plan.steps[mv].args[1])
                .value
                .get::<String>()
                .unwrap()
                .clone();
            // The box is there for the motion exactly when the plan moves before stowing.
            assert_eq!(path, expected, "{name}: {text}");
            assert_eq!(mv > stow, stow_at == 0, "{name}: {text}");
            let log = log.lock().unwrap();
            let call = log
                .iter()
                .find(|c| c.3 == path)
                .expect("the plan's motion was planned");
            assert_eq!(call.2.is_empty(), mv > stow, "{name}: {log:?}");
        }
    }
}

#[test]
fn the_incremental_algorithm_refuses_fluent_streams_with_a_clear_error() {
    let mut p = problem(0);
    let err = solve_incremental(&mut p, &map(Arc::default()), &Options::default()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("stream `plan-path` has `:fluents`"), "{text}");
    assert!(text.contains("focused and adaptive"), "{text}");
}
