//! PDDLStream's dialect: what PDDLStream's reader (and its Fast Downward fork's
//! translator) accept in domain and stream files beyond strict PDDL.
//!
//! - `total-cost` may be increased without being declared in `:functions`;
//! - a predicate may be used without a `:predicates` declaration (streams certify it,
//!   or it is only written in formulas): it is declared with the arity of its first
//!   use;
//! - a predicate may be declared twice with the same arity;
//! - a stream file may certify, or take as its domain, predicates the domain file
//!   never names.
//!
//! Strict PDDL stays the default of `cocotamp plan`; the dialect is for stream
//! problems (the Python package reads every file with it).

use crate::ast::{Domain, Signature, Typed};
use crate::sexpr::SExpr;

/// Which PDDL a reader accepts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dialect {
    /// PDDL as the IPC defines it: everything used is declared, once.
    #[default]
    Strict,
    /// PDDLStream's leniencies (see the module's documentation).
    PddlStream,
}

/// Heads of formula and effect lists that are not predicates (numeric effects are
/// skipped whole by [`used_predicates`]).
const KEYWORDS: &[&str] = &[
    "and", "or", "not", "imply", "exists", "forall", "when", "=", "either",
];

/// Adds `total-cost` to the functions when `sections` use it without declaring it
/// (a domain that never names it keeps unit costs).
pub(crate) fn implicit_total_cost(domain: &mut Domain, sections: &[SExpr]) -> bool {
    if domain.function("total-cost").is_some() || !sections.iter().any(names_total_cost) {
        return false;
    }
    domain.functions.push(Signature {
        name: "total-cost".into(),
        params: Vec::new(),
    });
    true
}

/// Whether `e` names `total-cost` anywhere.
fn names_total_cost(e: &SExpr) -> bool {
    match e.as_list() {
        Some(items) => items.iter().any(names_total_cost),
        None => e.is_atom("total-cost"),
    }
}

/// The predicates used in `e` (a formula or effect, or a whole section) that
/// `known` does not name, with the arity of their first use.
pub(crate) fn used_predicates(
    e: &SExpr,
    known: &dyn Fn(&str) -> bool,
    out: &mut Vec<(String, usize)>,
) {
    let Some(items) = e.as_list() else {
        return;
    };
    let head = items.first().and_then(SExpr::as_atom);
    match head {
        // Numeric effects and comparisons name functions, not predicates.
        Some("increase" | "decrease" | "assign" | "scale-up" | "scale-down") => {}
        Some(h) if !h.starts_with(':') && !h.starts_with('?') && !KEYWORDS.contains(&h) => {
            let args_are_terms = items[1..].iter().all(|a| a.as_atom().is_some());
            if args_are_terms && !known(h) && !out.iter().any(|(n, _)| n == h) {
                out.push((h.to_string(), items.len() - 1));
            }
        }
        _ => {
            // A list after `:fluents` (or `:inputs`, …) names predicates or
            // variables, not atoms.
            let mut skip = false;
            for i in items {
                if !skip {
                    used_predicates(i, known, out);
                }
                skip = i.as_atom().is_some_and(|a| NOT_FORMULAS.contains(&a));
            }
        }
    }
}

/// Keys whose value is a list of names rather than a formula.
const NOT_FORMULAS: &[&str] = &[":fluents", ":inputs", ":outputs", ":parameters", ":vars"];

/// Declares predicate `name` of `arity` (untyped parameters).
pub(crate) fn declare(domain: &mut Domain, name: &str, arity: usize) {
    domain.predicates.push(Signature {
        name: name.to_string(),
        params: (0..arity)
            .map(|i| Typed {
                name: format!("?x{i}"),
                types: vec!["object".into()],
                span: crate::Span::default(),
            })
            .collect(),
    });
}

#[cfg(test)]
mod tests {
    use crate::{parse_domain, parse_domain_with, parse_streams_lenient, Dialect, Source};

    const DOMAIN: &str = "(define (domain d)
      (:predicates (conf ?q) (at ?q) (at ?q))
      (:functions (Distance ?a ?b))
      (:action move :parameters (?a ?b)
        :precondition (and (at ?a) (Motion ?a ?b) (not (Unsafe)))
        :effect (and (at ?b) (not (at ?a)) (increase (total-cost) (Distance ?a ?b)))))";

    const STREAMS: &str = "(define (stream s)
      (:function (Distance ?a ?b) (and (conf ?a) (conf ?b)))
      (:stream motion :inputs (?a ?b) :domain (and (conf ?a) (conf ?b)) :fluents (at)
        :outputs () :certified (and (Motion ?a ?b) (Reachable ?b))))";

    #[test]
    fn pddlstreams_leniencies_are_accepted_in_its_dialect_only() {
        let src = Source::new("domain.pddl", DOMAIN);
        let strict = parse_domain(&src).unwrap_err().to_string();
        assert!(strict.contains("declared twice"), "{strict}");
        let mut d = parse_domain_with(&src, Dialect::PddlStream).unwrap();
        assert!(d.function("total-cost").is_some());
        let plain = "(define (domain p) (:predicates (a)) (:action x :parameters () :effect (a)))";
        let p = parse_domain_with(&Source::new("p.pddl", plain), Dialect::PddlStream).unwrap();
        assert!(
            p.function("total-cost").is_none(),
            "unit costs stay unit costs"
        );
        assert_eq!(d.predicate("motion").map(|p| p.params.len()), Some(2));
        assert_eq!(d.predicate("unsafe").map(|p| p.params.len()), Some(0));
        assert_eq!(d.predicates.iter().filter(|p| p.name == "at").count(), 1);
        let s = parse_streams_lenient(&Source::new("stream.pddl", STREAMS), &mut d).unwrap();
        assert_eq!(s.streams[0].fluents, ["at"]);
        assert_eq!(d.predicate("reachable").map(|p| p.params.len()), Some(1));
        assert!(
            d.predicate("distance").is_none(),
            "functions are not predicates"
        );
    }

    #[test]
    fn durative_actions_are_refused_by_name() {
        let text = "(define (domain t) (:durative-action go :parameters ()))";
        let err = parse_domain_with(&Source::new("t.pddl", text), Dialect::PddlStream)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("durative actions") && err.contains("t.pddl:1"),
            "{err}"
        );
    }
}
