"""Ports of the Rust stream examples, written as a PDDLStream user writes them (only
the imports differ), and the behaviours PDDLStream users rely on."""

import math
import os
import re
import subprocess

import numpy as np
import pytest

from conftest import EXAMPLES, example_files
from cocotamp.pddlstream.algorithms.downward import ABSTRIPSLayer
from cocotamp.pddlstream.algorithms.meta import solve
from cocotamp.pddlstream.language.constants import And, PDDLProblem, print_solution
from cocotamp.pddlstream.language.generator import from_fn, from_gen_fn, from_test

ROOMS = {"kitchen": ((8.0, 0.0), 0.6), "living_room": ((0.0, 6.0), 0.3),
         "bathroom": ((-3.0, 0.0), 0.1)}


def search_problem():
    """The `search` example: find the apple; detect costs 1 / p, moves 1 + distance."""
    domain, streams = example_files("search")
    start = (0.0, 0.0)
    init = [("item", "apple"), ("conf", start), ("at", start)]
    init += [("room", r) for r in ROOMS]
    stream_map = {
        "sample-view": from_fn(lambda r: (ROOMS[r][0],)),
        "MoveCost": lambda a, b: 1.0 + math.dist(a, b),
        "DetectCost": lambda o, r: 1.0 / ROOMS[r][1],
    }
    return PDDLProblem(domain, {}, streams, stream_map, init, ("found", "apple"))


def test_search_detects_where_move_plus_detect_is_cheapest_and_plans_hold_user_values():
    plan, cost, _ = solve(search_problem(), algorithm="focused")
    assert [name for name, _ in plan] == ["move", "detect"]
    assert plan[0].args == ((0.0, 0.0), (0.0, 6.0))
    assert plan[1].args[1] == "living_room"
    assert cost == pytest.approx(1.0 + 6.0 + 1.0 / 0.3, abs=1e-3)


def test_an_abstrips_layer_chooses_the_detect_by_its_cost_alone():
    layers = [ABSTRIPSLayer(pos_pre=["at"])]
    plan, _, _ = solve(search_problem(), algorithm="focused", hierarchy=layers)
    assert [name for name, _ in plan] == ["move", "detect"]
    assert plan[1].args[1] == "kitchen"


@pytest.mark.parametrize("algorithm", ["adaptive", "focused", "incremental"])
def test_blocks_builds_the_tower_with_every_algorithm(algorithm, capsys):
    domain, streams = example_files("blocks")
    blocks = ["a", "b", "c", "d"]
    init = [("block", b) for b in blocks] + [("handempty",), ("ontable", "a"), ("clear", "d")]
    init += [("on", top, below) for below, top in zip(blocks, blocks[1:])]
    goal = And(("on", "a", "b"), ("on", "b", "c"), ("on", "c", "d"))
    problem = PDDLProblem(domain, {}, streams, {"placeable": from_test(lambda x, y: x != y)},
                          init, goal)
    solution = solve(problem, algorithm=algorithm)
    plan, cost, _ = solution
    assert len(plan) == 8 and cost == 8
    assert plan[-1].name == "stack" and plan[-1].args == ("a", "b")
    print_solution(solution)
    assert "Length: 8" in capsys.readouterr().out


LINE_DOMAIN = """(define (domain line)
  (:predicates (conf ?q) (step ?a ?b) (at ?q) (far ?q) (done))
  (:action move :parameters (?a ?b) :precondition (and (at ?a) (step ?a ?b))
     :effect (and (at ?b) (not (at ?a))))
  (:action finish :parameters (?q) :precondition (and (at ?q) (far ?q))
     :effect (done)))"""

LINE_STREAMS = """(define (stream line)
  (:stream next :inputs (?a) :domain (conf ?a) :outputs (?b)
     :certified (and (conf ?b) (step ?a ?b)))
  (:stream far :inputs (?q) :domain (conf ?q) :certified (far ?q)))"""


def line_problem(next_fn):
    start = np.zeros(2)
    stream_map = {"next": from_gen_fn(next_fn),
                  "far": from_test(lambda q: np.linalg.norm(q) >= 2.5)}
    return PDDLProblem(LINE_DOMAIN, {}, LINE_STREAMS, stream_map,
                       [("conf", start), ("at", start)], ("done",))


def test_numpy_values_flow_through_streams_and_come_back_as_the_same_objects():
    made = []

    def step(q):
        out = q + np.array([1.0, 0.0])
        made.append(out)
        yield (out,)

    plan, _, _ = solve(line_problem(step))
    assert [name for name, _ in plan] == ["move", "move", "move", "finish"]
    final = plan[-1].args[0]
    assert isinstance(final, np.ndarray) and final[0] == 3.0
    assert any(final is m for m in made)


