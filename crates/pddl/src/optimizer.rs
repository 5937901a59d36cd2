//! PDDLStream's `(:optimizer NAME ...)` in stream files, read as PDDLStream reads it:
//! each `(:variables (?v …) :inputs (…) :domain … :graph …)` block is a stream named
//! `NAME-v…` whose outputs are the variables and whose certified facts are the graph,
//! and each `(:constraint (P ?a …) :necessary …)` is a test named `NAME-P` of the
//! constraint's parameters, certifying the constraint; `(:objective F)` is accepted
//! (PDDLStream uses it when it fuses components into one call). Every component is
//! marked with the optimizer's name, whose procedure serves them all.

use crate::ast::Atom;
use crate::error::Result;
use crate::parse::Ctx;
use crate::sexpr::SExpr;
use crate::stream::{conjunction, keyed_by, variables, StreamDecl};

/// The components of `(:optimizer NAME ...)` (`list` is its items).
pub(crate) fn optimizer(ctx: &Ctx, whole: &SExpr, list: &[SExpr]) -> Result<Vec<StreamDecl>> {
    let Some(n) = list.get(1) else {
        return ctx.err(
            whole.span(),
            "expected an optimizer name after `:optimizer`",
        );
    };
    let name = ctx.symbol(n, "an optimizer name")?;
    let mut components = Vec::new();
    for part in &list[2..] {
        let items = ctx.list(
            part,
            "`(:variables ...)`, `(:constraint ...)` or `(:objective ...)`",
        )?;
        match items.first().and_then(SExpr::as_atom) {
            Some(":variables") => components.push(variables_block(ctx, name, part, items)?),
            Some(":constraint") => components.push(constraint(ctx, name, part, items)?),
            Some(":objective") => {}
            _ => {
                return ctx.err(
                    part.span(),
                    "expected `(:variables ...)`, `(:constraint ...)` or `(:objective ...)` in an optimizer",
                )
            }
        }
    }
    Ok(components)
}

/// `(:variables (?v …) :inputs (…) :domain … :graph …)`.
fn variables_block(ctx: &Ctx, opt: &str, whole: &SExpr, items: &[SExpr]) -> Result<StreamDecl> {
    let Some(vars) = items.get(1) else {
        return ctx.err(
            whole.span(),
            "expected the variables `(?v ...)` after `:variables`",
        );
    };
    let canonical = |k: &str| match k {
        ":inputs" => Some(":inputs"),
        ":domain" => Some(":domain"),
        ":graph" => Some(":graph"),
        _ => None,
    };
    let fields = keyed_by(
        ctx,
        &items[2..],
        canonical,
        "`:inputs`, `:domain` or `:graph`",
    )?;
    let get = |k: &str| fields.iter().find(|(c, _, _)| *c == k).map(|(_, _, v)| *v);
    let inputs = match get(":inputs") {
        Some(v) => variables(ctx, v, "inputs", &[])?,
        None => Vec::new(),
    };
    let outputs = variables(ctx, vars, "variables", &inputs)?;
    let domain = match get(":domain") {
        Some(v) => conjunction(ctx, v, &inputs, "domain")?,
        None => Vec::new(),
    };
    let scope: Vec<String> = inputs.iter().chain(&outputs).cloned().collect();
    let certified = match get(":graph") {
        Some(v) => conjunction(ctx, v, &scope, "graph")?,
        None => Vec::new(),
    };
    let bare: Vec<&str> = outputs.iter().map(|v| v.trim_start_matches('?')).collect();
    Ok(component(
        opt,
        &bare.join("-"),
        vars,
        inputs,
        domain,
        outputs,
        certified,
    ))
}

/// `(:constraint (P ?a …) :necessary …)`.
fn constraint(ctx: &Ctx, opt: &str, whole: &SExpr, items: &[SExpr]) -> Result<StreamDecl> {
    let Some(c) = items.get(1) else {
        return ctx.err(
            whole.span(),
            "expected the constraint `(P ?a ...)` after `:constraint`",
        );
    };
    let terms = ctx.list(c, "the constraint, an atom `(P ?a ...)`")?;
    let mut inputs: Vec<String> = Vec::new();
    for t in terms.iter().skip(1) {
        let a = ctx.atom(t, "a variable")?;
        if a.starts_with('?') && !inputs.iter().any(|i| i == a) {
            inputs.push(a.to_string());
        }
    }
    let atom: Atom = ctx.atom_formula(c, &inputs)?;
    let canonical = |k: &str| (k == ":necessary").then_some(":necessary");
    let fields = keyed_by(ctx, &items[2..], canonical, "`:necessary`")?;
    let domain = match fields.first() {
        Some((_, _, v)) => conjunction(ctx, v, &inputs, "necessary facts")?,
        None => Vec::new(),
    };
    let name = atom.predicate.clone();
    Ok(component(
        opt,
        &name,
        c,
        inputs,
        domain,
        Vec::new(),
        vec![atom],
    ))
}

/// A component stream `OPT-SUFFIX`, named where `at` was written.
fn component(
    opt: &str,
    suffix: &str,
    at: &SExpr,
    inputs: Vec<String>,
    domain: Vec<Atom>,
    outputs: Vec<String>,
    certified: Vec<Atom>,
) -> StreamDecl {
    StreamDecl {
        name: format!("{opt}-{suffix}"),
        inputs,
        domain,
        fluents: Vec::new(),
        outputs,
        certified,
        span: at.span(),
        optimizer: Some(opt.to_string()),
    }
}
