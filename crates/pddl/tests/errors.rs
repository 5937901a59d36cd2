//! Malformed input gives an error at the right place that says what was expected.

use pddl::{parse_domain, parse_problem, Source};

const DOMAIN: &str = "(define (domain d)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block) (clear ?x - block))
  (:action a :parameters (?x - block) :precondition (clear ?x) :effect (not (clear ?x))))";

fn domain_err(text: &str) -> pddl::ParseError {
    parse_domain(&Source::new("d.pddl", text)).unwrap_err()
}

fn at(e: &pddl::ParseError) -> (usize, usize) {
    (e.location.line, e.location.column)
}

#[test]
fn unknown_predicate_points_at_its_name() {
    let text = DOMAIN.replace("(clear ?x) :effect", "(claer ?x) :effect");
    let e = domain_err(&text);
    assert_eq!(at(&e), (5, 54));
    assert!(
        e.message.contains("unknown predicate `claer`"),
        "{}",
        e.message
    );
    let shown = e.to_string();
    assert!(
        shown.starts_with("d.pddl:5:54: unknown predicate"),
        "{shown}"
    );
    assert!(shown.contains("^^^^^"), "{shown}");
}

#[test]
fn arity_mismatch_says_how_many_arguments() {
    let e = domain_err(&DOMAIN.replace(":precondition (clear ?x)", ":precondition (on ?x)"));
    assert!(
        e.message.contains("takes 2 argument(s), found 1"),
        "{}",
        e.message
    );
}

#[test]
fn unbound_variable_is_an_error() {
    let e = domain_err(&DOMAIN.replace(":effect (not (clear ?x))", ":effect (not (clear ?y))"));
    assert!(
        e.message.contains("variable `?y` is not bound"),
        "{}",
        e.message
    );
}

#[test]
fn unsupported_requirement_is_named() {
    let e = domain_err(&DOMAIN.replace(":typing", ":durative-actions"));
    assert_eq!(at(&e), (2, 26));
    assert!(e
        .message
        .contains("unsupported requirement `:durative-actions`"));
}

#[test]
fn unknown_type_and_unclosed_list() {
    let e = domain_err(&DOMAIN.replace("(?x - block)", "(?x - blok)"));
    assert!(e
        .message
        .contains("unknown type `blok` (did you mean `block`?)"));
    let e = domain_err(&DOMAIN[..DOMAIN.len() - 1]);
    assert_eq!(at(&e), (1, 1));
    assert!(e.message.contains("expected `)`"));
}

#[test]
fn problem_errors_name_unknown_objects_and_missing_goal() {
    let d = parse_domain(&Source::new("d.pddl", DOMAIN)).unwrap();
    let p = |t: &str| parse_problem(&Source::new("p.pddl", t), &d).unwrap_err();
    let e = p("(define (problem p) (:domain d) (:objects a - block)\n (:init (clear b)) (:goal (clear a)))");
    assert_eq!(at(&e), (2, 16));
    assert!(e.message.contains("unknown constant or object `b`"));
    let e = p("(define (problem p) (:domain d) (:objects table - block)\n (:init (clear tabel)) (:goal (clear table)))");
    assert!(
        e.message.contains("`tabel` (did you mean `table`?)"),
        "{}",
        e.message
    );
    let e = p("(define (problem p) (:domain d) (:objects zebra - block)\n (:init (clear a)) (:goal (clear zebra)))");
    assert!(
        !e.message.contains("did you mean"),
        "nothing near `a`: {}",
        e.message
    );
    let e = p("(define (problem p) (:domain d) (:objects a - block) (:init))");
    assert!(e.message.contains("expected a `(:goal ...)` section"));
    let e = p("(define (problem p) (:domain other) (:goal (and)))");
    assert!(e.message.contains("domain `other`"));
}

#[test]
fn case_and_comments_are_ignored() {
    let text = DOMAIN
        .to_uppercase()
        .replace("(:TYPES BLOCK)", "(:TYPES BLOCK) ; a comment (");
    let d = parse_domain(&Source::new("d.pddl", text)).unwrap();
    assert_eq!(d.actions[0].name, "a");
}

#[test]
fn a_file_of_the_wrong_kind_says_what_it_is() {
    let d = pddl::parse_domain(&pddl::Source::new(
        "d.pddl",
        "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p)))",
    ))
    .unwrap();
    let stream = pddl::Source::new("s.pddl", "(define (stream s) (:stream x :outputs (?y)))");
    let e = pddl::parse_problem(&stream, &d).unwrap_err().to_string();
    assert!(
        e.contains("PDDLStream stream file") && e.contains("cocotamp.pddlstream"),
        "{e}"
    );
    let problem = pddl::Source::new("p.pddl", "(define (problem p) (:domain d) (:goal (p)))");
    let e = pddl::parse_domain(&problem).unwrap_err().to_string();
    assert!(e.contains("this is a problem file"), "{e}");
}