def test_a_stream_that_raises_is_reported_with_its_traceback_and_inputs():
    def broken(q):
        raise RuntimeError("the IK solver diverged")
        yield

    plan, cost, stats = solve(line_problem(broken), max_time=5)
    assert plan is None and cost == math.inf
    assert any("the IK solver diverged" in e and "Traceback" in e for e in stats["errors"])


def test_a_problem_without_a_plan_ends_with_diagnostics():
    domain, streams = example_files("search")
    problem = search_problem()._replace(init=[("item", "apple"), ("conf", (0.0, 0.0)),
                                               ("at", (0.0, 0.0))])
    plan, _, stats = solve(problem, max_time=5)
    assert plan is None
    assert stats["calls"] == {} or all(n == 0 for n, _ in stats["calls"].values())


def test_mistakes_are_clear_errors():
    with pytest.raises(ValueError, match="sample-view"):
        solve(search_problem()._replace(stream_map={}))
    with pytest.raises(ValueError, match="no such predicate"):
        solve(search_problem()._replace(init=[("nosuch", 1)]))
    with pytest.raises(ValueError, match="domain.pddl"):
        solve(search_problem()._replace(domain_pddl="(define (domain"))
    with pytest.raises(ValueError, match="algorithm"):
        solve(search_problem(), algorithm="magic")


# Written as PDDLStream's own examples are: `total-cost` increased but never declared,
# `Motion` and `Kin` used by the actions but declared only by what the streams certify,
# `AtConf` declared twice.
LENIENT_DOMAIN = """(define (domain reach)
  (:requirements :strips :equality)
  (:predicates (Conf ?q) (Block ?b) (Pose ?b ?p) (AtConf ?q) (AtConf ?q)
               (AtPose ?b ?p) (Holding ?b) (HandEmpty))
  (:functions (Distance ?q1 ?q2))
  (:action move :parameters (?q1 ?q2)
     :precondition (and (Motion ?q1 ?q2) (AtConf ?q1))
     :effect (and (AtConf ?q2) (not (AtConf ?q1))
                  (increase (total-cost) (Distance ?q1 ?q2))))
  (:action pick :parameters (?b ?p ?q)
     :precondition (and (Kin ?b ?p ?q) (AtPose ?b ?p) (AtConf ?q) (HandEmpty))
     :effect (and (Holding ?b) (not (AtPose ?b ?p)) (not (HandEmpty))
                  (increase (total-cost) 1))))"""

LENIENT_STREAMS = """(define (stream reach)
  (:stream inverse-kinematics :inputs (?b ?p) :domain (Pose ?b ?p)
     :outputs (?q) :certified (and (Conf ?q) (Kin ?b ?p ?q)))
  (:stream plan-motion :inputs (?q1 ?q2) :domain (and (Conf ?q1) (Conf ?q2))
     :certified (Motion ?q1 ?q2))
  (:function (Distance ?q1 ?q2) (and (Conf ?q1) (Conf ?q2))))"""


def test_pddlstreams_dialect_undeclared_cost_and_stream_certified_predicates():
    start, pose = (0.0, 0.0), (3.0, 4.0)
    stream_map = {
        "inverse-kinematics": from_fn(lambda b, p: ((p[0], p[1] - 1.0),)),
        "plan-motion": from_test(lambda a, b: True),
        "Distance": lambda a, b: math.dist(a, b),
    }
    init = [("Conf", start), ("AtConf", start), ("HandEmpty",), ("Block", "b"),
            ("Pose", "b", pose), ("AtPose", "b", pose)]
    problem = PDDLProblem(LENIENT_DOMAIN, {}, LENIENT_STREAMS, stream_map, init,
                          ("Holding", "b"))
    plan, cost, _ = solve(problem, algorithm="adaptive")
    assert [a.name for a in plan] == ["move", "pick"]
    assert plan[0].args == (start, (3.0, 3.0))
    assert cost == pytest.approx(math.dist(start, (3.0, 3.0)) + 1.0, abs=1e-3)


def test_a_durative_action_is_refused_with_its_place():
    domain = "(define (domain t)\n  (:durative-action go :parameters ()))"
    problem = PDDLProblem(domain, {}, "(define (stream t))", {}, [], ("done",))
    with pytest.raises(ValueError, match=r"domain.pddl:2.*durative"):
        solve(problem)


