//! Parsing of PDDLStream stream files, `(define (stream NAME) ...)`, checked against a
//! domain: `:stream` (inputs, domain, fluents, outputs, certified), `:function`,
//! `:predicate`, `:rule` and `:optimizer` (each of its components a stream, as
//! PDDLStream reads them). The rules PDDLStream applies are errors here, each at its
//! place: inputs and outputs are distinct `?`-variables, every domain parameter is an
//! input, every certified parameter is an input or an output, constants are domain
//! constants, and every predicate and function is declared with the arity used. The
//! abbreviated keywords of the CoCo-TAMP appendix (`:inp`, `:dom`, `:out`, `:cert`)
//! are accepted too.

use crate::ast::*;
use crate::error::Result;
use crate::parse::{describe, Ctx, Vocabulary};
use crate::sexpr::{self, SExpr};
use crate::source::{Source, Span};

/// A conditional sampler: given inputs satisfying `domain`, it produces outputs that
/// satisfy `certified`. No outputs makes it a test.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamDecl {
    /// Stream name.
    pub name: String,
    /// Input variables.
    pub inputs: Vec<String>,
    /// Conjunction the inputs must satisfy.
    pub domain: Vec<Atom>,
    /// Predicates whose current facts the sampler also receives.
    pub fluents: Vec<String>,
    /// Output variables.
    pub outputs: Vec<String>,
    /// Facts the stream certifies for its inputs and outputs.
    pub certified: Vec<Atom>,
    /// Where the stream's name was written.
    pub span: Span,
    /// The optimizer this stream is a component of (a `:variables` or `:constraint`
    /// block of `(:optimizer NAME ...)`): its procedure is NAME's, called with the
    /// outputs' names and the certified facts, as PDDLStream does.
    pub optimizer: Option<String>,
}

impl StreamDecl {
    /// Whether the stream is a test (no outputs).
    pub fn is_test(&self) -> bool {
        self.outputs.is_empty()
    }
}

/// A cost function `(:function (Name ?x ?y) (and domain))`.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionDecl {
    /// Function name (declared in the domain's `:functions`).
    pub name: String,
    /// Parameters.
    pub params: Vec<String>,
    /// Conjunction under which the function is defined.
    pub domain: Vec<Atom>,
    /// Where it was written.
    pub span: Span,
}

/// An external predicate `(:predicate (Name ?x) (and domain))`: a test that may be used
/// negated, optimistically false.
#[derive(Clone, Debug, PartialEq)]
pub struct PredicateDecl {
    /// Predicate name (declared in the domain's `:predicates`).
    pub name: String,
    /// Parameters.
    pub params: Vec<String>,
    /// Conjunction under which it is evaluated.
    pub domain: Vec<Atom>,
    /// Where it was written.
    pub span: Span,
}

/// A parsed stream file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StreamFile {
    /// The file's name.
    pub name: String,
    /// Streams and tests.
    pub streams: Vec<StreamDecl>,
    /// Cost functions.
    pub functions: Vec<FunctionDecl>,
    /// External predicates.
    pub predicates: Vec<PredicateDecl>,
    /// Inference rules: tests that always hold.
    pub rules: Vec<StreamDecl>,
}

/// Parses a stream file in PDDLStream's dialect: predicates it names that `domain`
/// does not are declared in `domain` first (with the arity of their first use).
pub fn parse_streams_lenient(src: &Source, domain: &mut Domain) -> Result<StreamFile> {
    let root = sexpr::read_one(src)?;
    let mut used = Vec::new();
    {
        let known = |p: &str| domain.predicate(p).is_some();
        if let Some(items) = root.as_list() {
            for section in items.iter().skip(2) {
                let Some(parts) = section.as_list() else {
                    continue;
                };
                // A function declaration's head names a function, not a predicate.
                if parts.first().is_some_and(|h| h.is_atom(":function")) {
                    continue;
                }
                crate::dialect::used_predicates(section, &known, &mut used);
            }
        }
    }
    for (name, arity) in used {
        crate::dialect::declare(domain, &name, arity);
    }
    parse_streams(src, domain)
}

