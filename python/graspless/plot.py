"""Matplotlib pictures of a plan, like those of ``gm render --svg``.

``plot_plan(plan, ax=None)`` draws a plan given as its JSON dict (the format of
``gm plan --out``, i.e. ``json.loads(plan.to_json())``): the environment, the
start and goal poses, the object's outline at every drawn step fading in from
start to goal, the fingers' paths and the regrasps, numbered. With ``step=i``
it draws that one step instead: the object, the finger disks and the contact
forces as arrows.

Matplotlib is optional (``pip install 'graspless[plot]'``) and imported only
when a picture is drawn. World frame: x right, y up, as in the plan.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_plan"]

Point = Tuple[float, float]

#: About how many steps the default stride draws (as in ``gm render``).
STEPS_DRAWN = 10

STATE_COLOURS = ["#2a9d8f", "#7b61c9", "#6a994e", "#e09f3e", "#577590", "#bc6c25"]
FINGER_FILL = "#f3e3bd"
FINGER_STROKE = "#8d6a2f"
REGRASP = "#d6336c"
FINGER_FORCE = "#e8590c"
ENVIRONMENT_FORCE = "#1864ab"
MUTED = "#6c757d"
GROUND = "#6f665a"
FILL_SHARE = 0.35


def _matplotlib() -> Any:
    try:
        import matplotlib.patches as patches
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("plotting a plan needs matplotlib: pip install 'graspless[plot]'") from e
    return patches


def _tint(colour: str, share: float) -> str:
    """``colour`` mixed with white, ``share`` of it kept."""
    rgb = [int(colour[i : i + 2], 16) for i in (1, 3, 5)]
    return "#" + "".join(f"{round(255 - (255 - c) * share):02x}" for c in rgb)


def _outline(vertices: Sequence[Sequence[float]], pose: Sequence[float]) -> List[Point]:
    """The object's outline at ``pose`` = [x, y, theta in degrees], world frame."""
    x, y, theta = pose
    s, c = math.sin(math.radians(theta)), math.cos(math.radians(theta))
    return [(x + c * vx - s * vy, y + s * vx + c * vy) for vx, vy in vertices]


def _drawn_steps(steps: Sequence[Mapping[str, Any]], stride: int) -> List[int]:
    """Every ``stride``-th step, the start, the last, regrasps and transitions."""
    last = len(steps) - 1
    return [
        i
        for i, s in enumerate(steps)
        if i % stride == 0 or i == last or s["kind"] in ("regrasp", "transition")
    ]


def _force_scale(plan: Mapping[str, Any]) -> float:
    """World length of an arrow per unit of force, as ``gm render`` picks it."""
    vertices = plan["scene"]["object"]["vertices"]
    size = max(math.dist(a, b) for a in vertices for b in vertices) or 1e-9
    largest = float(plan["scene"]["object"]["weight"])
    for s in plan["steps"]:
        for c in s["contacts"]:
            if c.get("force") is not None:
                largest = max(largest, math.hypot(*c["force"]))
    return 0.5 * size / largest


def _bounds(plan: Mapping[str, Any], force_scale: float) -> Tuple[Point, Point]:
    scene = plan["scene"]
    vertices = scene["object"]["vertices"]
    r = float(scene["fingers"]["radius"])
    pts = _outline(vertices, scene["start"]["pose"]) + _outline(vertices, scene["goal"]["pose"])
    for s in plan["steps"]:
        pts += _outline(vertices, s["pose"])
        for f in s["fingers"]:
            cx, cy = f["center"]
            pts += [(cx - r, cy - r), (cx + r, cy + r)]
        for c in s["contacts"]:
            if c.get("force") is not None:
                pts.append(
                    (
                        c["point"][0] + c["force"][0] * force_scale,
                        c["point"][1] + c["force"][1] * force_scale,
                    )
                )
    pts = [p for p in pts if all(map(math.isfinite, p))]
    lo = [min(p[0] for p in pts), min(p[1] for p in pts)]
    hi = [max(p[0] for p in pts), max(p[1] for p in pts)]
    size = max(math.dist(a, b) for a in vertices for b in vertices)
    pad = 0.06 * max(hi[0] - lo[0], hi[1] - lo[1], size) + (0.0 if plan["steps"] else 2 * r)
    return (lo[0] - pad, lo[1] - pad), (hi[0] + pad, hi[1] + pad)


def _state_colour(plan: Mapping[str, Any], state: str) -> str:
    names = [s["name"] for s in plan["scene"]["state"]]
    i = names.index(state) if state in names else 0
    return STATE_COLOURS[i % len(STATE_COLOURS)]


