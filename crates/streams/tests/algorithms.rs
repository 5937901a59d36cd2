//! The incremental, focused and adaptive algorithms on small line worlds: plans with per-action
//! costs, bindings checked as a whole, failing and panicking streams reported,
//! infeasibility detected.

use streams::*;

type Solver = fn(&mut StreamProblem, &StreamMap, &Options) -> Result<Report, SolveError>;
const SOLVERS: [(&str, Solver); 3] = [
    ("incremental", solve_incremental),
    ("focused", solve_focused),
    ("adaptive", solve_adaptive),
];

const DOMAIN: &str = "(define (domain line)
  (:requirements :action-costs)
  (:predicates (conf ?q) (step ?a ?b) (at ?q) (blocked ?q))
  (:functions (total-cost) (dist ?a ?b))
  (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b) (not (blocked ?b)))
     :effect (and (at ?b) (not (at ?a)) (increase (total-cost) (dist ?a ?b)) (increase (total-cost) 1))))";

/// Configurations 0..=4 are given; `adjacent` tests which steps exist.
const TESTS: &str = "(define (stream line)
  (:stream adjacent :inputs (?a ?b) :domain (and (conf ?a) (conf ?b)) :certified (step ?a ?b))
  (:function (dist ?a ?b) (and (conf ?a) (conf ?b)))
  (:predicate (blocked ?q) (conf ?q)))";

/// Only the start is given; `next` produces the configurations.
const GENERATOR: &str = "(define (stream line)
  (:stream next :inputs (?a) :domain (conf ?a) :outputs (?b) :certified (and (conf ?b) (step ?a ?b)))
  (:function (dist ?a ?b) (and (conf ?a) (conf ?b)))
  (:predicate (blocked ?q) (conf ?q)))";

fn int(v: &Value) -> i64 {
    *v.get::<i64>().unwrap()
}

fn problem(streams: &str, given: i64, goal: i64) -> StreamProblem {
    let d = pddl::parse_domain(&pddl::Source::new("d.pddl", DOMAIN)).unwrap();
    let f = pddl::parse_streams(&pddl::Source::new("s.pddl", streams), &d).unwrap();
    let mut p = StreamProblem::new(d, f);
    let mut ids = Vec::new();
    for q in 0..=given {
        let id = p.object(&format!("q{q}"), Value::new(q));
        p.init("conf", &[id]).unwrap();
        ids.push(id);
    }
    p.init("at", &[ids[0]]).unwrap();
    let g = p.object(&format!("q{goal}"), Value::new(goal));
    p.goal_facts(&[("at", &[g])]).unwrap();
    p
}

fn common(map: StreamMap, blocked: i64) -> StreamMap {
    map.function("dist", |v| (int(&v[0]) - int(&v[1])).abs() as f64 * 2.0)
        .predicate("blocked", move |v| int(&v[0]) == blocked)
}

fn adjacent(blocked: i64) -> StreamMap {
    common(
        StreamMap::new().stream("adjacent", from_test::<2>(|[a, b]| int(b) - int(a) == 1)),
        blocked,
    )
}

#[test]
fn both_algorithms_plan_with_summed_per_action_costs() {
    for (algo, solve) in SOLVERS {
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &adjacent(-1), &Options::default()).unwrap();
        let Outcome::Solved(plan) = &r.outcome else {
            panic!("{algo}: {:?}", r.outcome)
        };
        assert_eq!(plan.steps.len(), 3, "{algo}");
        assert!(
            plan.steps.iter().all(|s| s.cost == 3.0),
            "{algo}: dist 2 + 1 per step: {plan:?}"
        );
        assert_eq!(plan.cost, 9.0, "{algo}");
        assert!(
            plan.display(&p.objects).contains("(move q0 q1) ; cost 3"),
            "{algo}"
        );
    }
}

#[test]
fn focused_calls_only_the_streams_its_plans_need() {
    let mut calls = Vec::new();
    for (_, solve) in SOLVERS {
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &adjacent(-1), &Options::default()).unwrap();
        calls.push(r.stats.calls["adjacent"].0);
    }
    assert_eq!(
        calls[0], 25,
        "incremental tests every pair of the 5 configurations"
    );
    assert!(calls[1] < calls[0], "focused tested {} pairs", calls[1]);
}

