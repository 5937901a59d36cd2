//! The incremental algorithm on a small line world: plans, costs, bindings checked as a
//! whole, failing and panicking streams reported, infeasibility detected.

use streams::*;

const DOMAIN: &str = "(define (domain line)
  (:requirements :action-costs)
  (:predicates (conf ?q) (step ?a ?b) (at ?q) (blocked ?q))
  (:functions (total-cost) (dist ?a ?b))
  (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b) (not (blocked ?b)))
     :effect (and (at ?b) (not (at ?a)) (increase (total-cost) (dist ?a ?b)) (increase (total-cost) 1))))";

const STREAMS: &str = "(define (stream line)
  (:stream next :inputs (?a) :domain (conf ?a) :outputs (?b) :certified (and (conf ?b) (step ?a ?b)))
  (:function (dist ?a ?b) (and (conf ?a) (conf ?b)))
  (:predicate (blocked ?q) (conf ?q)))";

fn problem(goal: i64) -> StreamProblem {
    let d = pddl::parse_domain(&pddl::Source::new("d.pddl", DOMAIN)).unwrap();
    let f = pddl::parse_streams(&pddl::Source::new("s.pddl", STREAMS), &d).unwrap();
    let mut p = StreamProblem::new(d, f);
    let q0 = p.object("q0", Value::new(0i64));
    let g = p.object("goal", Value::new(goal));
    p.init("conf", &[q0]).unwrap();
    p.init("at", &[q0]).unwrap();
    p.goal_facts(&[("at", &[g])]).unwrap();
    p
}

fn map(limit: i64, blocked: i64) -> StreamMap {
    StreamMap::new()
        .stream(
            "next",
            from_fn::<1, 1>(move |[a]| {
                let x = *a.get::<i64>()?;
                (x < limit).then(|| [Value::new(x + 1)])
            }),
        )
        .function("dist", |v| {
            (v[0].get::<i64>().unwrap() - v[1].get::<i64>().unwrap()).abs() as f64 * 2.0
        })
        .predicate("blocked", move |v| v[0].get::<i64>() == Some(&blocked))
}

#[test]
fn solves_with_summed_per_action_costs() {
    let mut p = problem(3);
    let r = solve_incremental(&mut p, &map(10, -1), &Options::default()).unwrap();
    let Outcome::Solved(plan) = &r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(plan.steps.len(), 3);
    assert!(
        plan.steps.iter().all(|s| s.cost == 3.0),
        "dist 2 + 1 per step: {plan:?}"
    );
    assert_eq!(plan.cost, 9.0);
    assert!(plan.display(&p.objects).contains("(move q0 v2)"));
    assert_eq!(r.stats.calls["next"].0, 3);
}

#[test]
fn proves_infeasible_when_every_stream_is_exhausted() {
    let mut p = problem(5);
    let r = solve_incremental(&mut p, &map(3, -1), &Options::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Infeasible);
    // A blocked configuration on the only path: infeasible too.
    let mut p = problem(3);
    let r = solve_incremental(&mut p, &map(10, 2), &Options::default()).unwrap();
    assert_ne!(
        std::mem::discriminant(&r.outcome),
        std::mem::discriminant(&Outcome::Solved(Plan {
            steps: vec![],
            cost: 0.0
        }))
    );
}

#[test]
fn binding_errors_list_every_problem_at_once() {
    let mut p = problem(3);
    let bad = StreamMap::new()
        .stream("next", from_fn::<2, 1>(|_| None))
        .stream("extra", from_test::<1>(|_| true))
        .function("dist", |_| 0.0);
    let Err(SolveError::Binding(e)) = solve_incremental(&mut p, &bad, &Options::default()) else {
        panic!()
    };
    assert_eq!(e.problems.len(), 3, "{e}");
    let text = e.to_string();
    assert!(text.contains("stream `next` takes 1 input(s)"), "{text}");
    assert!(
        text.contains("implementation `extra` matches no stream"),
        "{text}"
    );
    assert!(
        text.contains("predicate `blocked` has no implementation"),
        "{text}"
    );
}

#[test]
fn a_panicking_stream_is_reported_and_the_search_carries_on() {
    let mut p = problem(2);
    let flaky = StreamMap::new()
        .stream(
            "next",
            from_fn::<1, 1>(|[a]| {
                let x = *a.get::<i64>()?;
                assert!(x != 2, "cannot step from 2");
                Some([Value::new(x + 1)])
            }),
        )
        .function("dist", |_| 1.0)
        .predicate("blocked", |_| false);
    let r = solve_incremental(&mut p, &flaky, &Options::default()).unwrap();
    assert!(matches!(r.outcome, Outcome::Solved(_)), "{:?}", r.outcome);
    let mut p = problem(4);
    let r = solve_incremental(&mut p, &flaky, &Options::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Infeasible);
    assert!(
        r.stats
            .errors
            .iter()
            .any(|e| e.contains("panicked: cannot step from 2") && e.contains("= 2")),
        "{:?}",
        r.stats.errors
    );
}