def _environment(ax: "Axes", patches: Any, plan: Mapping[str, Any], lo: Point, hi: Point) -> None:
    """Solid sides hatched, boundaries drawn; half-planes cover the bounds."""
    centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2)
    reach = (hi[0] - lo[0]) + (hi[1] - lo[1])
    for e in plan["scene"]["environment"]:
        if e.get("half_plane"):
            (px, py), (nx, ny) = e["half_plane"]["point"], e["half_plane"]["normal"]
            norm = math.hypot(nx, ny) or 1.0
            nx, ny = nx / norm, ny / norm
            tx, ty = -ny, nx
            off = (centre[0] - px) * nx + (centre[1] - py) * ny
            bx, by = centre[0] - nx * off, centre[1] - ny * off
            a = (bx - tx * reach, by - ty * reach)
            b = (bx + tx * reach, by + ty * reach)
            solid = [
                a,
                b,
                (b[0] - 2 * reach * nx, b[1] - 2 * reach * ny),
                (a[0] - 2 * reach * nx, a[1] - 2 * reach * ny),
            ]
            ax.add_patch(
                patches.Polygon(
                    solid,
                    closed=True,
                    facecolor="#efebe4",
                    edgecolor="#c4baab",
                    hatch="///",
                    lw=0,
                    zorder=0,
                )
            )
            ax.plot([a[0], b[0]], [a[1], b[1]], color=GROUND, lw=1.5, zorder=1)
        if e.get("polygon"):
            ax.add_patch(
                patches.Polygon(
                    e["polygon"],
                    closed=True,
                    facecolor="#efebe4",
                    edgecolor=GROUND,
                    hatch="///",
                    lw=1.5,
                    zorder=0,
                )
            )


def _regrasp(ax: "Axes", patches: Any, old: Point, new: Point, r: float, number: int) -> None:
    """The finger's old place dashed, an arrow to the new place, the number."""
    ax.add_patch(patches.Circle(old, r, fill=False, edgecolor=REGRASP, ls="--", lw=1.2, zorder=4))
    dx, dy = new[0] - old[0], new[1] - old[1]
    length = math.hypot(dx, dy)
    if length > 2 * r:
        ux, uy = dx / length, dy / length
        ax.annotate(
            "",
            xy=(new[0] - ux * r, new[1] - uy * r),
            xytext=(old[0] + ux * r, old[1] + uy * r),
            arrowprops=dict(arrowstyle="-|>", color=REGRASP, lw=1.4, shrinkA=0, shrinkB=0),
            zorder=5,
        )
    ax.annotate(
        str(number),
        ((old[0] + new[0]) / 2, (old[1] + new[1]) / 2),
        color="white",
        fontsize=8,
        fontweight="bold",
        ha="center",
        va="center",
        bbox=dict(boxstyle="circle,pad=0.25", fc=REGRASP, ec="none"),
        zorder=6,
    )


def _step(
    ax: "Axes", patches: Any, plan: Mapping[str, Any], i: int, force_scale: float, regrasp_no: int
) -> None:
    """Step ``i``: object, centroid, fingers, forces, and a regrasp's move."""
    s = plan["steps"][i]
    vertices = plan["scene"]["object"]["vertices"]
    r = float(plan["scene"]["fingers"]["radius"])
    colour = _state_colour(plan, s["state"])
    ax.add_patch(
        patches.Polygon(
            _outline(vertices, s["pose"]),
            closed=True,
            facecolor=_tint(colour, FILL_SHARE),
            edgecolor=colour,
            lw=1.8,
            zorder=3,
        )
    )
    ax.plot(*s["centroid"], marker="+", color="#212529", ms=7, zorder=4)
    moved = s.get("finger_moved") if s["kind"] == "regrasp" else None
    if moved is not None and i > 0:
        old = plan["steps"][i - 1]["fingers"][moved]["center"]
        _regrasp(ax, patches, tuple(old), tuple(s["fingers"][moved]["center"]), r, regrasp_no)
    for f, finger in enumerate(s["fingers"]):
        fill, edge = (_tint(REGRASP, 0.3), REGRASP) if f == moved else (FINGER_FILL, FINGER_STROKE)
        ax.add_patch(
            patches.Circle(finger["center"], r, facecolor=fill, edgecolor=edge, lw=1.3, zorder=4)
        )
        ax.annotate(
            str(f), finger["center"], color=edge, ha="center", va="center", fontsize=9, zorder=5
        )
    for c in s["contacts"]:
        if c.get("force") is None:
            continue
        colour = FINGER_FORCE if c["kind"] == "finger" else ENVIRONMENT_FORCE
        (px, py), (fx, fy) = c["point"], c["force"]
        ax.annotate(
            "",
            xy=(px + fx * force_scale, py + fy * force_scale),
            xytext=(px, py),
            arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.8, shrinkA=0, shrinkB=0),
            zorder=6,
        )