#[test]
fn incremental_plans_over_generated_values() {
    let mut p = problem(GENERATOR, 0, 3);
    let next = StreamMap::new().stream(
        "next",
        from_fn::<1, 1>(|[a]| (int(a) < 10).then(|| [Value::new(int(a) + 1)])),
    );
    let r = solve_incremental(&mut p, &common(next, -1), &Options::default()).unwrap();
    let Outcome::Solved(plan) = &r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(plan.steps.len(), 3);
    assert_eq!(r.stats.calls["next"].0, 3);
}

#[test]
fn both_algorithms_prove_infeasibility() {
    for (algo, solve) in SOLVERS {
        // Configuration 2 is blocked and every path passes it.
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &adjacent(2), &Options::default()).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible, "{algo}");
    }
    let mut p = problem(GENERATOR, 0, 5);
    let next = StreamMap::new().stream(
        "next",
        from_fn::<1, 1>(|[a]| (int(a) < 3).then(|| [Value::new(int(a) + 1)])),
    );
    let r = solve_incremental(&mut p, &common(next, -1), &Options::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Infeasible);
}

#[test]
fn rules_certify_facts_for_free() {
    // `reach` follows from `step` by a rule; the goal asks for `reach`.
    const RULES: &str = "(define (stream line)
      (:stream adjacent :inputs (?a ?b) :domain (and (conf ?a) (conf ?b)) :certified (step ?a ?b))
      (:rule :inputs (?a ?b) :domain (step ?a ?b) :certified (blocked ?b))
      (:function (dist ?a ?b) (and (conf ?a) (conf ?b))))";
    for (algo, solve) in SOLVERS {
        let mut p = problem(RULES, 2, 2);
        p.goal_facts(&[("blocked", &[p.objects.by_name("q2").unwrap()])])
            .unwrap();
        let map = StreamMap::new()
            .stream("adjacent", from_test::<2>(|[a, b]| int(b) - int(a) == 1))
            .function("dist", |_| 0.0);
        let r = solve(&mut p, &map, &Options::default()).unwrap();
        let Outcome::Solved(plan) = &r.outcome else {
            panic!("{algo}: {:?}", r.outcome)
        };
        assert!(
            plan.steps.is_empty(),
            "{algo}: the rule alone reaches the goal once step(q1, q2) is certified"
        );
        assert!(r.stats.calls["adjacent"].0 >= 1, "{algo}");
    }
}

/// Steps of one, except into configuration 3.
fn into_three_rejected() -> StreamMap {
    common(
        StreamMap::new().stream(
            "adjacent",
            from_test::<2>(|[a, b]| int(b) - int(a) == 1 && int(b) != 3),
        ),
        -1,
    )
}

#[test]
fn infeasibility_names_the_unreachable_goal() {
    for (algo, solve) in SOLVERS {
        // Configuration 3 cannot be reached: `adjacent` rejects 2 -> 3.
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &into_three_rejected(), &Options::default()).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible, "{algo}");
        assert_eq!(r.stats.unreachable_goals, vec!["(at q3)"], "{algo}");
        assert!(
            r.stats
                .to_string()
                .contains("relaxed-unreachable goals: (at q3)"),
            "{algo}"
        );
    }
}

#[test]
fn binding_errors_list_every_problem_at_once() {
    let mut p = problem(TESTS, 2, 1);
    let bad = StreamMap::new()
        .stream("adjacent", from_fn::<1, 1>(|_| None))
        .stream("extra", from_test::<1>(|_| true))
        .function("dist", |_| 0.0)
        .optimistic_cost("dist", -1.0)
        .optimistic_cost("speed", 1.0);
    for (_, solve) in SOLVERS {
        let Err(SolveError::Binding(e)) = solve(&mut p, &bad, &Options::default()) else {
            panic!()
        };
        assert_eq!(e.problems.len(), 5, "{e}");
        let text = e.to_string();
        assert!(text.contains("optimistic cost -1 for `dist`"), "{text}");
        assert!(
            text.contains("optimistic cost for `speed`, which is no function"),
            "{text}"
        );
        assert!(
            text.contains("stream `adjacent` takes 2 input(s) and produces 0"),
            "{text}"
        );
        assert!(
            text.contains("implementation `extra` matches no stream"),
            "{text}"
        );
        assert!(
            text.contains("predicate `blocked` has no implementation"),
            "{text}"
        );
    }
}

