"""Optimizers, as PDDLStream's `pddlstream.language.optimizer`.

A stream file's `(:optimizer NAME ...)` is read as PDDLStream reads it: each
`(:variables ...)` block becomes a stream named `NAME-<variables>` (its `:graph` facts
certified for its outputs) and each `(:constraint ...)` a test named `NAME-<predicate>`
(its `:necessary` facts the domain). Every one of them calls `stream_map[NAME]`, the
optimizer's procedure, as PDDLStream does: `procedure(outputs, facts)` with the output
variables' names (`['?p']`) and the component's certified facts, inputs replaced by
their values (`[('contained', b, '?p', r)]`); it returns the assignments of the
outputs (a list of tuples, or an `OptimizerOutput`).

cocotamp calls each component alone. PDDLStream's focused algorithm can also fuse the
components of one stream plan into a single call of the procedure (with every
constraint of the cluster at once, and the `:objective`); cocotamp does not, so a
procedure that needs the whole cluster to find a solution sees one component at a
time here.
"""

from .generator import ListGenFn


class OptimizerOutput:
    """What an optimizer's procedure may return: the output assignments (a list of
    tuples), with extra facts and infeasible constraint sets (kept, not used)."""

    def __init__(self, assignments=(), facts=(), infeasible=()):
        self.assignments = list(assignments)
        self.facts = list(facts)
        self.infeasible = [frozenset(c) for c in infeasible]

    def __iter__(self):
        return iter(self.assignments)

    def __bool__(self):
        return bool(self.assignments)

    def __repr__(self):
        return "OptimizerOutput(assignments={!r})".format(self.assignments)


class OptimizerInfo:
    """PDDLStream's per-optimizer options (accepted and kept)."""

    def __init__(self, planable=False, p_success=None, overhead=None):
        self.planable = planable
        self.p_success = p_success
        self.overhead = overhead


def _batches(result):
    """The batches of output tuples a procedure's result stands for."""
    if isinstance(result, OptimizerOutput):
        return iter([[tuple(a) for a in result.assignments]])
    if isinstance(result, (list, tuple)) or result is None:
        return iter([[tuple(a) for a in (result or [])]])
    return (
        [tuple(a) for a in (batch.assignments if isinstance(batch, OptimizerOutput) else batch or [])]
        for batch in result
    )


def component(procedure, inputs, outputs, certified):
    """The list generator function of one optimizer component: `procedure(outputs,
    facts)` with `certified` (tuples of a predicate and its terms) bound to the
    input values."""
    inputs, outputs = list(inputs), list(outputs)

    def batches(*values, **kwargs):
        mapping = dict(zip(inputs, values))
        facts = [tuple([f[0]] + [mapping.get(t, t) for t in f[1:]]) for f in certified]
        return _batches(procedure(list(outputs), facts))

    return ListGenFn(batches, "optimizer component")
