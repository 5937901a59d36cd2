//! Parsing of `(define (domain ...))`.

use crate::ast::*;
use crate::dialect::{self, Dialect};
use crate::error::Result;
use crate::parse::{describe, Ctx, Vocabulary};
use crate::sexpr::{self, SExpr};
use crate::source::Source;

/// Requirements this front end implements.
pub const SUPPORTED_REQUIREMENTS: &[&str] = &[
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":derived-predicates",
    ":action-costs",
    ":constants",
];

/// Parses and checks a domain file's text (strict PDDL).
pub fn parse_domain(src: &Source) -> Result<Domain> {
    parse_domain_with(src, Dialect::Strict)
}

/// Parses and checks a domain file's text in `dialect`.
pub fn parse_domain_with(src: &Source, dialect: Dialect) -> Result<Domain> {
    let root = sexpr::read_one(src)?;
    let mut ctx = Ctx::new(src, Vocabulary::default());
    let (name, sections) = ctx.define(&root, "domain")?;
    let mut domain = Domain {
        name,
        ..Domain::default()
    };
    declarations(&mut ctx, sections, &mut domain, dialect)?;
    if dialect == Dialect::PddlStream {
        implicit_declarations(&mut ctx, sections, &mut domain);
    }
    for s in sections {
        let list = ctx.list(s, "a domain section such as `(:action ...)`")?;
        match list.first().and_then(SExpr::as_atom) {
            Some(":action") => domain.actions.push(action(&ctx, s, list)?),
            Some(":derived") => domain.axioms.push(derived(&ctx, s, list)?),
            _ => {}
        }
    }
    Ok(domain)
}

/// First pass: requirements, types, constants, predicates and functions, so that
/// actions may be written before the declarations they use.
fn declarations(
    ctx: &mut Ctx,
    sections: &[SExpr],
    domain: &mut Domain,
    dialect: Dialect,
) -> Result<()> {
    fn keyed<'s>(sections: &'s [SExpr], key: &'s str) -> impl Iterator<Item = &'s SExpr> {
        sections.iter().filter(move |s| {
            s.as_list()
                .and_then(|l| l.first())
                .is_some_and(|h| h.is_atom(key))
        })
    }
    for s in sections {
        let list = ctx.list(s, "a domain section such as `(:action ...)`")?;
        let head = list.first().map(|h| (h.as_atom(), h.span()));
        match head {
            Some((
                Some(
                    ":requirements" | ":types" | ":constants" | ":predicates" | ":functions"
                    | ":action" | ":derived",
                ),
                _,
            )) => {}
            Some((Some(":durative-action"), span)) => {
                return ctx.err(
                    span,
                    "durative actions (temporal planning) are not supported: cocotamp plans with instantaneous `:action`s",
                )
            }
            Some((_, span)) => {
                return ctx.err(
                    span,
                    format!(
                        "expected a domain section (`:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action`, `:derived`), found {}",
                        describe(&list[0])
                    ),
                )
            }
            None => return ctx.err(s.span(), "expected a domain section, found `()`"),
        }
    }
    for s in keyed(sections, ":requirements") {
        for r in &s.as_list().expect("list")[1..] {
            let name = ctx.atom(r, "a requirement such as `:strips`")?;
            if !SUPPORTED_REQUIREMENTS.contains(&name) {
                return ctx.err(r.span(), format!("unsupported requirement `{name}`"));
            }
            domain.requirements.push(name.to_string());
        }
    }
    ctx.vocab.types.insert("object".into());
    for s in keyed(sections, ":types") {
        declare_types(ctx, &s.as_list().expect("list")[1..], domain)?;
    }
    for s in keyed(sections, ":constants") {
        let consts = ctx.typed_list(&s.as_list().expect("list")[1..], false)?;
        ctx.vocab
            .constants
            .extend(consts.iter().map(|c| c.name.clone()));
        domain.constants.extend(consts);
    }
    for s in keyed(sections, ":predicates") {
        for p in &s.as_list().expect("list")[1..] {
            let sig = signature(ctx, p, "a predicate declaration `(name ?x ...)`")?;
            let before = ctx
                .vocab
                .predicates
                .insert(sig.name.clone(), sig.params.len());
            // PDDLStream's reader keeps a repeated declaration of the same arity.
            if dialect == Dialect::PddlStream && before == Some(sig.params.len()) {
                continue;
            }
            if before.is_some() {
                return ctx.err(
                    p.span(),
                    format!("predicate `{}` is declared twice", sig.name),
                );
            }
            domain.predicates.push(sig);
        }
    }
    for s in keyed(sections, ":functions") {
        functions(ctx, &s.as_list().expect("list")[1..], domain)?;
    }
    Ok(())
}

