#!/usr/bin/env python3
"""Plans every example with two builds of `gm` and compares the plan files.

    python3 scripts/compare-plans.py OLD_GM NEW_GM [--graph lazy,eager] [--threads 2] [--skip a,b]
                                     [--plans-only]

Every `examples/*.toml` and `examples/tasks/*.toml` is planned by both
binaries in each graph mode; the plan files are compared as JSON, byte for
byte apart from what measures time (`stats.seconds`) and the timestamps of a
run. A table lists each scene: `same`, or the first fields that differ. The
exit status is 1 when any plan differs. With `--plans-only` the search's
statistics (`stats`: nodes expanded, LP solves, memory, ...) may differ, as
they do when only the search order changes: a scene whose plan is the same
reads `same plan` and the number of statistics that differ.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIMING = {"seconds"}


def scenes():
    out = []
    for d in ("examples", os.path.join("examples", "tasks")):
        full = os.path.join(ROOT, d)
        out += sorted(os.path.join(d, f) for f in os.listdir(full) if f.endswith(".toml"))
    return out


def plan(gm, scene, graph, threads, out):
    cmd = [gm, "plan", scene, "--graph", graph, "--threads", str(threads), "--out", out, "--quiet"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if not os.path.exists(out):
        return {"exit": r.returncode, "stderr": r.stderr.strip()}
    with open(out) as f:
        return json.load(f)


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMING}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def differences(a, b, path=""):
    if type(a) is not type(b):
        return [path or "."]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}")
            else:
                out += differences(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}[len]"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, f"{path}[{i}]")
        return out
    return [] if a == b else [path]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--graph", default="lazy,eager")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--skip", default="", help="comma-separated scene names (no .toml) to leave out")
    p.add_argument("--plans-only", action="store_true", help="let the search statistics (stats) differ")
    a = p.parse_args()
    same = True
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'scene':44s} {'graph':6s} result")
        skip = {x for x in a.skip.split(",") if x}
        for scene in scenes():
            if os.path.basename(scene)[:-5] in skip:
                continue
            for graph in a.graph.split(","):
                name = scene.replace(os.sep, "_")
                old = strip(plan(a.old, scene, graph, a.threads, os.path.join(tmp, f"old-{name}.json")))
                new = strip(plan(a.new, scene, graph, a.threads, os.path.join(tmp, f"new-{name}.json")))
                diff = differences(old, new)
                stats = [d for d in diff if d.startswith(".stats.") or d == ".stats"]
                if a.plans_only:
                    diff = [d for d in diff if d not in stats]
                same &= not diff
                if diff:
                    shown = ", ".join(diff[:4]) + (f" (+{len(diff) - 4})" if len(diff) > 4 else "")
                elif a.plans_only and stats:
                    shown = f"same plan ({len(stats)} statistics differ)"
                else:
                    shown = "same"
                print(f"{scene:44s} {graph:6s} {shown}", flush=True)
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
