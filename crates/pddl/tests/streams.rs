//! Stream files: the PDDLStream syntax (and the appendix's abbreviations) parse, and
//! PDDLStream's validation rules are located errors.

use pddl::{parse_domain, parse_streams, Source};

const DOMAIN: &str = "(define (domain tamp)
  (:predicates (BConf ?q) (BTraj ?t) (BaseMotion ?q1 ?t ?q2) (AtBConf ?q)
               (IsItem ?o) (IsSurf ?s) (PoseB ?o ?p ?s) (Vis ?o ?p ?bq ?hq ?ht) (Collides ?t))
  (:functions (Distance ?q1 ?q2))
  (:action move :parameters (?q1 ?t ?q2)
    :precondition (and (AtBConf ?q1) (BaseMotion ?q1 ?t ?q2) (not (Collides ?t)))
    :effect (and (AtBConf ?q2) (not (AtBConf ?q1)) (increase (total-cost) (Distance ?q1 ?q2)))))";

fn domain() -> pddl::Domain {
    parse_domain(&Source::new(
        "domain.pddl",
        DOMAIN.replace(
            "(:functions (Distance",
            "(:functions (total-cost) (Distance",
        ),
    ))
    .unwrap()
}

fn parse(text: &str) -> Result<pddl::StreamFile, pddl::ParseError> {
    parse_streams(&Source::new("stream.pddl", text), &domain())
}

#[test]
fn parses_streams_functions_predicates_and_rules() {
    let f = parse(
        "(define (stream tamp)
          (:stream motion :inputs (?q1 ?q2) :domain (and (BConf ?q1) (BConf ?q2))
             :fluents (AtBConf) :outputs (?t) :certified (and (BTraj ?t) (BaseMotion ?q1 ?t ?q2)))
          (:stream sample-PoseB :inp (?o ?s) :dom (and (IsItem ?o) (IsSurf ?s)) :out (?pb)
             :cert (and (PoseB ?o ?pb ?s)))
          (:stream inverse-visibility :inp (?o ?pb ?s) :dom (and (IsItem ?o) (IsSurf ?s) (PoseB ?o ?pb ?s))
             :out (?hq ?ht ?bq) :cert (and (Vis ?o ?pb ?bq ?hq ?ht) (BConf ?bq)))
          (:stream test-free :inputs (?t) :domain (BTraj ?t) :certified ())
          (:function (Distance ?q1 ?q2) (and (BConf ?q1) (BConf ?q2)))
          (:predicate (Collides ?t) (and (BTraj ?t)))
          (:rule :inputs (?q) :domain (AtBConf ?q) :certified (BConf ?q)))",
    )
    .unwrap();
    assert_eq!(f.streams.len(), 4);
    assert_eq!(f.streams[0].fluents, vec!["atbconf"]);
    assert_eq!(f.streams[1].outputs, vec!["?pb"]);
    assert!(f.streams[3].is_test());
    assert_eq!(f.functions[0].name, "distance");
    assert_eq!(f.predicates[0].name, "collides");
    assert_eq!(f.rules.len(), 1);
}

fn err(text: &str) -> pddl::ParseError {
    parse(&format!("(define (stream s)\n{text})")).unwrap_err()
}

#[test]
fn domain_parameters_must_be_inputs() {
    let e = err(" (:stream s :inputs (?a) :domain (and (BConf ?a) (BTraj ?t)) :outputs (?t) :certified (BTraj ?t))");
    assert_eq!((e.location.line, e.location.column), (2, 57));
    assert!(e.message.contains("`?t` is an output"), "{}", e.message);
}

#[test]
fn certified_parameters_must_be_inputs_or_outputs() {
    let e = err(" (:stream s :inputs (?a) :domain (BConf ?a) :outputs (?t) :certified (BaseMotion ?a ?t ?b))");
    assert!(e.message.contains("`?b` is not bound"), "{}", e.message);
}

#[test]
fn inputs_and_outputs_are_distinct_variables() {
    let e =
        err(" (:stream s :inputs (?a ?a) :domain (BConf ?a) :outputs (?t) :certified (BTraj ?t))");
    assert!(e.message.contains("appears twice"), "{}", e.message);
    let e = err(" (:stream s :inputs (?a) :domain (BConf ?a) :outputs (?a) :certified (BTraj ?a))");
    assert!(e.message.contains("appears twice"), "{}", e.message);
    let e = err(" (:stream s :inputs (a) :domain (BConf a) :certified (BConf a))");
    assert!(e.message.contains("expected a variable"), "{}", e.message);
}

