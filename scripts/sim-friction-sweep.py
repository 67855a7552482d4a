#!/usr/bin/env python3
"""One plan (examples/tumbling.toml, planned at its μ_env = 0.5) executed in MuJoCo under a range
of floor friction, against the planner's own verdict on the same plan (every step's
configuration checked again by the stability LP at that friction). Prints a table and draws
docs/sim-friction-sweep.svg. Needs `pip install '.[sim]'`.

    python scripts/sim-friction-sweep.py [--out docs/sim-friction-sweep.svg]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import graspless  # noqa: E402
from graspless.simulation import plan_holds  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "sim-friction-sweep.svg"))
    parser.add_argument("--samples", type=int, default=3)
    args = parser.parse_args()
    plan = graspless.plan(graspless.Scene.from_toml(ROOT / "examples" / "tumbling.toml"))
    frictions = np.round(np.arange(0.30, 0.6001, 0.01), 3)
    rows = []
    print("| μ_env | planner: least d | planner says | simulation | largest error | first phase that strays |")
    print("|---|---|---|---|---|---|")
    for mu in frictions:
        holds, least = plan_holds(plan, float(mu))
        sim = graspless.simulate(plan, samples=args.samples, friction=float(mu))
        rows.append((mu, holds, least, sim))
        print(
            f"| {mu:.2f} | {least:.3f} | {'holds' if holds else 'fails'} | "
            f"{'success' if sim.success else 'failure'} | {min(sim.max_position_error, 1.0) * 100:.1f} %, "
            f"{sim.max_angle_error:.1f}° | {sim.first_stray if sim.first_stray is not None else ''} |",
            flush=True,
        )
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    mus = [r[0] for r in rows]
    ax1.plot(mus, [r[2] for r in rows], "k.-", label="planner: least margin d of the plan's steps")
    ax1.axhline(0, color="grey", lw=0.8)
    ax1.set_ylabel("least d")
    ax1.legend(loc="lower right", fontsize=8)
    ok = [r for r in rows if r[3].success]
    bad = [r for r in rows if not r[3].success]
    err = lambda r: min(r[3].max_position_error, 1.0) * 100  # noqa: E731
    ax2.semilogy([r[0] for r in ok], [err(r) for r in ok], "o", color="tab:green", label="MuJoCo: success")
    ax2.semilogy([r[0] for r in bad], [err(r) for r in bad], "x", color="tab:red", label="MuJoCo: failure")
    ax2.axhline(10, color="grey", lw=0.8, ls=":")
    ax2.set_ylabel("largest position error (% of size)")
    ax2.set_xlabel("μ_env (the plan was made at 0.5)")
    ax2.legend(loc="upper right", fontsize=8)
    for ax in (ax1, ax2):
        for r in rows:
            if not r[1]:
                ax.axvspan(r[0] - 0.005, r[0] + 0.005, color="tab:red", alpha=0.08, lw=0)
    ax1.set_title("tumbling.toml's plan under other floor friction (shaded: the planner says it fails)", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