def plot_plan(
    plan: Mapping[str, Any],
    ax: Optional["Axes"] = None,
    *,
    step: Optional[int] = None,
    stride: Optional[int] = None,
) -> "Axes":
    """Draws ``plan`` (its JSON dict) into ``ax`` (a new figure's axes if None).

    Without ``step`` the overview: every ``stride``-th step's outline (and
    always the start, the last step, regrasps and transitions; the default
    stride draws about ten), the fingers' paths and the regrasps. With
    ``step=i``, step ``i`` with its finger disks and force arrows. A plan
    without steps shows the start and goal poses, with the reason in the title.
    Returns the axes.
    """
    patches = _matplotlib()
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(9, 5))
    assert ax is not None
    scene = plan["scene"]
    steps = plan["steps"]
    vertices = scene["object"]["vertices"]
    r = float(scene["fingers"]["radius"])
    force_scale = _force_scale(plan)
    lo, hi = _bounds(plan, force_scale)
    regrasp_no: Dict[int, int] = {}
    for i, s in enumerate(steps):
        if s["kind"] == "regrasp":
            regrasp_no[i] = len(regrasp_no) + 1

    _environment(ax, patches, plan, lo, hi)
    for name in ("start", "goal"):
        outline = _outline(vertices, scene[name]["pose"])
        ax.add_patch(
            patches.Polygon(
                outline, closed=True, fill=False, edgecolor=MUTED, ls="--", lw=1, zorder=2
            )
        )
        top = max(p[1] for p in outline)
        cx = sum(p[0] for p in outline) / len(outline)
        ax.annotate(
            name,
            (cx, top),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            va="bottom",
            color=MUTED,
            fontsize=8,
        )

    summary = plan["summary"]
    if plan["status"] != "found":
        ax.set_title(
            f"{plan['status']}: {plan.get('reason') or ''}", fontsize=10, color="#c92a2a", wrap=True
        )
    elif step is not None:
        s = steps[step]
        d = "-" if s.get("d") is None else f"{s['d']:.3f}"
        what = s["kind"]
        if what == "regrasp":
            what = f"regrasp {regrasp_no[step]} (finger {s['finger_moved']})"
        ax.set_title(f"step {step} · {what} · {s['state']} · d {d}", fontsize=10)
        _step(ax, patches, plan, step, force_scale, regrasp_no.get(step, 0))
    else:
        moves = max(len(steps) - 1, 0)
        stride = max(1, stride if stride is not None else -(-moves // STEPS_DRAWN))
        drawn = _drawn_steps(steps, stride)
        for f in range(int(scene["fingers"]["count"])):
            xs: List[float] = []
            ys: List[float] = []
            for i, s in enumerate(steps):
                if s["kind"] == "regrasp" and s.get("finger_moved") == f:
                    ax.plot(xs, ys, color=FINGER_STROKE, ls=":", lw=1, zorder=2)
                    xs, ys = [], []
                xs.append(s["fingers"][f]["center"][0])
                ys.append(s["fingers"][f]["center"][1])
            ax.plot(xs, ys, color=FINGER_STROKE, ls=":", lw=1, zorder=2)
        for n, i in enumerate(drawn):
            s = steps[i]
            alpha = 0.25 + 0.75 * n / max(len(drawn) - 1, 1)
            ax.add_patch(
                patches.Polygon(
                    _outline(vertices, s["pose"]),
                    closed=True,
                    fill=False,
                    edgecolor=_state_colour(plan, s["state"]),
                    lw=1.4,
                    alpha=alpha,
                    zorder=3,
                )
            )
        for finger in steps[-1]["fingers"]:
            ax.add_patch(
                patches.Circle(
                    finger["center"],
                    r,
                    facecolor=FINGER_FILL,
                    edgecolor=FINGER_STROKE,
                    alpha=0.6,
                    zorder=3,
                )
            )
        for i, no in regrasp_no.items():
            f = steps[i]["finger_moved"]
            _regrasp(
                ax,
                patches,
                tuple(steps[i - 1]["fingers"][f]["center"]),
                tuple(steps[i]["fingers"][f]["center"]),
                r,
                no,
            )
        regrasps = summary["regrasps"]
        ax.set_title(
            f"found · {regrasps} regrasp{'' if regrasps == 1 else 's'} · "
            f"{summary['steps']} steps · cost {summary['cost']:.2f}",
            fontsize=10,
        )
    handles = [
        patches.Patch(
            facecolor=_tint(_state_colour(plan, st["name"]), FILL_SHARE),
            edgecolor=_state_colour(plan, st["name"]),
            label=st["name"],
        )
        for st in scene["state"]
    ]
    if steps:
        handles.append(
            patches.Patch(facecolor=FINGER_FILL, edgecolor=FINGER_STROKE, label="finger")
        )
    if regrasp_no:
        handles.append(
            patches.Patch(facecolor=_tint(REGRASP, 0.3), edgecolor=REGRASP, label="regrasp")
        )
    if step is not None and steps:
        handles.append(patches.Patch(color=FINGER_FORCE, label="finger force"))
        handles.append(patches.Patch(color=ENVIRONMENT_FORCE, label="environment force"))
    ax.legend(
        handles=handles, loc="upper left", fontsize=8, frameon=False, ncol=min(len(handles), 4)
    )
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return ax
