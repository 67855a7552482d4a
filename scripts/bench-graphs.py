#!/usr/bin/env python3
"""Prints the README's tables of the lazy graph against the eager one.

    python3 scripts/bench-graphs.py generated|nonconvex|growth [--runs 5] [--gm PATH]

`generated` and `nonconvex`: the examples with generated states, each planned
with `--graph lazy` and `--graph eager` on 2 threads, RUNS times each in turn;
the table gives the states, those elaborated (every attempt's count, k and the
paths tied with the k-th), the candidates, the plan, LP solves, the median wall
seconds and the median process peak of each mode. The two modes must give the
same plan (every step); the script stops otherwise.

`growth`: the tumbling example with its θ step and finger spacing halved
together, one run of each mode: candidates, finger sets evaluated, LP solves,
`stats.seconds.total`, the process peak and the lazy graph's bytes per
evaluated set.

The release build is used (`cargo build --release -p gm-cli` first, unless
--gm names a binary).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

GENERATED = [
    ("`generated-tumbling` (μ 0.5)", "generated-tumbling", []),
    ("`generated-tumbling`, μ 0.2", "generated-tumbling", ["friction.environment=0.2"]),
    ("`generated-slide-tumble-slide` (μ 0.2)", "generated-slide-tumble-slide", []),
    ("`corner`", "corner", []),
    ("`book`", "book", []),
    ("`step`", "step", []),
    ("`hexagon`", "hexagon", []),
]
NONCONVEX = [
    ("`l-bracket`", "l-bracket", []),
    ("`t-shape`", "t-shape", []),
    ("`u-channel`", "u-channel", []),
]
GROWTH = [(6.0, 0.5), (3.0, 0.25), (1.5, 0.125), (0.75, 0.0625)]


def run(gm, scene, graph, sets, out):
    cmd = ["/usr/bin/time", "-f", "%e %M", "-o", out + ".time", gm, "plan", scene, "--quiet",
           "--threads", "2", "--graph", graph, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(out + ".time") as f:
        wall, kib = f.read().split()[-2:]
    with open(out) as f:
        plan = json.load(f)
    return plan, float(wall), int(kib) / 1024


def comma(n):
    return f"{n:,}"


def plan_text(plan):
    r = plan["summary"]["regrasps"]
    steps = len(plan["steps"]) - 1
    return f"{r} regrasp{'' if r == 1 else 's'}, {steps} steps"


def elaborated(plan):
    cs = plan["contact_states"]
    counts = ", then ".join(str(a["states"]) for a in cs["attempts"])
    k = cs["k"]
    tied = len(cs["paths"]) - k
    return f"{counts} (k = {k}" + (f", {tied} tied)" if tied > 0 else ")")


def same_plan(a, b):
    strip = lambda p: {k: v for k, v in p.items() if k not in ("stats", "created")}
    return strip(a) == strip(b)


def examples(gm, rows, runs, tmp):
    print("| example | states | elaborated | candidates | plan | LP solves lazy / eager "
          "| seconds lazy / eager | peak lazy / eager |")
    print("|---|---|---|---|---|---|---|---|")
    for label, name, sets in rows:
        scene = os.path.join("examples", name + ".toml")
        walls = {"lazy": [], "eager": []}
        peaks = {"lazy": [], "eager": []}
        plans = {}
        for _ in range(runs):
            for graph in ("lazy", "eager"):
                plan, wall, peak = run(gm, scene, graph, sets, os.path.join(tmp, graph + ".json"))
                plans[graph] = plan
                walls[graph].append(wall)
                peaks[graph].append(peak)
        lazy, eager = plans["lazy"], plans["eager"]
        if not same_plan(lazy, eager):
            sys.exit(f"{label}: the lazy and eager plans differ")
        med = {g: statistics.median(walls[g]) for g in walls}
        peak = {g: statistics.median(peaks[g]) for g in peaks}
        print(f"| {label} | {len(lazy['contact_states']['states'])} | {elaborated(lazy)} "
              f"| {comma(lazy['stats']['candidates'])} | {plan_text(lazy)} "
              f"| {comma(lazy['stats']['lp_solves'])} / {comma(eager['stats']['lp_solves'])} "
              f"| {med['lazy']:.2f} / {med['eager']:.2f} "
              f"| {peak['lazy']:.0f} / {peak['eager']:.0f} MiB |", flush=True)


def growth(gm, tmp):
    print("| θ step, spacing | candidates | nodes evaluated eager → lazy | LP solves eager → lazy "
          "| seconds eager → lazy | process peak eager → lazy | bytes per evaluated node, lazy |")
    print("|---|---|---|---|---|---|---|")
    for step, spacing in GROWTH:
        sets = [f"state.0.theta.step={-step}", f"fingers.spacing={spacing}"]
        got = {}
        for graph in ("eager", "lazy"):
            got[graph] = run(gm, "examples/tumbling.toml", graph, sets, os.path.join(tmp, graph + ".json"))
        (e, _, ep), (l, _, lp) = got["eager"], got["lazy"]
        if not same_plan(e, l):
            sys.exit(f"{step}°, {spacing}: the lazy and eager plans differ")
        es, ls = e["stats"], l["stats"]
        print(f"| {step:g}°, {spacing:g} | {comma(es['candidates'])} "
              f"| {comma(es['nodes_evaluated'])} → {comma(ls['nodes_evaluated'])} "
              f"| {comma(es['lp_solves'])} → {comma(ls['lp_solves'])} "
              f"| {es['seconds']['total']:.3f} → {ls['seconds']['total']:.3f} "
              f"| {ep:.1f} → {lp:.1f} MiB "
              f"| {ls['memory']['bytes_per_evaluated_node']:.0f} |", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", choices=["generated", "nonconvex", "growth"])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--gm", default=None)
    a = p.parse_args()
    gm = a.gm
    if gm is None:
        subprocess.run(["cargo", "build", "--release", "-p", "gm-cli", "--quiet"], cwd=ROOT, check=True)
        gm = os.path.join(ROOT, "target", "release", "gm")
    with tempfile.TemporaryDirectory() as tmp:
        if a.table == "growth":
            growth(gm, tmp)
        else:
            examples(gm, GENERATED if a.table == "generated" else NONCONVEX, a.runs, tmp)


if __name__ == "__main__":
    main()
