//! Streams answered by another program (here small Python scripts, run by `python3`).

use std::path::PathBuf;
use std::time::Duration;
use streams::{solve_incremental, External, Options, Outcome, StreamProblem, Value};

const DOMAIN: &str = "(define (domain line)
  (:predicates (conf ?q) (step ?a ?b) (at ?q))
  (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b))
     :effect (and (at ?b) (not (at ?a)))))";
const STREAMS: &str = "(define (stream line)
  (:stream next :inputs (?a) :domain (conf ?a) :outputs (?b)
     :certified (and (conf ?b) (step ?a ?b))))";

/// Writes `body` (Python, after a stdin loop header) to a script of its own.
fn script(name: &str, body: &str) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("cocotamp-external-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join(format!("{name}.py"));
    let text =
        format!("import json, sys, time\nfor line in sys.stdin:\n    r = json.loads(line)\n{body}");
    std::fs::write(&path, text).unwrap();
    vec!["python3".into(), path.display().to_string()]
}

/// The line problem: from 0 to 3, one step at a time; the stream program numbers.
fn solve(program: &[String], timeout: Duration) -> (Outcome, Option<String>) {
    let domain = pddl::parse_domain(&pddl::Source::new("d", DOMAIN)).unwrap();
    let file = pddl::parse_streams(&pddl::Source::new("s", STREAMS), &domain).unwrap();
    let external = External::spawn(program, timeout).unwrap();
    let map = external.map(&file);
    let mut p = StreamProblem::new(domain, file);
    let q0 = p.object("q0", Value::new(streams::JsonValue("0".into())));
    let q3 = p.object("q3", Value::new(streams::JsonValue("3".into())));
    p.init("conf", &[q0]).unwrap();
    p.init("at", &[q0]).unwrap();
    p.goal_facts(&[("at", &[q3])]).unwrap();
    let options = Options {
        time_limit: Duration::from_secs(20),
        ..Options::default()
    };
    let report = solve_incremental(&mut p, &map, &options).unwrap();
    (report.outcome, external.failure())
}

#[test]
fn a_python_stream_program_solves_the_line() {
    let program = script(
        "next",
        "    x = r['inputs'][0]\n    out = [[x + 1]] if r['stream'] == 'next' and x < 10 else []\n    print(json.dumps({'outputs': out, 'done': True}), flush=True)\n",
    );
    let (outcome, failure) = solve(&program, Duration::from_secs(10));
    assert_eq!(failure, None);
    let Outcome::Solved(plan) = outcome else {
        panic!("{outcome:?}")
    };
    assert_eq!(plan.steps.len(), 3);
}

#[test]
fn a_reply_that_is_not_json_stops_the_program_with_its_line() {
    let program = script("chatty", "    print('computing...', flush=True)\n");
    let (outcome, failure) = solve(&program, Duration::from_secs(10));
    assert!(!matches!(outcome, Outcome::Solved(_)));
    let failure = failure.expect("a failure");
    assert!(
        failure.contains("not JSON") && failure.contains("computing..."),
        "{failure}"
    );
}

#[test]
fn a_program_that_does_not_answer_in_time_is_stopped() {
    let program = script("slow", "    time.sleep(30)\n");
    let t = std::time::Instant::now();
    let (_, failure) = solve(&program, Duration::from_millis(300));
    assert!(failure.expect("a failure").contains("did not answer"));
    assert!(t.elapsed() < Duration::from_secs(15));
}

#[test]
fn a_program_that_exits_is_reported() {
    let program = script("quits", "    sys.exit(3)\n");
    let (_, failure) = solve(&program, Duration::from_secs(10));
    let failure = failure.expect("a failure");
    assert!(
        failure.contains("ended") && failure.contains('3'),
        "{failure}"
    );
}

#[test]
fn a_tuple_of_the_wrong_size_fails_the_call_and_the_planner_goes_on() {
    let program = script(
        "wide",
        "    print(json.dumps({'outputs': [[1, 2]], 'done': True}), flush=True)\n",
    );
    let (outcome, failure) = solve(&program, Duration::from_secs(10));
    assert_eq!(failure, None);
    assert!(!matches!(outcome, Outcome::Solved(_)), "{outcome:?}");
}

#[test]
fn a_missing_program_is_a_spawn_error() {
    let err = External::spawn(&["/nonexistent/streams".into()], Duration::from_secs(1))
        .err()
        .expect("an error");
    assert!(err.to_string().contains("/nonexistent/streams"), "{err}");
}