/// PDDLStream's implicit declarations: `total-cost`, and the predicates the actions
/// and axioms use without declaring them.
fn implicit_declarations(ctx: &mut Ctx, sections: &[SExpr], domain: &mut Domain) {
    if dialect::implicit_total_cost(domain, sections) {
        ctx.vocab.functions.insert("total-cost".into(), 0);
    }
    let mut used = Vec::new();
    for s in sections {
        let head = s.as_list().and_then(|l| l.first()).and_then(SExpr::as_atom);
        if matches!(head, Some(":action" | ":derived")) {
            let known = |p: &str| ctx.vocab.predicates.contains_key(p);
            dialect::used_predicates(s, &known, &mut used);
        }
    }
    for (name, arity) in used {
        ctx.vocab.predicates.insert(name.clone(), arity);
        dialect::declare(domain, &name, arity);
    }
}

fn declare_types(ctx: &mut Ctx, items: &[SExpr], domain: &mut Domain) -> Result<()> {
    // Declare every name first so that parents may be declared later in the list.
    for e in items {
        if let Some(a) = e.as_atom() {
            if a != "-" {
                ctx.vocab.types.insert(a.to_string());
            }
        } else if let Some(l) = e.as_list() {
            for t in l.iter().skip(1) {
                ctx.vocab
                    .types
                    .insert(ctx.symbol(t, "a type name")?.to_string());
            }
        }
    }
    for t in ctx.typed_list(items, false)? {
        if t.name == "object" {
            continue;
        }
        domain.types.push(TypeDecl {
            name: t.name,
            parents: t.types,
        });
    }
    Ok(())
}

fn signature(ctx: &Ctx, e: &SExpr, what: &str) -> Result<Signature> {
    let items = ctx.list(e, what)?;
    let Some(h) = items.first() else {
        return ctx.err(e.span(), format!("expected {what}, found `()`"));
    };
    Ok(Signature {
        name: ctx.symbol(h, "a name")?.to_string(),
        params: ctx.typed_list(&items[1..], true)?,
    })
}

fn functions(ctx: &mut Ctx, items: &[SExpr], domain: &mut Domain) -> Result<()> {
    let mut i = 0;
    while i < items.len() {
        if items[i].is_atom("-") {
            match items.get(i + 1) {
                Some(t) if t.is_atom("number") => {
                    i += 2;
                    continue;
                }
                Some(t) => {
                    return ctx.err(
                        t.span(),
                        "expected `number`: only numeric functions are supported",
                    )
                }
                None => return ctx.err(items[i].span(), "expected `number` after `-`"),
            }
        }
        let sig = signature(ctx, &items[i], "a function declaration `(name ?x ...)`")?;
        ctx.vocab
            .functions
            .insert(sig.name.clone(), sig.params.len());
        domain.functions.push(sig);
        i += 1;
    }
    Ok(())
}

fn action(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<Action> {
    let Some(name_e) = list.get(1) else {
        return ctx.err(whole.span(), "expected an action name after `:action`");
    };
    let name = ctx.symbol(name_e, "an action name")?.to_string();
    let mut params = Vec::new();
    let mut precondition = Formula::True;
    let mut effect = Effect::And(vec![]);
    let mut rest = list[2..].iter();
    while let Some(key) = rest.next() {
        let k = ctx.atom(key, "`:parameters`, `:precondition` or `:effect`")?;
        let Some(value) = rest.next() else {
            return ctx.err(key.span(), format!("expected a value after `{k}`"));
        };
        let scope: Vec<String> = params.iter().map(|p: &Typed| p.name.clone()).collect();
        match k {
            ":parameters" => params = ctx.typed_list(ctx.list(value, "a parameter list")?, true)?,
            ":precondition" => precondition = ctx.formula(value, &scope)?,
            ":effect" => effect = ctx.effect(value, &scope)?,
            _ => {
                return ctx.err(
                    key.span(),
                    format!("expected `:parameters`, `:precondition` or `:effect`, found `{k}`"),
                )
            }
        }
    }
    Ok(Action {
        name,
        params,
        precondition,
        effect,
        span: name_e.span(),
    })
}

fn derived(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<Axiom> {
    if list.len() != 3 {
        return ctx.err(
            whole.span(),
            "expected `(:derived (predicate ?x ...) condition)`",
        );
    }
    let head = signature(ctx, &list[1], "a derived predicate `(name ?x ...)`")?;
    match ctx.vocab.predicates.get(&head.name) {
        None => {
            return ctx.err(
                list[1].span(),
                format!(
                    "derived predicate `{}` is not declared in `:predicates`",
                    head.name
                ),
            )
        }
        Some(&n) if n != head.params.len() => {
            return ctx.err(
                list[1].span(),
                format!(
                    "predicate `{}` takes {n} argument(s), found {}",
                    head.name,
                    head.params.len()
                ),
            )
        }
        _ => {}
    }
    let scope: Vec<String> = head.params.iter().map(|p| p.name.clone()).collect();
    let body = ctx.formula(&list[2], &scope)?;
    Ok(Axiom { head, body })
}
