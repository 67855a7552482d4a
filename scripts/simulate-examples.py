#!/usr/bin/env python3
"""Plans every shipped example and executes the plan in MuJoCo (graspless.simulate); prints
the README's table of outcomes. Needs `pip install '.[sim]'`.

    python scripts/simulate-examples.py [--samples K] [NAME ...]
"""

import argparse
import time
from pathlib import Path

import graspless

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="examples (default: all)")
    parser.add_argument("--samples", type=int, default=3)
    args = parser.parse_args()
    names = args.names or sorted(p.stem for p in EXAMPLES.glob("*.toml"))
    print("| example | steps | regrasps | outcome | largest error | final error | simulated / wall | first phase that strays: cause |")
    print("|---|---|---|---|---|---|---|---|")
    for name in names:
        plan = graspless.plan(graspless.Scene.from_toml(EXAMPLES / f"{name}.toml"))
        if plan.status != "found":
            print(f"| {name} | | | no plan ({plan.status}) | | | | |")
            continue
        started = time.perf_counter()
        sim = graspless.simulate(plan, samples=args.samples)
        wall = time.perf_counter() - started
        outcome = "success" if sim.success else "**failure**"
        largest = f"{sim.max_position_error * 100:.2f} %, {sim.max_angle_error:.2f}°"
        final = f"{sim.final_position_error * 100:.2f} %, {sim.final_angle_error:.2f}°"
        reason = (sim.reason or "").replace("|", "/")
        print(
            f"| {name} | {len(plan.steps)} | {plan.regrasps} | {outcome} | {largest} | {final} | "
            f"{sim.simulated_time:.0f} s / {wall:.1f} s | {reason} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
