#!/usr/bin/env python3
"""The streams of the discrete TAMP example, for `cocotamp solve`.

cocotamp starts this program and sends one JSON request per line on standard input;
the program answers each with one JSON line on standard output (print nothing else
there; standard error is yours):

  {"stream": NAME, "inputs": [...], "call": K}  ->  {"outputs": [[...], ...], "done": BOOL}
  {"function": NAME, "inputs": [...]}            ->  {"value": NUMBER}
  {"predicate": NAME, "inputs": [...]}           ->  {"value": BOOL}

Objects of the problem file arrive as their names (strings), and a string this
program returns is the object of that name (a new one if the problem has none); other
values arrive back as the JSON it returned. Here a table cell `cXY` is column X, row Y,
the robot in front of column X is `qX` (the problem starts it at q5), and a motion is
["traj", from, to].
"""
import json
import sys


def column(value):
    return int(value[1])


def inverse_kinematics(pose):
    return [[f"q{column(pose)}"]]


def plan_motion(q1, q2):
    return [[["traj", column(q1), column(q2)]]]


def test_cfree(p1, p2):
    return [[]] if p1 != p2 else []


STREAMS = {
    "inverse-kinematics": inverse_kinematics,
    "plan-motion": plan_motion,
    "test-cfree": test_cfree,
}


def answer(request):
    if "stream" in request:
        outputs = STREAMS[request["stream"]](*request["inputs"])
        return {"outputs": outputs, "done": True}
    if request.get("function") == "distance":
        q1, q2 = request["inputs"]
        return {"value": 1 + abs(column(q1) - column(q2))}
    return {"error": f"unknown request {request}"}


for line in sys.stdin:
    print(json.dumps(answer(json.loads(line))), flush=True)
