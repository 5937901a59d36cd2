//! Shared parsing machinery: a context that knows the source and the declared
//! vocabulary, and parsers for typed lists, atoms, formulas, effects and numbers.
//! Semantic checks (declared predicates, arities, variables in scope, known types and
//! constants) happen here, so every error points at the text that caused it.

use crate::ast::*;
use crate::error::{ParseError, Result};
use crate::sexpr::SExpr;
use crate::source::{Source, Span};
use std::collections::{HashMap, HashSet};

/// ``(did you mean `NAME`?)`` for the declared name nearest to `s`, or nothing.
fn suggestion<'a>(s: &str, names: impl IntoIterator<Item = &'a String>) -> String {
    let mut names: Vec<&str> = names.into_iter().map(String::as_str).collect();
    names.sort_unstable();
    crate::spelling::closest(s, &names)
        .map_or_else(String::new, |n| format!(" (did you mean `{n}`?)"))
}

/// The vocabulary that names in formulas are checked against.
#[derive(Default, Debug, Clone)]
pub(crate) struct Vocabulary {
    pub types: HashSet<String>,
    pub predicates: HashMap<String, usize>,
    pub functions: HashMap<String, usize>,
    pub constants: HashSet<String>,
}

impl Vocabulary {
    pub fn of_domain(domain: &Domain) -> Self {
        let mut v = Vocabulary::default();
        v.types.insert("object".into());
        v.types.extend(domain.types.iter().map(|t| t.name.clone()));
        for p in &domain.predicates {
            v.predicates.insert(p.name.clone(), p.params.len());
        }
        for f in &domain.functions {
            v.functions.insert(f.name.clone(), f.params.len());
        }
        v.constants
            .extend(domain.constants.iter().map(|c| c.name.clone()));
        v
    }
}

/// A parsing context over one source.
pub(crate) struct Ctx<'a> {
    pub src: &'a Source,
    pub vocab: Vocabulary,
}

/// Describes a node for "expected X, found Y" messages.
pub(crate) fn describe(e: &SExpr) -> String {
    match e {
        SExpr::Atom(a, _) => format!("`{a}`"),
        SExpr::List(items, _) => match items.first().and_then(SExpr::as_atom) {
            Some(head) => format!("a list starting with `{head}`"),
            None => "a list".to_string(),
        },
    }
}

impl<'a> Ctx<'a> {
    pub fn new(src: &'a Source, vocab: Vocabulary) -> Self {
        Ctx { src, vocab }
    }

    pub fn err<T>(&self, span: Span, msg: impl Into<String>) -> Result<T> {
        Err(ParseError::new(self.src, span, msg))
    }