#[test]
fn a_panicking_stream_is_reported_and_the_search_carries_on() {
    let flaky = || {
        common(
            StreamMap::new().stream(
                "adjacent",
                from_test::<2>(|[a, b]| {
                    assert!(int(a) != 1 || int(b) != 2, "cannot test 1 -> 2");
                    int(b) - int(a) == 1
                }),
            ),
            -1,
        )
    };
    for (algo, solve) in SOLVERS {
        let mut p = problem(TESTS, 4, 1);
        let r = solve(&mut p, &flaky(), &Options::default()).unwrap();
        assert!(
            matches!(r.outcome, Outcome::Solved(_)),
            "{algo}: {:?}",
            r.outcome
        );
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &flaky(), &Options::default()).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible, "{algo}");
        assert!(
            r.stats
                .errors
                .iter()
                .any(|e| e.contains("panicked: cannot test 1 -> 2") && e.contains("q1 = 1")),
            "{algo}: {:?}",
            r.stats.errors
        );
    }
}

#[test]
fn eager_streams_are_called_for_every_instance_before_planning() {
    let map = || {
        common(
            StreamMap::new()
                .stream(
                    "next",
                    from_fn::<1, 1>(|[a]| Some([Value::new(int(a) + 1)])),
                )
                .eager("next"),
            -1,
        )
    };
    let mut p = problem(GENERATOR, 0, 3);
    let r = solve_focused(&mut p, &map(), &Options::default()).unwrap();
    let Outcome::Solved(plan) = &r.outcome else {
        panic!("{:?}", r.outcome)
    };
    assert_eq!(plan.steps.len(), 3);
    // The eager generator feeds itself; the complexity level bounds it: instance k
    // (on configuration k, of complexity k) is called once the level reaches k.
    assert_eq!(r.stats.calls["next"], (3, 0), "{:?}", r.stats.calls);
    let unknown = StreamMap::new().eager("nothing");
    let err = unknown.check(&p.streams).unwrap_err();
    assert!(err.to_string().contains("eager stream `nothing`"), "{err}");
}

#[test]
fn the_report_names_the_stream_instance_that_blocked_the_best_plan() {
    // Every step into 3 is rejected; the cheapest optimistic plan jumps 0 -> 3.
    for (name, solve) in [
        ("focused", solve_focused as Solver),
        ("adaptive", solve_adaptive),
    ] {
        let mut p = problem(TESTS, 4, 3);
        let r = solve(&mut p, &into_three_rejected(), &Options::default()).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible, "{name}");
        let blocked = r.stats.blocked_by.clone().expect("a blocking instance");
        assert!(blocked.contains("(cost 7)"), "{name}: {blocked}");
        assert!(
            blocked.contains("stream `adjacent` on (q0, q3)"),
            "{name}: {blocked}"
        );
        assert!(r.stats.to_string().contains(&blocked));
    }
}