def test_unit_costs_count_actions_instead_of_their_costs():
    problem = search_problem()
    plan, cost, _ = solve(problem, algorithm="focused", unit_costs=True)
    assert [name for name, _ in plan] == ["move", "detect"]
    assert cost == 2


def discrete_tamp_problem(a_pose, goal, q0):
    """The `discrete-tamp` example: a 6 × 3 grid, block A to the goal cell where B
    stands; the robot drives along the front edge. Poses are ("pose", column, row),
    configurations ("conf", column), runs ("traj", from, to)."""
    domain, streams = example_files("discrete-tamp")
    init = [("pose", ("pose", c, r)) for c in range(6) for r in range(3)]
    for block, pose in (("a", a_pose), ("b", goal)):
        init += [("block", block), ("atpose", block, pose)]
    init += [("conf", q0), ("atconf", q0), ("handempty",)]
    stream_map = {
        "inverse-kinematics": from_fn(lambda p: (("conf", p[1]),)),
        "plan-motion": from_fn(lambda q1, q2: (("traj", q1[1], q2[1]),)),
        "test-cfree": from_test(lambda p1, p2: p1 != p2),
        "Distance": lambda q1, q2: 1.0 + abs(q1[1] - q2[1]),
    }
    return PDDLProblem(domain, {}, streams, stream_map, init, ("atpose", "a", goal))


def rust_example(name, seed):
    """The Rust example's plan as (action, args) with every argument's value, and its
    cost, from `cocotamp example` (None when the binary is not built)."""
    binary = os.path.join(EXAMPLES, "..", "..", "..", "target", "release", "cocotamp")
    if not os.path.exists(binary):
        return None
    out = subprocess.run([binary, "example", name, "--seed", str(seed)], check=True,
                         capture_output=True, text=True).stdout
    values, steps, cost = {}, [], None
    for line in out.splitlines():
        if m := re.match(r"; (\S+) = (\w+)\(([^)]*)\)$", line):
            values[m[1]] = (m[2].lower(), *(int(x) for x in m[3].split(", ")))
        elif m := re.match(r"; total cost = (\S+)", line):
            cost = float(m[1])
        elif m := re.match(r"\((\S+) ([^)]*)\)", line):
            steps.append((m[1], m[2].split()))
    return [(a, tuple(values.get(x, x) for x in args)) for a, args in steps], cost


def test_discrete_tamp_gives_the_rust_examples_plan():
    # The instance of `cocotamp example discrete-tamp --seed 3`: A on (1, 0), the goal
    # (with B) on (3, 0), the robot in front of column 3.
    plan, cost, _ = solve(discrete_tamp_problem(("pose", 1, 0), ("pose", 3, 0), ("conf", 3)))
    assert plan[-1].name == "place" and plan[-1].args[:2] == ("a", ("pose", 3, 0))
    rust = rust_example("discrete-tamp", 3)
    if rust is None:
        pytest.skip("target/release/cocotamp is not built")
    steps, rust_cost = rust
    assert [(a.name, tuple(a.args)) for a in plan] == steps
    assert cost == rust_cost


CLEAN_DOMAIN = """
(define (domain cleaning)
  (:requirements :strips :quantified-preconditions :disjunctive-preconditions)
  (:predicates (block ?b) (clean ?b) (wiped ?b ?w) (wipe ?w))
  (:action clean
    :parameters (?b ?w)
    :precondition (and (block ?b) (wiped ?b ?w))
    :effect (clean ?b)))
"""

CLEAN_STREAMS = """
(define (stream cleaning)
  (:stream sample-wipe
    :inputs (?b)
    :domain (block ?b)
    :outputs (?w)
    :certified (and (wipe ?w) (wiped ?b ?w))))
"""


def cleaning_problem(goal):
    from cocotamp.pddlstream.language.constants import Exists  # noqa: F401 (imported as users do)
    init = [("block", b) for b in ("a", "b", "c")]
    stream_map = {"sample-wipe": from_fn(lambda b: ("wipe-" + b,))}
    return PDDLProblem(CLEAN_DOMAIN, {}, CLEAN_STREAMS, stream_map, init, goal)


def test_quantified_goals_bind_their_variables_and_plans_hold_stream_values():
    from cocotamp.pddlstream.language.constants import Exists, ForAll, Imply
    every = ForAll(["?b"], Imply(("block", "?b"), ("clean", "?b")))
    plan, _, _ = solve(cleaning_problem(every), algorithm="adaptive", unit_costs=True)
    assert sorted(args[0] for _, args in plan) == ["a", "b", "c"]
    assert all(args[1] == "wipe-" + args[0] for _, args in plan)
    some = Exists(["?b"], And(("block", "?b"), ("clean", "?b")))
    plan, _, _ = solve(cleaning_problem(some), algorithm="focused", unit_costs=True)
    assert len(plan) == 1 and plan[0][0] == "clean"
    with pytest.raises(ValueError, match=r"\?name"):
        solve(cleaning_problem(Exists(["b"], ("clean", "b"))), algorithm="focused")