/// Parses and checks a stream file against `domain`.
pub fn parse_streams(src: &Source, domain: &Domain) -> Result<StreamFile> {
    let root = sexpr::read_one(src)?;
    let ctx = Ctx::new(src, Vocabulary::of_domain(domain));
    let (name, sections) = ctx.define(&root, "stream")?;
    let mut file = StreamFile {
        name,
        ..Default::default()
    };
    let mut names: Vec<(String, Span)> = Vec::new();
    for e in sections {
        let list = ctx.list(
            e,
            "`(:stream ...)`, `(:function ...)`, `(:predicate ...)`, `(:rule ...)` or `(:optimizer ...)`",
        )?;
        let head = list.first().map(|h| (h.as_atom(), h.span()));
        match head {
            Some((Some(":stream"), _)) => {
                let s = stream(&ctx, e, list, false)?;
                unique(&ctx, &mut names, &s.name, s.span)?;
                file.streams.push(s);
            }
            Some((Some(":rule"), _)) => file.rules.push(stream(&ctx, e, list, true)?),
            Some((Some(":function"), _)) => file.functions.push(function(&ctx, e, list)?),
            Some((Some(":predicate"), _)) => file.predicates.push(predicate(&ctx, e, list)?),
            Some((Some(":optimizer"), _)) => {
                for s in crate::optimizer::optimizer(&ctx, e, list)? {
                    unique(&ctx, &mut names, &s.name, s.span)?;
                    file.streams.push(s);
                }
            }
            Some((_, span)) => {
                return ctx.err(
                    span,
                    format!(
                        "expected `:stream`, `:function`, `:predicate`, `:rule` or `:optimizer`, found {}",
                        describe(&list[0])
                    ),
                )
            }
            None => return ctx.err(e.span(), "expected a stream declaration, found `()`"),
        }
    }
    Ok(file)
}

fn unique(ctx: &Ctx, names: &mut Vec<(String, Span)>, name: &str, span: Span) -> Result<()> {
    if names.iter().any(|(n, _)| n == name) {
        return ctx.err(span, format!("stream `{name}` is declared twice"));
    }
    names.push((name.to_string(), span));
    Ok(())
}

pub(crate) fn variables(ctx: &Ctx, e: &SExpr, what: &str, taken: &[String]) -> Result<Vec<String>> {
    let items = ctx.list(e, &format!("a list of {what} `(?a ?b)`"))?;
    let mut out: Vec<String> = Vec::new();
    for v in items {
        let name = ctx.atom(v, "a variable `?name`")?;
        if !name.starts_with('?') || name.len() < 2 {
            return ctx.err(
                v.span(),
                format!("expected a variable `?name` among the {what}, found `{name}`"),
            );
        }
        if out.iter().chain(taken).any(|x| x == name) {
            return ctx.err(
                v.span(),
                format!("variable `{name}` appears twice among the inputs and outputs"),
            );
        }
        out.push(name.to_string());
    }
    Ok(out)
}

/// A conjunction of atoms over `scope` (`(and a b)`, a single atom, or `()`).
pub(crate) fn conjunction(ctx: &Ctx, e: &SExpr, scope: &[String], what: &str) -> Result<Vec<Atom>> {
    let items = ctx.list(e, &format!("the {what}: a conjunction of atoms"))?;
    let atoms: &[SExpr] = match items.first() {
        None => &[],
        Some(h) if h.is_atom("and") => &items[1..],
        Some(h)
            if h.is_atom("or")
                || h.is_atom("not")
                || h.is_atom("forall")
                || h.is_atom("exists") =>
        {
            return ctx.err(
                h.span(),
                format!(
                    "the {what} must be a conjunction of atoms, found `{}`",
                    h.as_atom().unwrap_or("")
                ),
            )
        }
        Some(_) => std::slice::from_ref(e),
    };
    atoms.iter().map(|a| ctx.atom_formula(a, scope)).collect()
}

