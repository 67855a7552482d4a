#!/usr/bin/env python3
"""Planning time over a box of parameters against nominal planning.

For each example: `gm plan` at the scene's own values and at
friction.environment = 0.8 mu, then with friction.environment =
[0.8 mu, mu] (against planning at 0.8 mu, whose plan a box whose low end
decides must match), with that and object.weight = [0.9 W, 1.1 W] (against
the same), with the weight interval alone and with a centre-of-mass region
of radius 2 % of the object's size (both against the scene's own values).
Prints the README's table in markdown: the median of `gm plan`'s total
seconds over `repeats` runs of each, the ratio, and the regrasps found (or
`no plan`, or `scene error`).

Usage: scripts/bench-robust.py [GM_BINARY] [repeats] [EXAMPLE ...]   (names without .toml; default all)
"""

import pathlib
import re
import statistics
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
GM = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "debug" / "gm")
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
ONLY = set(sys.argv[3:])


def run(scene, sets):
    args = [GM, "plan", str(scene)]
    for k, v in sets:
        args += ["--set", f"{k}={v}"]
    times, outcome = [], None
    for _ in range(REPEATS):
        out = subprocess.run(args, capture_output=True, text=True).stdout
        m = re.search(r"total ([0-9.]+)", out)
        if not m:
            return None, "scene error"
        times.append(float(m.group(1)))
        r = re.search(r"plan: (\d+) regrasps", out)
        outcome = f"r {r.group(1)}" if r else "no plan"
    return statistics.median(times), outcome


def main():
    print("| example | nominal, s | at 0.8 μ, s | μ box [0.8 μ, μ] | μ and weight box | weight box [0.9 W, 1.1 W] | CoM region (2 %) |")
    print("|---|---|---|---|---|---|---|")
    for scene in sorted((ROOT / "examples").glob("*.toml")):
        if ONLY and scene.stem not in ONLY:
            continue
        spec = tomllib.loads(scene.read_text())
        mu = spec["friction"]["environment"]
        w = spec["object"]["weight"]
        xs = [v[0] for v in spec["object"]["vertices"]]
        ys = [v[1] for v in spec["object"]["vertices"]]
        size = max(max(xs) - min(xs), max(ys) - min(ys))
        box = ("friction.environment", f"[{0.8 * mu:.4f}, {mu}]")
        weights = ("object.weight", f"[{0.9 * w:.4f}, {1.1 * w:.4f}]")
        cases = [
            [],
            [("friction.environment", f"{0.8 * mu:.4f}")],
            [box],
            [box, weights],
            [weights],
            [("object.center_of_mass_region", f"{0.02 * size:.4f}")],
        ]
        results = [run(scene, c) for c in cases]
        cells = []
        for k, (t, outcome) in enumerate(results):
            if t is None:
                cells.append(outcome)
                continue
            base = [None, None, results[1][0], results[1][0], results[0][0], results[0][0]][k]
            ratio = f"{t / base:.1f}x, " if base else ""
            cells.append(f"{t:.3f} ({ratio}{outcome})")
        print(f"| {scene.stem} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
