"""Problems, formulas and solutions, as PDDLStream names them."""

from collections import namedtuple

INF = float("inf")
TOTAL_COST = "total-cost"

PDDLProblem = namedtuple(
    "PDDLProblem", ["domain_pddl", "constant_map", "stream_pddl", "stream_map", "init", "goal"]
)
Action = namedtuple("Action", ["name", "args"])
Solution = namedtuple("Solution", ["plan", "cost", "certificate"])


def And(*expressions):
    """A conjunction."""
    return ("and",) + tuple(expressions)


def Or(*expressions):
    """A disjunction."""
    return ("or",) + tuple(expressions)


def Not(expression):
    """A negation."""
    return ("not", expression)


def Imply(a, b):
    """An implication."""
    return ("imply", a, b)


def Equal(expression, value):
    """A function's value, as in `Equal((TOTAL_COST,), 0)` (total-cost starts at 0)."""
    return ("=", expression, value)


def Exists(parameters, expression):
    """An existential formula: `Exists(["?b"], ("On", "?b", region))`."""
    return ("exists", tuple(parameters), expression)


def ForAll(parameters, expression):
    """A universal formula: `ForAll(["?b"], Imply(("Block", "?b"), ("Clean", "?b")))`."""
    return ("forall", tuple(parameters), expression)


def is_plan(plan):
    """Whether a solve found a plan."""
    return plan is not None


def get_length(plan):
    """The number of actions of a plan (INF when there is none)."""
    return len(plan) if is_plan(plan) else INF


def print_solution(solution):
    """Prints a solution's plan, one action per line, and its cost."""
    plan, cost, _ = solution
    solved = is_plan(plan)
    print()
    print("Solved: {}".format(solved))
    print("Cost: {:.3f}".format(cost))
    print("Length: {}".format(get_length(plan)))
    if not solved:
        return
    for i, (name, args) in enumerate(plan):
        print("{}) {} {}".format(i + 1, name, " ".join(map(str, args))))