FLUENT_DOMAIN = """
(define (domain fluent-push)
  (:requirements :strips)
  (:predicates (conf ?q) (at ?q) (free ?q) (motion ?q1 ?q2) (reached ?q))
  (:action move
    :parameters (?q1 ?q2)
    :precondition (and (at ?q1) (motion ?q1 ?q2))
    :effect (and (at ?q2) (not (at ?q1)) (reached ?q2))))
"""

FLUENT_STREAMS = """
(define (stream fluent-push)
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (conf ?q1) (conf ?q2))
    :fluents (at)
    :certified (motion ?q1 ?q2)))
"""


def test_a_fluent_stream_is_called_with_the_plan_steps_fluent_facts():
    seen = []

    def motion(q1, q2, fluents=None):
        seen.append(fluents)
        # A motion exists only from where the robot is in the state it serves.
        return ("at", q1) in fluents

    init = [("conf", q) for q in (0, 1, 2)] + [("at", 0)]
    stream_map = {"plan-motion": from_test(motion)}
    problem = PDDLProblem(FLUENT_DOMAIN, {}, FLUENT_STREAMS, stream_map, init, ("reached", 2))
    plan, _, _ = solve(problem, algorithm="focused", unit_costs=True)
    assert plan is not None and plan[-1].args[1] == 2
    assert seen and all(isinstance(f, list) for f in seen)
    assert all(all(fact[0] == "at" for fact in f) for f in seen)


OPT_DOMAIN = """(define (domain opt1d)
  (:requirements :strips)
  (:predicates (Block ?b) (Region ?r) (Placeable ?b ?r) (Pose ?b ?p) (Contained ?b ?p ?r)
               (AtPose ?b ?p) (In ?b ?r))
  (:action place :parameters (?b ?p ?r)
    :precondition (and (Placeable ?b ?r) (Contained ?b ?p ?r))
    :effect (and (AtPose ?b ?p) (In ?b ?r))))"""

OPT_STREAMS = """(define (stream opt1d)
  (:optimizer solver
    (:variables (?p)
      :inputs (?b ?r)
      :domain (Placeable ?b ?r)
      :graph (and (Contained ?b ?p ?r) (Pose ?b ?p)))
    (:constraint (Contained ?b ?p ?r)
      :necessary (and (Placeable ?b ?r) (Pose ?b ?p)))
    (:objective Distance)))"""


def test_an_optimizers_components_call_its_procedure_as_pddlstream_does():
    from cocotamp.pddlstream.language.generator import from_list_fn
    from cocotamp.pddlstream.language.optimizer import OptimizerOutput

    regions = {"left": (0.0, 2.0), "right": (5.0, 7.0)}
    calls = []

    def solver(outputs, facts, hint=None):
        calls.append((list(outputs), [tuple(f) for f in facts]))
        values = {}
        for name, b, p, r in (f for f in facts if f[0].lower() == "contained"):
            lo, hi = regions[r]
            values[p] = (lo + hi) / 2
        return OptimizerOutput(assignments=[tuple(values[o] for o in outputs)])

    init = [("block", "b1"), ("region", "left"), ("region", "right"),
            ("placeable", "b1", "left"), ("placeable", "b1", "right")]
    problem = PDDLProblem(OPT_DOMAIN, {}, OPT_STREAMS, {"solver": from_list_fn(solver)},
                          init, ("in", "b1", "right"))
    plan, _, _ = solve(problem, algorithm="adaptive")
    assert [(a.name, a.args) for a in plan] == [("place", ("b1", 6.0, "right"))]
    outputs, facts = next(c for c in calls
                          if c[0] and any(len(f) == 4 and f[3] == "right" for f in c[1]))
    assert outputs == ["?p"], "the procedure gets the output variables' names"
    assert sorted(f[0].lower() for f in facts) == ["contained", "pose"]
    assert ("b1", "?p", "right") in [f[1:] for f in facts], "inputs bound, outputs named"


def test_an_optimizer_without_its_procedure_is_named():
    problem = PDDLProblem(OPT_DOMAIN, {}, OPT_STREAMS, {}, [("block", "b1")], ("in", "b1", "right"))
    with pytest.raises(ValueError, match="optimizer `solver` has no entry in stream_map"):
        solve(problem)
