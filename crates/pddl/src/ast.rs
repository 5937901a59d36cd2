//! The typed abstract syntax of PDDL domains and problems. Names are lowercased.
//! Spans are kept where a later stage may need to point at the text.

use crate::source::Span;

/// A variable (`?x`) or a constant / object name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Term {
    /// A variable, stored with its leading `?`.
    Var(String),
    /// A constant of the domain or an object of the problem.
    Const(String),
}

impl Term {
    /// The term's text (`?x` or `name`).
    pub fn name(&self) -> &str {
        match self {
            Term::Var(s) | Term::Const(s) => s,
        }
    }
}

/// A name with a type: `?x - block`, or `a - (either t1 t2)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Typed {
    /// The variable or object name.
    pub name: String,
    /// One type, or several for `either`; `object` when none was written.
    pub types: Vec<String>,
    /// Where the name was written.
    pub span: Span,
}

/// A type and its parent types (several only with `either`).
#[derive(Clone, Debug, PartialEq)]
pub struct TypeDecl {
    /// The type's name.
    pub name: String,
    /// Its declared supertypes; `object` when none was written.
    pub parents: Vec<String>,
}

/// A predicate or function signature.
#[derive(Clone, Debug, PartialEq)]
pub struct Signature {
    /// The predicate's or function's name.
    pub name: String,
    /// Its typed parameters.
    pub params: Vec<Typed>,
}

/// An atom `(pred t1 ... tn)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// Predicate name.
    pub predicate: String,
    /// Arguments.
    pub args: Vec<Term>,
    /// Where the atom was written.
    pub span: Span,
}

/// A first-order condition (preconditions, goals, axiom bodies, effect conditions).
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Formula {
    /// Always true (`(and)`).
    #[default]
    True,
    /// Conjunction.
    And(Vec<Formula>),
    /// Disjunction.
    Or(Vec<Formula>),
    /// Negation.
    Not(Box<Formula>),
    /// Implication `(imply a b)`.
    Imply(Box<Formula>, Box<Formula>),
    /// Existential quantification.
    Exists(Vec<Typed>, Box<Formula>),
    /// Universal quantification.
    Forall(Vec<Typed>, Box<Formula>),
    /// An atom.
    Atom(Atom),
    /// Equality of two terms.
    Equals(Term, Term, Span),
}

/// A numeric expression, as allowed by `:action-costs`.
#[derive(Clone, Debug, PartialEq)]
pub enum NumExpr {
    /// A constant.
    Number(f64),
    /// A function term such as `(road-length ?a ?b)`, valued in the problem's `:init`.
    Function(FunctionTerm),
    /// `(+ a b)`, `(- a b)`, `(* a b)`, `(/ a b)`.
    Binary(char, Box<NumExpr>, Box<NumExpr>),
}

/// A function applied to terms.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionTerm {
    /// Function name.
    pub name: String,
    /// Arguments.
    pub args: Vec<Term>,
    /// Where it was written.
    pub span: Span,
}

/// An action effect.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// Several effects at once.
    And(Vec<Effect>),
    /// `(forall (?x - t) e)`.
    Forall(Vec<Typed>, Box<Effect>),
    /// `(when condition e)`.
    When(Formula, Box<Effect>),
    /// An atom made true.
    Add(Atom),
    /// An atom made false.
    Delete(Atom),
    /// `(increase (total-cost) value)`.
    IncreaseCost(NumExpr),
}

/// An action schema.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// Action name.
    pub name: String,
    /// Typed parameters.
    pub params: Vec<Typed>,
    /// Precondition.
    pub precondition: Formula,
    /// Effect.
    pub effect: Effect,
    /// Where the action's name was written.
    pub span: Span,
}

/// A derived predicate rule `(:derived (p ?x) body)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Axiom {
    /// The derived predicate and its parameters.
    pub head: Signature,
    /// The condition under which the head holds.
    pub body: Formula,
}

/// A requirement flag such as `:strips` or `:adl`.
pub type Requirement = String;

/// A parsed and checked domain.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Domain {
    /// Domain name.
    pub name: String,
    /// Declared requirements, in the order written.
    pub requirements: Vec<Requirement>,
    /// Declared types (excluding the implicit root `object`).
    pub types: Vec<TypeDecl>,
    /// Domain constants.
    pub constants: Vec<Typed>,
    /// Predicates.
    pub predicates: Vec<Signature>,
    /// Numeric functions (`total-cost` included when declared).
    pub functions: Vec<Signature>,
    /// Actions.
    pub actions: Vec<Action>,
    /// Derived predicate rules.
    pub axioms: Vec<Axiom>,
}

impl Domain {
    /// The signature of a predicate.
    pub fn predicate(&self, name: &str) -> Option<&Signature> {
        self.predicates.iter().find(|p| p.name == name)
    }

    /// The signature of a function.
    pub fn function(&self, name: &str) -> Option<&Signature> {
        self.functions.iter().find(|p| p.name == name)
    }

    /// Whether the domain uses action costs (declares `total-cost`).
    pub fn has_action_costs(&self) -> bool {
        self.function("total-cost").is_some()
    }

    /// Drops every action's cost, so that each action costs 1 (PDDLStream's
    /// `unit_costs=True`): the `(increase (total-cost) …)` effects and the
    /// `total-cost` function go; other functions stay.
    pub fn strip_costs(&mut self) {
        fn strip(e: &mut Effect) {
            match e {
                Effect::And(es) => es.iter_mut().for_each(strip),
                Effect::Forall(_, e) | Effect::When(_, e) => strip(e),
                Effect::IncreaseCost(_) => *e = Effect::And(Vec::new()),
                Effect::Add(_) | Effect::Delete(_) => {}
            }
        }
        self.actions.iter_mut().for_each(|a| strip(&mut a.effect));
        self.functions.retain(|f| f.name != "total-cost");
    }

    /// The names of predicates defined by `:derived` rules.
    pub fn derived_predicates(&self) -> impl Iterator<Item = &str> {
        self.axioms.iter().map(|a| a.head.name.as_str())
    }
}

/// A ground fact of the problem's initial state.
#[derive(Clone, Debug, PartialEq)]
pub enum InitFact {
    /// A true atom (its arguments are constants).
    Atom(Atom),
    /// `(= (f a b) 3)`.
    Function(FunctionTerm, f64),
}

/// The optimisation metric.
#[derive(Clone, Debug, PartialEq)]
pub enum Metric {
    /// `(:metric minimize (total-cost))`.
    MinimizeTotalCost,
}

/// A parsed and checked problem.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Problem {
    /// Problem name.
    pub name: String,
    /// The name of the domain it was written for.
    pub domain: String,
    /// Objects (domain constants are not repeated here).
    pub objects: Vec<Typed>,
    /// Initial facts and function values.
    pub init: Vec<InitFact>,
    /// Goal condition.
    pub goal: Formula,
    /// Metric, if any.
    pub metric: Option<Metric>,
}
