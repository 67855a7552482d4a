"""graspless.plot: matplotlib pictures of a plan's figure data (skipped without matplotlib)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
from pathlib import Path
from types import ModuleType
from typing import Any, Dict, List, Optional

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
    if os.environ.get("GM"):
        return os.environ["GM"]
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


def gm_figure(plan_json: str, tmp_path: Path, stride: Optional[int] = None) -> Dict[str, Any]:
    """`gm render --figure` of the plan."""
    exe = gm()
    if exe is None:
        pytest.skip("no gm binary: build it with `cargo build -p gm-cli` or set GM")
    plan, out = tmp_path / "plan.json", tmp_path / "figure.json"
    plan.write_text(plan_json)
    args = [exe, "render", str(plan), "--figure", str(out)]
    if stride is not None:
        args += ["--stride", str(stride)]
    subprocess.run(args, check=True, capture_output=True)
    figure: Dict[str, Any] = json.loads(out.read_text())
    return figure


def figure_of(plan_json: str, tmp_path: Path, stride: Optional[int] = None) -> Dict[str, Any]:
    """The plan's figure data, from the CLI or else the binding."""
    if gm() is not None:
        return gm_figure(plan_json, tmp_path, stride)
    graspless = pytest.importorskip("graspless")
    figure: Dict[str, Any] = graspless.Plan.from_json(plan_json).figure(stride)
    return figure


def patches_of(ax: Any, kind: str) -> int:
    return sum(type(p).__name__ == kind for p in ax.patches)


def outlines_of(ax: Any) -> List[Any]:
    return [p for p in ax.patches if type(p).__name__ == "Polygon" and not p.get_fill()]


def test_overview_draws_an_outline_per_drawn_step(plan_json: str, tmp_path: Path) -> None:
    plot = load_plot()
    plan: Dict[str, Any] = json.loads(plan_json)
    assert plan["status"] == "found"
    figure = figure_of(plan_json, tmp_path, stride=2)
    steps = plan["steps"]
    drawn = [i for i in range(len(steps)) if i % 2 == 0 or i == len(steps) - 1]
    assert figure["drawn"] == drawn
    ax = plot.plot_figure(figure)
    # The drawn steps' outlines, plus the start and goal poses.
    outlines = outlines_of(ax)
    assert len(outlines) == len(drawn) + 2
    assert patches_of(ax, "Circle") == plan["scene"]["fingers"]["count"]
    assert ax.get_title() == figure["heading"]
    assert "found" in ax.get_title()
    assert ax.get_aspect() == 1.0
    lo, hi = figure["bounds"]["lo"], figure["bounds"]["hi"]
    assert ax.get_xlim() == (lo[0], hi[0]) and ax.get_ylim() == (lo[1], hi[1])
    plt.close(ax.figure)


def test_a_step_shows_fingers_and_forces(plan_json: str, tmp_path: Path) -> None:
    plot = load_plot()
    plan = json.loads(plan_json)
    figure = figure_of(plan_json, tmp_path)
    fig, ax = plt.subplots()
    assert plot.plot_figure(figure, ax=ax, step=3) is ax
    assert patches_of(ax, "Circle") == plan["scene"]["fingers"]["count"]
    forces = [c for c in plan["steps"][3]["contacts"] if c.get("force") is not None]
    arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == len(forces) == len(figure["steps"][3]["forces"]) > 0
    # Each arrow runs from its contact point to the figure's tip.
    for arrow, force in zip(arrows, figure["steps"][3]["forces"]):
        assert tuple(arrow.xy) == tuple(force["to"])
        assert tuple(arrow.xyann) == tuple(force["from"])
    assert ax.get_title().startswith("step 3 · displace")
    assert ax.get_title() == figure["steps"][3]["title"]
    fig.savefig(Path(os.devnull), format="png")
    plt.close(fig)


def test_no_plan_shows_start_goal_and_reason(plan_json: str, tmp_path: Path) -> None:
    plot = load_plot()
    plan = json.loads(plan_json)
    plan.update(status="no_path", reason="no luck", steps=[])
    plan["summary"]["cost"] = None
    figure = figure_of(json.dumps(plan), tmp_path)
    assert figure["drawn"] == [] and figure["steps"] == []
    ax = plot.plot_figure(figure)
    assert ax.get_title() == "no_path: no luck"
    assert patches_of(ax, "Circle") == 0
    assert len(outlines_of(ax)) == 2
    plt.close(ax.figure)


