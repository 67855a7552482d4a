#!/usr/bin/env python3
"""Replays inputs that once ran for minutes, aborted or were wrongly accepted,
and prints a table: case, exit code, seconds, and the first line of the
answer. Every case must be answered (a plan, a status with a reason, or a
refusal naming the key) within 10 s; the script exits 1 when one is not.

Usage: scripts/replay-hard-inputs.py [GM]   (default: target/debug/gm)
"""

import copy
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GM = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.join(ROOT, "target", "debug", "gm")
LIMIT = 10.0
TMP = tempfile.mkdtemp(prefix="gm-replay-")


def star(spikes):
    pts = []
    for i in range(2 * spikes):
        r = 1.0 if i % 2 == 0 else 0.7
        a = math.pi * i / spikes
        pts.append([round(r * math.cos(a), 9), round(r * math.sin(a) + 1.0, 9)])
    text = open(os.path.join(ROOT, "examples", "generated-tumbling.toml")).read()
    text = text.replace("vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]", f"vertices = {pts}")
    text = text.replace("pose = [0.0, 1.0, 0.0]", "pose = [0.0, 0.0, 0.0]")
    text = text.replace("pose = [3.0, 2.0, -90.0]", "pose = [1.0, 0.0, 0.0]")
    path = os.path.join(TMP, f"star{spikes}.toml")
    open(path, "w").write(text)
    return path


def edited(name, old, new, base="tumbling"):
    text = open(os.path.join(ROOT, "examples", f"{base}.toml")).read()
    assert old in text, old
    path = os.path.join(TMP, f"{name}.toml")
    open(path, "w").write(text.replace(old, new, 1))
    return path


def lie(plan, name, change):
    p = copy.deepcopy(plan)
    change(p)
    path = os.path.join(TMP, f"{name}.json")
    json.dump(p, open(path, "w"))
    return path


def main():
    plan_file = os.path.join(TMP, "tumbling.json")
    subprocess.run([GM, "plan", "-q", "examples/tumbling.toml", "--out", plan_file], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)
    good = json.load(open(plan_file))

    def at(step, key, f):
        return lambda p: p["steps"][step].__setitem__(key, f(p["steps"][step][key]))

    def pose_down(p):
        p["steps"][5]["pose"][1] -= 0.5

    def ceiling(p):
        p["scene"]["environment"].append(
            {"name": "ceiling", "half_plane": {"point": [0.0, 2.5], "normal": [0.0, -1.0]}})

    lies = {
        "pose 0.5 into the floor": pose_down,
        "coords contradict pose": lambda p: p["steps"][5]["coords"].__setitem__("theta", -16.0),
        "slide = 1e15": lambda p: p["steps"][5]["coords"].__setitem__("slide", 1e15),
        "finger moved by 0.37": lambda p: p["steps"][5]["fingers"][0].__setitem__("u", p["steps"][5]["fingers"][0]["u"] + 0.37),
        "finger at u = 1e15": lambda p: p["steps"][5]["fingers"][0].__setitem__("u", 1e15),
        "a ceiling the plan crosses": ceiling,
        "friction set to 0": lambda p: p["scene"]["friction"].__setitem__("environment", 0.0),
        "d = 1e16": at(5, "d", lambda _: 1e16),
        "cost = 1e300": at(5, "cost", lambda _: 1e300),
        "steps emptied": lambda p: p.__setitem__("steps", []),
        "relabelled no_path": lambda p: p.__setitem__("status", "no_path"),
    }
    cases = [
        ("contact_paths = 1e9", ["check", "examples/generated-tumbling.toml", "--set", "planner.contact_paths=1000000000"]),
        ("contact_paths = 2^63-1", ["plan", "-q", "examples/generated-tumbling.toml", "--set", "planner.contact_paths=9223372036854775807"]),
        ("contact_paths = 1e5", ["states", "examples/generated-tumbling.toml", "--set", "planner.contact_paths=100000"]),
        ("contact_paths = 256", ["plan", "-q", "examples/generated-tumbling.toml", "--set", "planner.contact_paths=256"]),
        ("book, one finger", ["plan", "-q", "examples/book.toml", "--set", "fingers.count=1"]),
        ("1000-vertex star", ["check", star(500)]),
        ("200-spike star", ["check", star(100)]),
        ("50-spike star", ["check", star(50)]),
        ("export --samples 588235", ["export", plan_file, "--csv", os.devnull, "--samples", "588235"]),
        ("export --samples 100000", ["export", plan_file, "--csv", os.devnull, "--samples", "100000"]),
        ("--set with a newline", ["check", "examples/tumbling.toml", "--set", "friction.environment=0.2\nfriction.fingers=0.1"]),
        ("--set with a comment", ["check", "examples/tumbling.toml", "--set", "friction.environment=0.2 # x"]),
        ("name floor+v2@wall", ["check", edited("plus", 'name = "floor"', 'name = "floor+v2@wall"')]),
        ("1 MB name", ["check", edited("long", 'name = "floor"', 'name = "' + "f" * (1 << 20) + '"')]),
        ("ground 1e11 wide", ["check", edited("wide", "half_plane = { point = [0.0, 0.0], normal = [0.0, 1.0] }",
                                              "polygon = [[-1e11, -1.0], [1e11, -1.0], [1e11, 0.0], [-1e11, 0.0]]")]),
        ("radius 1e-300", ["check", edited("point", "radius = 1.0", "radius = 1e-300")]),
        ("--velocity 1e155", ["stability", "examples/tumbling.toml", "--state", "pivot", "--coords", "theta=-30",
                              "--fingers", "10.5,9", "--velocity", "1e155,0,0"]),
        ("theta_step = 90", ["check", "examples/generated-tumbling.toml", "--set", "planner.theta_step=90"]),
        ("scene given as a plan", ["render", "examples/tumbling.toml", "--svg", os.devnull]),
        ("a NUL byte after a number", ["check", edited("nul", "weight = 1.0", "weight = 1.0\0")]),
        ("goal θ = 270 (turned as written)", ["plan", "-q", edited("goal270", "pose = [3.0, 2.0, -90.0]",
                                                                  "pose = [3.0, 2.0, 270.0]"), "--out", os.devnull]),
        ("goal θ = 180 in place", ["plan", "-q", edited("goal180", "pose = [2.0, 1.0, -90.0]", "pose = [0.0, 1.0, 180.0]",
                                                        base="tasks/box-quarter-turn"), "--out", os.devnull]),
    ]
    for name, change in lies.items():
        cases.append((f"plan: {name}", ["export", lie(good, name.replace(" ", "-"), change), "--csv", os.devnull]))

    slow = 0
    print(f"{'case':34} {'exit':>4} {'seconds':>8}  answer")
    for name, args in cases:
        start = time.monotonic()
        try:
            r = subprocess.run([GM] + args, cwd=ROOT, capture_output=True, text=True, timeout=60)
            code, text = r.returncode, (r.stderr.strip() or r.stdout.strip())
        except subprocess.TimeoutExpired:
            code, text = "T/O", "no answer in 60 s"
        secs = time.monotonic() - start
        slow += secs > LIMIT or code == "T/O"
        line = text.splitlines()[0] if text else ""
        print(f"{name:34} {code!s:>4} {secs:8.2f}  {line[:150]}")
    if slow:
        print(f"{slow} case(s) took more than {LIMIT} s")
        sys.exit(1)


if __name__ == "__main__":
    main()
