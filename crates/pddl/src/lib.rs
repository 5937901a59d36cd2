//! The PDDL front end of cocotamp.
//!
//! It reads domain, problem and PDDLStream stream files (STRIPS, typing, ADL, derived predicates, action
//! costs) into a typed AST and checks them: undeclared predicates, wrong arities,
//! unbound variables, unknown types or objects and unsupported requirements are errors
//! that name `file:line:column`, show the line and say what was expected.
//!
//! ```
//! use pddl::{parse_domain, parse_problem, Source};
//! let domain = Source::new("d.pddl", "(define (domain d) (:predicates (p ?x))
//!     (:action a :parameters (?x) :precondition (not (p ?x)) :effect (p ?x)))");
//! let domain = parse_domain(&domain).unwrap();
//! let problem = Source::new("p.pddl", "(define (problem q) (:domain d) (:objects o) (:goal (p o)))");
//! let problem = parse_problem(&problem, &domain).unwrap();
//! assert_eq!(problem.objects[0].name, "o");
//!
//! let bad = Source::new("p.pddl", "(define (problem q) (:domain d)\n  (:goal (p o)))");
//! let err = parse_problem(&bad, &domain).unwrap_err();
//! assert_eq!(err.location.to_string(), "p.pddl:2:13");
//! ```

pub mod ast;
pub mod dialect;
mod domain;
pub mod error;
mod optimizer;
mod parse;
mod problem;
pub mod sexpr;
pub mod source;
pub mod spelling;
mod stream;

pub use ast::*;
pub use dialect::Dialect;
pub use domain::{parse_domain, parse_domain_with, SUPPORTED_REQUIREMENTS};
pub use error::{Error, ParseError};
pub use problem::parse_problem;
pub use source::{read_at_most, Location, Source, Span, MAX_SOURCE_BYTES};
pub use stream::{
    parse_streams, parse_streams_lenient, FunctionDecl, PredicateDecl, StreamDecl, StreamFile,
};

/// Reads and parses a domain file.
pub fn read_domain(path: impl AsRef<std::path::Path>) -> Result<Domain, Error> {
    let src = read_source(path.as_ref())?;
    Ok(parse_domain(&src)?)
}

/// Reads and parses a problem file against `domain`.
pub fn read_problem(path: impl AsRef<std::path::Path>, domain: &Domain) -> Result<Problem, Error> {
    let src = read_source(path.as_ref())?;
    Ok(parse_problem(&src, domain)?)
}

/// Reads and parses a stream file against `domain`.
pub fn read_streams(
    path: impl AsRef<std::path::Path>,
    domain: &Domain,
) -> Result<StreamFile, Error> {
    let src = read_source(path.as_ref())?;
    Ok(parse_streams(&src, domain)?)
}

/// Parses a domain and its stream file as PDDLStream reads them
/// ([`Dialect::PddlStream`], predicates first named in the stream file declared in
/// the domain): what its users' files rely on.
pub fn parse_pddlstream(
    domain: &Source,
    streams: &Source,
) -> Result<(Domain, StreamFile), ParseError> {
    let mut d = parse_domain_with(domain, Dialect::PddlStream)?;
    let s = parse_streams_lenient(streams, &mut d)?;
    Ok((d, s))
}

/// Reads a domain and its stream file as PDDLStream does ([`parse_pddlstream`]).
pub fn read_pddlstream(
    domain: impl AsRef<std::path::Path>,
    streams: impl AsRef<std::path::Path>,
) -> Result<(Domain, StreamFile), Error> {
    Ok(parse_pddlstream(
        &read_source(domain.as_ref())?,
        &read_source(streams.as_ref())?,
    )?)
}

/// The source of `path` ([`Source::from_file`]), its failure an [`Error::Io`].
fn read_source(path: &std::path::Path) -> Result<Source, Error> {
    Source::from_file(path).map_err(|reason| Error::Io {
        path: path.display().to_string(),
        reason,
    })
}