def test_no_path_draws_the_poses_the_start_reached(tmp_path: Path) -> None:
    # The composite scene on the coarser finger lattice has no path; its plan
    # keeps the poses the start reached, and the plot draws them and the
    # furthest beside start and goal.
    exe = gm()
    scene = REPO / "examples" / "slide-tumble-slide.toml"
    if exe is not None:
        out = tmp_path / "no-path.json"
        run = subprocess.run(
            [exe, "plan", str(scene), "--quiet", "--set", "fingers.spacing=0.25", "--out", str(out)],
            capture_output=True,
        )
        assert run.returncode == 5, run.stderr
        plan_json = out.read_text()
    else:
        graspless = pytest.importorskip("graspless")
        d = graspless.Scene.from_toml(str(scene)).to_dict()
        d["fingers"]["spacing"] = 0.25
        plan_json = graspless.plan(graspless.Scene.from_dict(d)).to_json()
    figure = figure_of(plan_json, tmp_path)
    reached = json.loads(plan_json)["reached"]
    samples = sum(len(s["poses"]) for s in reached["states"])
    assert len(figure["outlines"]) == samples + 1
    plot = load_plot()
    ax = plot.plot_figure(figure)
    assert len(outlines_of(ax)) == 2 + samples + 1
    labels = [t.get_text() for t in ax.texts]
    assert "furthest reached" in labels
    plt.close(ax.figure)


def test_the_bounds_keep_the_aspect_clamp(plan_json: str, tmp_path: Path) -> None:
    figure = figure_of(plan_json, tmp_path)
    lo, hi = figure["bounds"]["lo"], figure["bounds"]["hi"]
    aspect = (hi[0] - lo[0]) / (hi[1] - lo[1])
    assert 1 / 1.2 - 1e-9 <= aspect <= 4 + 1e-9


@pytest.mark.parametrize("stride", [None, 1, 3])
def test_plan_figure_is_gm_render_figure(plan_json: str, tmp_path: Path, stride: Optional[int]) -> None:
    graspless = pytest.importorskip("graspless")
    ours = graspless.Plan.from_json(plan_json).figure(stride)
    theirs = gm_figure(plan_json, tmp_path, stride)
    # gm render titles the picture with the plan file's name.
    assert theirs.pop("title") == "plan.json"
    assert ours.pop("title").startswith("states ")
    assert ours == theirs
    assert ours["stride"] == (stride or ours["stride"])


def test_plan_plot_draws_the_figure(plan_json: str) -> None:
    graspless = pytest.importorskip("graspless")
    plan = graspless.Plan.from_json(plan_json)
    figure = plan.figure(stride=4)
    ax = plan.plot(stride=4)
    outlines = outlines_of(ax)[2:]  # after the start and goal poses
    assert len(outlines) == len(figure["drawn"])
    for patch, i, alpha in zip(outlines, figure["drawn"], figure["opacity"]):
        s = figure["steps"][i]
        assert [tuple(p) for p in patch.get_xy()[:-1]] == [tuple(p) for p in s["outline"]]
        assert matplotlib.colors.to_hex(patch.get_edgecolor()) == s["colour"]["stroke"]
        assert patch.get_alpha() == alpha
    lo, hi = figure["bounds"]["lo"], figure["bounds"]["hi"]
    assert ax.get_xlim() == (lo[0], hi[0]) and ax.get_ylim() == (lo[1], hi[1])
    plt.close(ax.figure)
    fig, ax = plt.subplots()
    assert plan.plot(ax, step=2) is ax
    assert ax.get_title() == figure["steps"][2]["title"]
    plt.close(fig)
    svg = plan.to_svg(stride=5)
    assert svg.lstrip().startswith("<svg") and svg.rstrip().endswith("</svg>")
    assert svg.count('class="outline"') == len(plan.figure(stride=5)["drawn"])


def test_a_non_convex_object_and_ground_are_drawn_as_they_are(tmp_path: Path) -> None:
    """The U-channel and its stepped ground: every vertex, no convex hull."""
    exe = gm()
    if exe is None:
        pytest.skip("no gm binary: build it with `cargo build -p gm-cli` or set GM")
    out = tmp_path / "plan.json"
    scene = REPO / "examples" / "u-channel.toml"
    subprocess.run([exe, "plan", str(scene), "--quiet", "--out", str(out)], check=True, capture_output=True)
    plan_json = out.read_text()
    plot = load_plot()
    ax = plot.plot_figure(figure_of(plan_json, tmp_path))

    def area(xy: Any) -> float:
        pts = [tuple(p) for p in xy]
        if pts[0] == pts[-1]:
            pts = pts[:-1]
        return 0.5 * sum(a[0] * b[1] - a[1] * b[0] for a, b in zip(pts, pts[1:] + pts[:1]))

    # The overview's outlines: 2 x 1.2 less its 1.2 x 0.8 inside is 1.44 (its
    # hull would be 2.4), with all eight vertices.
    outlines = outlines_of(ax)
    assert outlines
    for p in outlines:
        assert abs(abs(area(p.get_xy())) - 1.44) < 1e-9
        assert len({tuple(v) for v in p.get_xy()}) == 8
    # The ground as given, its reflex corner at the riser's foot kept: 16 x 1
    # and 8 x 0.6 is 20.8 (its hull: 23.2).
    filled = [p for p in ax.patches if type(p).__name__ == "Polygon" and p.get_fill()]
    assert [round(abs(area(p.get_xy())), 9) for p in filled] == [20.8]
    plt.close(ax.figure)