fn keyed<'e>(ctx: &Ctx, list: &'e [SExpr]) -> Result<Vec<(&'e str, Span, &'e SExpr)>> {
    let canonical = |key: &str| match key {
        ":inputs" | ":inp" => Some(":inputs"),
        ":domain" | ":dom" => Some(":domain"),
        ":outputs" | ":out" => Some(":outputs"),
        ":certified" | ":cert" => Some(":certified"),
        ":fluents" => Some(":fluents"),
        _ => None,
    };
    keyed_by(
        ctx,
        list,
        canonical,
        "`:inputs`, `:domain`, `:fluents`, `:outputs` or `:certified`",
    )
}

/// `list`'s `key value` pairs, each key as `canonical` names it (`expected` lists
/// the keys allowed), none twice.
pub(crate) fn keyed_by<'e>(
    ctx: &Ctx,
    list: &'e [SExpr],
    canonical: impl Fn(&str) -> Option<&'static str>,
    expected: &str,
) -> Result<Vec<(&'e str, Span, &'e SExpr)>> {
    let mut out = Vec::new();
    let mut rest = list.iter();
    while let Some(k) = rest.next() {
        let key = ctx.atom(k, "a keyword such as `:inputs`")?;
        let Some(v) = rest.next() else {
            return ctx.err(k.span(), format!("expected a value after `{key}`"));
        };
        let Some(canonical) = canonical(key) else {
            return ctx.err(k.span(), format!("expected {expected}, found `{key}`"));
        };
        if out.iter().any(|(c, _, _)| *c == canonical) {
            return ctx.err(k.span(), format!("`{canonical}` is given twice"));
        }
        out.push((canonical, k.span(), v));
    }
    Ok(out)
}

/// A stream's name, where it is, and its keyed fields; a rule is named by its place.
fn stream_head<'a>(
    ctx: &Ctx,
    whole: &SExpr,
    list: &'a [SExpr],
    rule: bool,
) -> Result<(String, Span, &'a [SExpr])> {
    if rule {
        return Ok((
            format!("rule@{}", whole.span().start),
            whole.span(),
            &list[1..],
        ));
    }
    let Some(n) = list.get(1) else {
        return ctx.err(whole.span(), "expected a stream name after `:stream`");
    };
    Ok((
        ctx.symbol(n, "a stream name")?.to_string(),
        n.span(),
        &list[2..],
    ))
}

fn stream(ctx: &Ctx, whole: &SExpr, list: &[SExpr], rule: bool) -> Result<StreamDecl> {
    let (name, name_span, rest) = stream_head(ctx, whole, list, rule)?;
    let fields = keyed(ctx, rest)?;
    let get = |k: &str| {
        fields
            .iter()
            .find(|(c, _, _)| *c == k)
            .map(|(_, s, v)| (*s, *v))
    };
    let inputs = match get(":inputs") {
        Some((_, v)) => variables(ctx, v, "inputs", &[])?,
        None => Vec::new(),
    };
    let outputs = match get(":outputs") {
        Some((s, v)) if rule => {
            return ctx.err(
                s,
                format!("a `:rule` has no outputs, found {}", describe(v)),
            )
        }
        Some((_, v)) => variables(ctx, v, "outputs", &inputs)?,
        None => Vec::new(),
    };
    let domain = match get(":domain") {
        Some((_, v)) => conjunction(ctx, v, &inputs, "domain")
            .map_err(|e| domain_scope_error(ctx, e, &outputs))?,
        None => Vec::new(),
    };
    let mut scope = inputs.clone();
    scope.extend(outputs.iter().cloned());
    let certified = match get(":certified") {
        Some((_, v)) => conjunction(ctx, v, &scope, "certified facts")?,
        None => Vec::new(),
    };
    let fluents = match get(":fluents") {
        Some((_, v)) => fluent_names(ctx, v)?,
        None => Vec::new(),
    };
    if !rule && certified.is_empty() && outputs.is_empty() && domain.is_empty() {
        return ctx.err(name_span, format!("stream `{name}` certifies nothing"));
    }
    Ok(StreamDecl {
        name,
        inputs,
        domain,
        fluents,
        outputs,
        certified,
        span: name_span,
        optimizer: None,
    })
}