#[test]
fn arities_predicates_and_constants_are_checked() {
    let e =
        err(" (:stream s :inputs (?a) :domain (BConf ?a ?a) :outputs (?t) :certified (BTraj ?t))");
    assert!(
        e.message.contains("takes 1 argument(s), found 2"),
        "{}",
        e.message
    );
    let e = err(" (:stream s :inputs (?a) :domain (BConf ?a) :outputs (?t) :certified (Traj ?t))");
    assert!(
        e.message.contains("unknown predicate `traj`"),
        "{}",
        e.message
    );
    let e = err(" (:stream s :inputs (?a) :domain (BConf ?a) :outputs (?t) :certified (BaseMotion ?a ?t home))");
    assert!(
        e.message.contains("unknown constant or object `home`"),
        "{}",
        e.message
    );
    let e = err(" (:function (Length ?t) (BTraj ?t))");
    assert!(
        e.message
            .contains("not declared in the domain's `:functions`"),
        "{}",
        e.message
    );
    let e = err(" (:stream s :inputs (?a) :domain (or (BConf ?a)) :certified (BConf ?a))");
    assert!(e.message.contains("conjunction of atoms"), "{}", e.message);
    let e = err(" (:stream s :inputs (?a) :domainx (BConf ?a))");
    assert!(e.message.contains("found `:domainx`"), "{}", e.message);
}

#[test]
fn names_fluents_and_rules_are_checked_where_they_are() {
    let e = err(" (:stream)");
    assert_eq!((e.location.line, e.location.column), (2, 2));
    assert!(
        e.message.contains("expected a stream name"),
        "{}",
        e.message
    );
    let e = err(" (:stream s :inputs (?q) :domain (BConf ?q) :fluents (AtBConf Holding) :outputs (?t) :certified (BTraj ?t))");
    assert_eq!((e.location.line, e.location.column), (2, 63));
    assert!(
        e.message
            .contains("unknown predicate `holding` in `:fluents`"),
        "{}",
        e.message
    );
    let e = err(" (:stream lazy :inputs (?q))");
    assert_eq!((e.location.line, e.location.column), (2, 11));
    assert!(
        e.message.contains("stream `lazy` certifies nothing"),
        "{}",
        e.message
    );
    let e = err(" (:rule :inputs (?q) :domain (AtBConf ?q) :outputs (?t) :certified (BConf ?q))");
    assert!(
        e.message.contains("a `:rule` has no outputs, found"),
        "{}",
        e.message
    );
}

#[test]
fn an_optimizers_variables_and_constraints_are_its_component_streams() {
    let f = parse(
        "(define (stream tamp)
          (:optimizer planner
            (:variables (?t)
              :inputs (?q1 ?q2)
              :domain (and (BConf ?q1) (BConf ?q2))
              :graph (BaseMotion ?q1 ?t ?q2))
            (:constraint (Collides ?t)
              :necessary (BTraj ?t))
            (:objective Distance)))",
    )
    .unwrap();
    let names: Vec<&str> = f.streams.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["planner-t", "planner-collides"]);
    let (v, c) = (&f.streams[0], &f.streams[1]);
    assert_eq!(
        (v.inputs.len(), v.outputs.as_slice()),
        (2, &["?t".to_string()][..])
    );
    assert_eq!(v.certified[0].predicate, "basemotion");
    assert_eq!(v.optimizer.as_deref(), Some("planner"));
    assert!(c.is_test() && c.inputs == ["?t"] && c.certified[0].predicate == "collides");
    assert_eq!(c.domain[0].predicate, "btraj");
    assert_eq!(c.optimizer.as_deref(), Some("planner"));
}

#[test]
fn an_optimizers_mistakes_are_located() {
    let e = err("(:optimizer planner (:bogus (?t)))");
    assert_eq!(
        (e.location.line, e.location.column),
        (2, 21),
        "{}",
        e.message
    );
    assert!(e.message.contains("`(:variables ...)`"), "{}", e.message);
    let e = err("(:optimizer planner (:variables (?t) :graph (Nope ?t)))");
    assert!(
        e.message.contains("unknown predicate `nope`"),
        "{}",
        e.message
    );
    let e = err("(:optimizer planner (:variables (?t) :range (BTraj ?t)))");
    assert!(
        e.message
            .contains("expected `:inputs`, `:domain` or `:graph`"),
        "{}",
        e.message
    );
}
