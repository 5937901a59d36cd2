"""`solve`, as PDDLStream's `pddlstream.algorithms.meta`."""

import argparse
import sys

from ... import _cocotamp
from ..language.constants import INF, Action, Solution
from ..language.stream import StreamInfo

ALGORITHMS = ["adaptive", "focused", "binding", "incremental"]


def create_parser(default_algorithm="adaptive"):
    """PDDLStream's command-line parser: -a/--algorithm, -u/--unit, -t/--max_time."""
    parser = argparse.ArgumentParser()
    parser.add_argument("-a", "--algorithm", default=default_algorithm, choices=ALGORITHMS,
                        help="Specifies the PDDLStream algorithm")
    parser.add_argument("-u", "--unit", action="store_true", help="Uses unit costs")
    parser.add_argument("-t", "--max_time", default=60, type=float, help="Time limit (s)")
    return parser


def _count(x, default):
    return default if x is None or x == INF else int(x)


def solve(problem, algorithm="adaptive", constraints=None, stream_info={}, replan_actions=set(),
          unit_costs=False, success_cost=INF, max_time=INF, max_iterations=INF, max_memory=INF,
          initial_complexity=0, complexity_step=1, max_complexity=INF, max_skeletons=INF,
          search_sample_ratio=1, max_failures=0, hierarchy=[], verbose=False, **kwargs):
    """Solves a `PDDLProblem` and returns `Solution(plan, cost, certificate)`: the plan
    as `[Action(name, args)]` with the user's own values (None when no plan was
    found), its cost, and the solve's statistics in place of PDDLStream's
    certificate. `algorithm` is 'adaptive' (default), 'focused' or 'binding' (the
    same algorithm here) or 'incremental'. `hierarchy` is a list of `ABSTRIPSLayer`s
    (their `pos_pre` predicates are ignored at that level and above). Options
    cocotamp has no use for (`max_memory`, `max_skeletons`, `max_failures`, ...) are
    accepted and ignored; `unit_costs=True` makes every action cost 1 (the domain's
    `total-cost` increases are dropped), as in PDDLStream."""
    if algorithm not in ALGORITHMS:
        raise ValueError("unknown algorithm {!r}: expected one of {}".format(algorithm, ALGORITHMS))
    domain, constant_map, stream_pddl, stream_map, init, goal = problem
    eager = [name for name, info in stream_info.items()
             if isinstance(info, StreamInfo) and info.eager]
    layers = [list(layer.pos_pre) for layer in hierarchy]
    plan, cost, stats = _cocotamp.solve(
        domain, stream_pddl or "(define (stream none))", [tuple(f) for f in init], tuple(goal),
        dict(constant_map), dict(stream_map), algorithm=algorithm,
        max_time=min(max_time, 1e6), success_cost=success_cost,
        max_complexity=_count(max_complexity, 20), initial_complexity=int(initial_complexity),
        hierarchy=layers, eager=eager, verbose=verbose, unit_costs=bool(unit_costs))
    if verbose:
        sys.stderr.write(stats["summary"])
    if plan is not None:
        plan = [Action(name, tuple(args)) for name, args in plan]
    return Solution(plan, cost, stats)


def solve_focused(problem, **kwargs):
    """`solve` with the focused algorithm."""
    return solve(problem, algorithm="focused", **kwargs)


def solve_adaptive(problem, **kwargs):
    """`solve` with the adaptive algorithm."""
    return solve(problem, algorithm="adaptive", **kwargs)


def solve_incremental(problem, **kwargs):
    """`solve` with the incremental algorithm."""
    return solve(problem, algorithm="incremental", **kwargs)