#[test]
fn a_problem_file_gives_objects_facts_costs_and_goal_for_pure_pddl_use() {
    let d = pddl::parse_domain(&pddl::Source::new("d.pddl", DOMAIN)).unwrap();
    let f = pddl::parse_streams(
        &pddl::Source::new(
            "s.pddl",
            "(define (stream line)
               (:stream adjacent :inputs (?a ?b) :domain (and (conf ?a) (conf ?b))
                  :certified (step ?a ?b)))",
        ),
        &d,
    )
    .unwrap();
    let problem = pddl::parse_problem(
        &pddl::Source::new(
            "p.pddl",
            "(define (problem three) (:domain line) (:objects q0 q1 q2 q3)
               (:init (conf q0) (conf q1) (conf q2) (conf q3) (at q0)
                      (= (dist q0 q1) 2) (= (dist q1 q2) 0.5) (= (dist q2 q3) 1)
                      (= (dist q1 q0) 2) (= (dist q2 q1) 0.5) (= (dist q3 q2) 1)
                      (= (dist q0 q2) 1) (= (dist q2 q0) 1) (= (dist q1 q3) 1)
                      (= (dist q3 q1) 1) (= (dist q0 q3) 0) (= (dist q3 q0) 0)
                      (= (dist q0 q0) 0) (= (dist q1 q1) 0) (= (dist q2 q2) 0)
                      (= (dist q3 q3) 0))
               (:goal (at q3)) (:metric minimize (total-cost)))",
        ),
        &d,
    )
    .unwrap();
    // Without a stream for `dist`, every value the optimistic search may need is given
    // (only adjacent steps exist, which the streams decide).
    let digit = |v: &Value| v.get::<String>().and_then(|s| s[1..].parse::<i64>().ok());
    let map = StreamMap::new().stream(
        "adjacent",
        from_test::<2>(move |[a, b]| {
            digit(a)
                .zip(digit(b))
                .is_some_and(|(x, y)| (x - y).abs() == 1)
        }),
    );
    for (name, solve) in SOLVERS {
        let mut p = StreamProblem::from_pddl(d.clone(), f.clone(), &problem).unwrap();
        let r = solve(&mut p, &map, &Options::default()).unwrap();
        let Outcome::Solved(plan) = &r.outcome else {
            panic!("{name}: {:?}", r.outcome)
        };
        let costs: Vec<f64> = plan.steps.iter().map(|s| s.cost).collect();
        assert_eq!(costs, [3.0, 1.5, 2.0], "{name}");
    }
    let typed = pddl::parse_domain(&pddl::Source::new(
        "t.pddl",
        "(define (domain t) (:types thing) (:predicates (p ?x - thing)))",
    ))
    .unwrap();
    let tp = pddl::parse_problem(
        &pddl::Source::new(
            "tp.pddl",
            "(define (problem q) (:domain t) (:objects x - thing) (:init (p x)) (:goal (p x)))",
        ),
        &typed,
    )
    .unwrap();
    let empty =
        pddl::parse_streams(&pddl::Source::new("e.pddl", "(define (stream t))"), &typed).unwrap();
    let err = StreamProblem::from_pddl(typed, empty, &tp).err().unwrap();
    assert!(
        err.to_string().contains("object `x` has type `thing`"),
        "{err}"
    );
}

/// Simulated time: one second per call of the `adjacent` stream.
#[derive(Debug, Default)]
struct CallClock(std::sync::atomic::AtomicU64);

impl Clock for CallClock {
    fn now(&self) -> std::time::Duration {
        std::time::Duration::from_secs(self.0.load(std::sync::atomic::Ordering::SeqCst))
    }
}

#[test]
fn the_time_limit_is_held_on_the_clock_the_caller_gives() {
    for (algo, solve) in SOLVERS {
        let run = |limit: u64| {
            let clock = std::sync::Arc::new(CallClock::default());
            let ticks = std::sync::Arc::clone(&clock);
            let adjacent = from_test::<2>(move |[a, b]| {
                ticks.0.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                int(b) - int(a) == 1
            });
            let options = Options {
                time_limit: std::time::Duration::from_secs(limit),
                clock,
                ..Options::default()
            };
            let mut p = problem(TESTS, 4, 3);
            let map = common(StreamMap::new().stream("adjacent", adjacent), -1);
            solve(&mut p, &map, &options).unwrap()
        };
        // Two simulated seconds are too few for any algorithm, whatever the wall clock
        // says, and a run stops at the same call every time.
        let short = run(2);
        assert_eq!(short.outcome, Outcome::Timeout, "{algo}");
        let calls = short.stats.calls["adjacent"].0;
        assert_eq!(run(2).stats.calls["adjacent"].0, calls, "{algo}");
        assert!(matches!(run(1000).outcome, Outcome::Solved(_)), "{algo}");
    }
}