    pub fn list<'e>(&self, e: &'e SExpr, what: &str) -> Result<&'e [SExpr]> {
        match e.as_list() {
            Some(items) => Ok(items),
            None => self.err(e.span(), format!("expected {what}, found {}", describe(e))),
        }
    }

    pub fn atom<'e>(&self, e: &'e SExpr, what: &str) -> Result<&'e str> {
        match e.as_atom() {
            Some(a) => Ok(a),
            None => self.err(e.span(), format!("expected {what}, found {}", describe(e))),
        }
    }

    /// A name that is not a variable, keyword or number.
    pub fn symbol<'e>(&self, e: &'e SExpr, what: &str) -> Result<&'e str> {
        let a = self.atom(e, what)?;
        if a.starts_with('?') || a.starts_with(':') || a == "-" {
            return self.err(e.span(), format!("expected {what}, found `{a}`"));
        }
        Ok(a)
    }

    /// A `(keyword ...)` list's items after the keyword, checking the keyword.
    pub fn section<'e>(&self, e: &'e SExpr, keyword: &str) -> Result<&'e [SExpr]> {
        let items = self.list(e, &format!("`({keyword} ...)`"))?;
        match items.first() {
            Some(h) if h.is_atom(keyword) => Ok(&items[1..]),
            Some(h) => self.err(
                h.span(),
                format!("expected `{keyword}`, found {}", describe(h)),
            ),
            None => self.err(e.span(), format!("expected `({keyword} ...)`, found `()`")),
        }
    }

    /// `(define (KIND NAME) sections...)`: the name and the sections.
    pub fn define<'e>(&self, root: &'e SExpr, kind: &str) -> Result<(String, &'e [SExpr])> {
        let items = self.section(root, "define")?;
        let Some(first) = items.first() else {
            return self.err(
                root.span(),
                format!("expected `({kind} NAME)` after `define`"),
            );
        };
        if let Some(found) = first.as_list().and_then(|l| l.first()) {
            if let Some(hint) = wrong_file_hint(kind, found) {
                return self.err(found.span(), hint);
            }
        }
        let header = self.section(first, kind)?;
        if header.len() != 1 {
            return self.err(first.span(), format!("expected `({kind} NAME)`"));
        }
        let name = self
            .symbol(&header[0], &format!("a {kind} name"))?
            .to_string();
        Ok((name, &items[1..]))
    }

    /// `a b - t c - (either t1 t2) d`; `vars` says whether names must be `?variables`.
    pub fn typed_list(&self, items: &[SExpr], vars: bool) -> Result<Vec<Typed>> {
        let mut out = Vec::new();
        let mut pending: Vec<(String, Span)> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let e = &items[i];
            if e.is_atom("-") {
                let Some(ty) = items.get(i + 1) else {
                    return self.err(e.span(), "expected a type after `-`");
                };
                if pending.is_empty() {
                    return self.err(e.span(), "expected a name before `-`");
                }
                let types = self.type_ref(ty)?;
                out.extend(pending.drain(..).map(|(name, span)| Typed {
                    name,
                    types: types.clone(),
                    span,
                }));
                i += 2;
                continue;
            }
            let what = if vars { "a variable `?name`" } else { "a name" };
            let name = self.atom(e, what)?;
            if vars != name.starts_with('?') || name.starts_with(':') || name.len() < 2 && vars {
                return self.err(e.span(), format!("expected {what}, found `{name}`"));
            }
            pending.push((name.to_string(), e.span()));
            i += 1;
        }
        out.extend(pending.into_iter().map(|(name, span)| Typed {
            name,
            types: vec!["object".into()],
            span,
        }));
        Ok(out)
    }

    /// A type name or `(either t1 ... tn)`, checked against the declared types.
    fn type_ref(&self, e: &SExpr) -> Result<Vec<String>> {
        let names: Vec<&SExpr> = match e {
            SExpr::Atom(..) => vec![e],
            SExpr::List(items, span) => {
                if !items.first().is_some_and(|h| h.is_atom("either")) || items.len() < 2 {
                    return self.err(*span, "expected a type name or `(either type ...)`");
                }
                items[1..].iter().collect()
            }
        };
        names
            .into_iter()
            .map(|n| {
                let t = self.symbol(n, "a type name")?;
                if !self.vocab.types.contains(t) {
                    return self.err(
                        n.span(),
                        format!(
                            "unknown type `{t}`{}: declare it in `:types`",
                            suggestion(t, &self.vocab.types)
                        ),
                    );
                }
                Ok(t.to_string())
            })
            .collect()
    }

    pub fn term(&self, e: &SExpr, scope: &[String]) -> Result<Term> {
        let a = self.atom(e, "a variable or constant")?;
        if a.starts_with('?') {
            if !scope.iter().any(|v| v == a) {
                return self.err(e.span(), format!("variable `{a}` is not bound here"));
            }
            Ok(Term::Var(a.to_string()))
        } else {
            if !self.vocab.constants.contains(a) {
                let hint = suggestion(a, &self.vocab.constants);
                return self.err(e.span(), format!("unknown constant or object `{a}`{hint}"));
            }
            Ok(Term::Const(a.to_string()))
        }
    }

    /// `(pred t1 ... tn)` with a declared predicate of matching arity.
    pub fn atom_formula(&self, e: &SExpr, scope: &[String]) -> Result<Atom> {
        let items = self.list(e, "an atom `(predicate ...)`")?;
        let Some(head) = items.first() else {
            return self.err(e.span(), "expected an atom `(predicate ...)`, found `()`");
        };
        let pred = self.symbol(head, "a predicate name")?;
        let Some(&arity) = self.vocab.predicates.get(pred) else {
            return self.err(
                head.span(),
                format!(
                    "unknown predicate `{pred}`{}: declare it in `:predicates`",
                    suggestion(pred, self.vocab.predicates.keys())
                ),
            );
        };
        if arity != items.len() - 1 {
            return self.err(
                e.span(),
                format!(
                    "predicate `{pred}` takes {arity} argument(s), found {}",
                    items.len() - 1
                ),
            );
        }
        let args = items[1..]
            .iter()
            .map(|t| self.term(t, scope))
            .collect::<Result<_>>()?;
        Ok(Atom {
            predicate: pred.to_string(),
            args,
            span: e.span(),
        })
    }

    fn quantified(
        &self,
        items: &[SExpr],
        span: Span,
        scope: &[String],
    ) -> Result<(Vec<Typed>, Vec<String>)> {
        if items.len() != 3 {
            return self.err(
                span,
                format!(
                    "expected `({} (?vars) body)`",
                    items[0].as_atom().unwrap_or("")
                ),
            );
        }
        let vars = self.typed_list(self.list(&items[1], "a variable list")?, true)?;
        let mut inner = scope.to_vec();
        inner.extend(vars.iter().map(|v| v.name.clone()));
        Ok((vars, inner))
    }

    pub fn formula(&self, e: &SExpr, scope: &[String]) -> Result<Formula> {
        let items = self.list(e, "a condition in parentheses")?;
        let Some(head) = items.first().and_then(SExpr::as_atom) else {
            return match items.first() {
                None => Ok(Formula::True),
                Some(h) => self.err(
                    h.span(),
                    format!("expected a connective or predicate, found {}", describe(h)),
                ),
            };
        };
        let span = e.span();
        let sub = |xs: &[SExpr]| {
            xs.iter()
                .map(|x| self.formula(x, scope))
                .collect::<Result<Vec<_>>>()
        };
        match head {
            "and" => Ok(Formula::And(sub(&items[1..])?)),
            "or" => Ok(Formula::Or(sub(&items[1..])?)),
            "not" => {
                if items.len() != 2 {
                    return self.err(
                        span,
                        "expected `(not condition)` with exactly one condition",
                    );
                }
                Ok(Formula::Not(Box::new(self.formula(&items[1], scope)?)))
            }
            "imply" => {
                if items.len() != 3 {
                    return self.err(span, "expected `(imply condition condition)`");
                }
                let mut parts = sub(&items[1..])?;
                let b = parts.pop().expect("two parts");
                let a = parts.pop().expect("two parts");
                Ok(Formula::Imply(Box::new(a), Box::new(b)))
            }
            "exists" | "forall" => {
                let (vars, inner) = self.quantified(items, span, scope)?;
                let body = Box::new(self.formula(&items[2], &inner)?);
                Ok(if head == "exists" {
                    Formula::Exists(vars, body)
                } else {
                    Formula::Forall(vars, body)
                })
            }
            "=" => {
                if items.len() != 3 {
                    return self.err(span, "expected `(= term term)`");
                }
                if items[1].as_list().is_some() || items[2].as_list().is_some() {
                    return self.err(
                        span,
                        "numeric comparisons are not supported (only :action-costs)",
                    );
                }
                Ok(Formula::Equals(
                    self.term(&items[1], scope)?,
                    self.term(&items[2], scope)?,
                    span,
                ))
            }
            "<" | ">" | "<=" | ">=" => self.err(
                span,
                "numeric comparisons are not supported (only :action-costs)",
            ),
            _ => Ok(Formula::Atom(self.atom_formula(e, scope)?)),
        }
    }

    pub fn effect(&self, e: &SExpr, scope: &[String]) -> Result<Effect> {
        let items = self.list(e, "an effect in parentheses")?;
        let Some(head) = items.first().and_then(SExpr::as_atom) else {
            return match items.first() {
                None => Ok(Effect::And(vec![])),
                Some(h) => self.err(
                    h.span(),
                    format!("expected an effect, found {}", describe(h)),
                ),
            };
        };
        let span = e.span();
        match head {
            "and" => Ok(Effect::And(
                items[1..]
                    .iter()
                    .map(|x| self.effect(x, scope))
                    .collect::<Result<_>>()?,
            )),
            "forall" => {
                let (vars, inner) = self.quantified(items, span, scope)?;
                Ok(Effect::Forall(
                    vars,
                    Box::new(self.effect(&items[2], &inner)?),
                ))
            }
            "when" => {
                if items.len() != 3 {
                    return self.err(span, "expected `(when condition effect)`");
                }
                let cond = self.formula(&items[1], scope)?;
                Ok(Effect::When(cond, Box::new(self.effect(&items[2], scope)?)))
            }
            "not" => {
                if items.len() != 2 {
                    return self.err(span, "expected `(not atom)`");
                }
                Ok(Effect::Delete(self.atom_formula(&items[1], scope)?))
            }
            "increase" => self.increase(items, span, scope),
            "decrease" | "assign" | "scale-up" | "scale-down" => self.err(
                items[0].span(),
                format!(
                    "numeric effect `{head}` is not supported (only `(increase (total-cost) ...)`)"
                ),
            ),
            _ => Ok(Effect::Add(self.atom_formula(e, scope)?)),
        }
    }

    fn increase(&self, items: &[SExpr], span: Span, scope: &[String]) -> Result<Effect> {
        if items.len() != 3 {
            return self.err(span, "expected `(increase (total-cost) value)`");
        }
        let target = self.list(&items[1], "`(total-cost)`")?;
        if target.len() != 1 || !target[0].is_atom("total-cost") {
            return self.err(
                items[1].span(),
                "only `(total-cost)` can be increased (:action-costs)",
            );
        }
        if !self.vocab.functions.contains_key("total-cost") {
            return self.err(
                items[1].span(),
                "`total-cost` is not declared in `:functions`",
            );
        }
        Ok(Effect::IncreaseCost(self.num_expr(&items[2], scope)?))
    }

    pub fn num_expr(&self, e: &SExpr, scope: &[String]) -> Result<NumExpr> {
        match e {
            SExpr::Atom(a, span) => match a.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(NumExpr::Number(v)),
                _ => self.err(
                    *span,
                    format!("expected a number or a function term, found `{a}`"),
                ),
            },
            SExpr::List(items, span) => {
                let head = items.first().and_then(SExpr::as_atom);
                match head {
                    Some(op @ ("+" | "-" | "*" | "/")) if items.len() == 3 => Ok(NumExpr::Binary(
                        op.chars().next().expect("op"),
                        Box::new(self.num_expr(&items[1], scope)?),
                        Box::new(self.num_expr(&items[2], scope)?),
                    )),
                    _ => Ok(NumExpr::Function(self.function_term(e, scope, *span)?)),
                }
            }
        }
    }

    pub fn function_term(&self, e: &SExpr, scope: &[String], span: Span) -> Result<FunctionTerm> {
        let items = self.list(e, "a function term")?;
        let Some(h) = items.first() else {
            return self.err(span, "expected a function term, found `()`");
        };
        let name = self.symbol(h, "a function name")?;
        let Some(&arity) = self.vocab.functions.get(name) else {
            return self.err(
                h.span(),
                format!(
                    "unknown function `{name}`{}: declare it in `:functions`",
                    suggestion(name, self.vocab.functions.keys())
                ),
            );
        };
        if arity != items.len() - 1 {
            return self.err(
                span,
                format!(
                    "function `{name}` takes {arity} argument(s), found {}",
                    items.len() - 1
                ),
            );
        }
        let args = items[1..]
            .iter()
            .map(|t| self.term(t, scope))
            .collect::<Result<_>>()?;
        Ok(FunctionTerm {
            name: name.to_string(),
            args,
            span,
        })
    }
}

/// What to say when a file of another kind stands where a `kind` file was expected
/// (files given in the wrong order, or a stream file given as a problem).
fn wrong_file_hint(kind: &str, found: &SExpr) -> Option<String> {
    let other = ["domain", "problem", "stream"]
        .into_iter()
        .find(|k| *k != kind && found.is_atom(k))?;
    Some(match (kind, other) {
        ("problem", "stream") => "expected `problem`, found `stream`: this is a PDDLStream stream file. \
            `cocotamp plan` takes a domain and a problem; a stream problem also needs its \
            streams' code: write it in Python (`cocotamp.pddlstream`, README \"Python: PDDLStream scripts\") \
            or Rust (the `streams` crate), or run a built-in one with `cocotamp example`"
            .to_string(),
        _ => format!(
            "expected `{kind}`, found `{other}`: this is a {other} file (are the files in the right order?)"
        ),
    })
}
