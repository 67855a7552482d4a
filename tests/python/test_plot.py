"""graspless.plot: matplotlib pictures of a plan (skipped without matplotlib)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
from pathlib import Path
from types import ModuleType
from typing import Any, Dict

import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TUMBLING = REPO / "examples" / "tumbling.toml"
# A coarse lattice: the plan takes a second or two.
COARSE = ["fingers.spacing=0.5", "state.0.theta.step=-9"]


def load_plot() -> ModuleType:
    """plot.py from the source tree, so that it is tested with or without the wheel."""
    spec = importlib.util.spec_from_file_location(
        "graspless_plot", REPO / "python" / "graspless" / "plot.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def gm() -> str | None:
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for candidate in (target / "debug" / "gm", target / "release" / "gm"):
        if candidate.is_file():
            return str(candidate)
    return shutil.which("gm")


@pytest.fixture(scope="module")
def plan_json(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The coarse tumbling plan as JSON text, from the CLI (or the binding)."""
    exe = gm()
    if exe is not None:
        out = tmp_path_factory.mktemp("plan") / "plan.json"
        args = [exe, "plan", str(TUMBLING), "--quiet", "--out", str(out)]
        for s in COARSE:
            args += ["--set", s]
        subprocess.run(args, check=True, capture_output=True)
        return out.read_text()
    graspless = pytest.importorskip("graspless")
    if not hasattr(graspless, "plan"):
        pytest.skip("neither the gm CLI nor graspless.plan is available")
    return str(graspless.plan(graspless.Scene.from_toml(str(TUMBLING))).to_json())


def patches_of(ax: Any, kind: str) -> int:
    return sum(type(p).__name__ == kind for p in ax.patches)


def test_overview_draws_an_outline_per_drawn_step(plan_json: str) -> None:
    plot = load_plot()
    plan: Dict[str, Any] = json.loads(plan_json)
    assert plan["status"] == "found"
    ax = plot.plot_plan(plan, stride=2)
    steps = plan["steps"]
    drawn = [i for i in range(len(steps)) if i % 2 == 0 or i == len(steps) - 1]
    outlines = [p for p in ax.patches if type(p).__name__ == "Polygon" and not p.get_fill()]
    # The drawn steps' outlines, plus the start and goal poses.
    assert len(outlines) == len(drawn) + 2
    assert patches_of(ax, "Circle") == plan["scene"]["fingers"]["count"]
    assert "found" in ax.get_title()
    assert ax.get_aspect() == 1.0
    plt.close(ax.figure)


def test_a_step_shows_fingers_and_forces(plan_json: str) -> None:
    plot = load_plot()
    plan = json.loads(plan_json)
    fig, ax = plt.subplots()
    assert plot.plot_plan(plan, ax=ax, step=3) is ax
    assert patches_of(ax, "Circle") == plan["scene"]["fingers"]["count"]
    forces = [c for c in plan["steps"][3]["contacts"] if c.get("force") is not None]
    arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == len(forces) > 0
    assert ax.get_title().startswith("step 3 · displace")
    fig.savefig(Path(os.devnull), format="png")
    plt.close(fig)


def test_no_plan_shows_start_goal_and_reason(plan_json: str) -> None:
    plot = load_plot()
    plan = json.loads(plan_json)
    plan.update(status="no_path", reason="no luck", steps=[])
    ax = plot.plot_plan(plan)
    assert ax.get_title() == "no_path: no luck"
    assert patches_of(ax, "Circle") == 0
    plt.close(ax.figure)


def test_plan_plot_and_to_svg(plan_json: str) -> None:
    graspless = pytest.importorskip("graspless")
    plan = graspless.Plan.from_json(plan_json)
    ax = plan.plot()
    assert ax.patches
    plt.close(ax.figure)
    fig, ax = plt.subplots()
    assert plan.plot(ax, step=2) is ax
    plt.close(fig)
    svg = plan.to_svg(stride=5)
    assert svg.lstrip().startswith("<svg") and svg.rstrip().endswith("</svg>")