/// The predicate names of a stream's `:fluents`, each declared in the domain.
fn fluent_names(ctx: &Ctx, v: &SExpr) -> Result<Vec<String>> {
    ctx.list(v, "a list of predicate names")?
        .iter()
        .map(|p| {
            let name = ctx.symbol(p, "a predicate name")?;
            if !ctx.vocab.predicates.contains_key(name) {
                return ctx.err(
                    p.span(),
                    format!("unknown predicate `{name}` in `:fluents`"),
                );
            }
            Ok(name.to_string())
        })
        .collect()
}

/// An output used in the domain: say so, rather than "not bound".
fn domain_scope_error(ctx: &Ctx, e: crate::ParseError, outputs: &[String]) -> crate::ParseError {
    match outputs
        .iter()
        .find(|o| e.message.contains(&format!("`{o}` is not bound")))
    {
        Some(o) => crate::ParseError {
            message: format!(
                "domain parameter `{o}` is an output: every domain parameter must be an input"
            ),
            ..e
        },
        None => {
            let _ = ctx;
            e
        }
    }
}

fn head(ctx: &Ctx, e: &SExpr, what: &str) -> Result<(String, Vec<String>, Span)> {
    let items = ctx.list(e, &format!("`({what} ?x ...)`"))?;
    let Some(h) = items.first() else {
        return ctx.err(e.span(), format!("expected `({what} ?x ...)`, found `()`"));
    };
    let name = ctx.symbol(h, what)?.to_string();
    let params = items[1..]
        .iter()
        .map(|v| match v.as_atom() {
            Some(a) if a.starts_with('?') => Ok(a.to_string()),
            _ => ctx.err(
                v.span(),
                format!("expected a variable, found {}", describe(v)),
            ),
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((name, params, e.span()))
}

/// `(:function (Name ?x ...) domain)` or `(:predicate ...)`: a declared name of the
/// right arity with a conjunctive domain over its parameters.
fn external(
    ctx: &Ctx,
    whole: &SExpr,
    list: &[SExpr],
    function: bool,
) -> Result<(String, Vec<String>, Vec<Atom>, Span)> {
    let (kind, section) = if function {
        ("function", ":functions")
    } else {
        ("predicate", ":predicates")
    };
    if list.len() < 2 || list.len() > 3 {
        return ctx.err(
            whole.span(),
            format!("expected `(:{kind} (Name ?x ...) (and domain...))`"),
        );
    }
    let (name, params, span) = head(ctx, &list[1], &format!("a {kind} name"))?;
    let declared = if function {
        &ctx.vocab.functions
    } else {
        &ctx.vocab.predicates
    };
    match declared.get(&name) {
        None => {
            return ctx.err(
                span,
                format!("{kind} `{name}` is not declared in the domain's `{section}`"),
            )
        }
        Some(&n) if n != params.len() => {
            return ctx.err(
                span,
                format!(
                    "{kind} `{name}` takes {n} argument(s), found {}",
                    params.len()
                ),
            )
        }
        _ => {}
    }
    let domain = match list.get(2) {
        Some(d) => conjunction(ctx, d, &params, &format!("{kind}'s domain"))?,
        None => Vec::new(),
    };
    Ok((name, params, domain, span))
}

fn function(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<FunctionDecl> {
    let (name, params, domain, span) = external(ctx, whole, list, true)?;
    Ok(FunctionDecl {
        name,
        params,
        domain,
        span,
    })
}

fn predicate(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<PredicateDecl> {
    let (name, params, domain, span) = external(ctx, whole, list, false)?;
    Ok(PredicateDecl {
        name,
        params,
        domain,
        span,
    })
}
