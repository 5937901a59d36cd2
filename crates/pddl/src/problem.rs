//! Parsing of `(define (problem ...))` against a parsed domain.

use crate::ast::*;
use crate::error::Result;
use crate::parse::{describe, Ctx, Vocabulary};
use crate::sexpr::{self, SExpr};
use crate::source::Source;

/// Parses and checks a problem file's text against `domain`.
pub fn parse_problem(src: &Source, domain: &Domain) -> Result<Problem> {
    let root = sexpr::read_one(src)?;
    let mut ctx = Ctx::new(src, Vocabulary::of_domain(domain));
    let (name, sections) = ctx.define(&root, "problem")?;
    let mut problem = Problem {
        name,
        goal: Formula::True,
        ..Problem::default()
    };
    let mut goal = None;
    let mut init = None;
    // Objects first: init and goal refer to them.
    for s in sections {
        let list = ctx.list(s, "a problem section such as `(:init ...)`")?;
        match list.first().and_then(SExpr::as_atom) {
            Some(":domain") => {
                let name = list.get(1).map(|n| ctx.symbol(n, "a domain name")).transpose()?;
                if list.len() != 2 {
                    return ctx.err(s.span(), "expected `(:domain NAME)`");
                }
                let name = name.expect("checked");
                if name != domain.name {
                    return ctx.err(
                        list[1].span(),
                        format!("problem is for domain `{name}`, but the domain file defines `{}`", domain.name),
                    );
                }
                problem.domain = name.to_string();
            }
            Some(":requirements") => {}
            Some(":objects") => {
                let objs = ctx.typed_list(&list[1..], false)?;
                ctx.vocab.constants.extend(objs.iter().map(|o| o.name.clone()));
                problem.objects.extend(objs);
            }
            Some(":init") => init = Some(&list[1..]),
            Some(":goal") => {
                if list.len() != 2 {
                    return ctx.err(s.span(), "expected `(:goal condition)`");
                }
                goal = Some(&list[1]);
            }
            Some(":metric") => problem.metric = Some(metric(&ctx, s, list)?),
            _ => {
                return ctx.err(
                    list.first().map_or(s.span(), SExpr::span),
                    format!(
                        "expected a problem section (`:domain`, `:objects`, `:init`, `:goal`, `:metric`), found {}",
                        list.first().map_or("`()`".to_string(), describe)
                    ),
                )
            }
        }
    }
    if let Some(init) = init {
        problem.init = init
            .iter()
            .map(|f| init_fact(&ctx, f))
            .collect::<Result<_>>()?;
    }
    match goal {
        Some(g) => problem.goal = ctx.formula(g, &[])?,
        None => return ctx.err(root.span(), "expected a `(:goal ...)` section"),
    }
    Ok(problem)
}

fn init_fact(ctx: &Ctx, e: &SExpr) -> Result<InitFact> {
    let items = ctx.list(e, "an initial fact `(predicate ...)`")?;
    if items.first().is_some_and(|h| h.is_atom("=")) {
        if items.len() != 3 {
            return ctx.err(e.span(), "expected `(= (function ...) number)`");
        }
        let f = ctx.function_term(&items[1], &[], items[1].span())?;
        let text = ctx.atom(&items[2], "a number")?;
        return match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(InitFact::Function(f, v)),
            _ => ctx.err(
                items[2].span(),
                format!("expected a number, found `{text}`"),
            ),
        };
    }
    Ok(InitFact::Atom(ctx.atom_formula(e, &[])?))
}

fn metric(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<Metric> {
    let ok = list.len() == 3
        && list[1].is_atom("minimize")
        && list[2]
            .as_list()
            .is_some_and(|l| l.len() == 1 && l[0].is_atom("total-cost"));
    if !ok {
        return ctx.err(
            whole.span(),
            "expected `(:metric minimize (total-cost))`, the only supported metric",
        );
    }
    Ok(Metric::MinimizeTotalCost)
}
