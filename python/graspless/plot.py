"""Matplotlib pictures of a plan, like those of ``gm render --svg``.

``plot_figure(figure, ax=None)`` draws a plan's figure data: the dict of
``Plan.figure()``, or the JSON that ``gm render PLAN --figure OUT`` writes. The
figure decides everything (bounds, the steps drawn, the force scale, colours,
captions and the geometry in world coordinates); this module only draws it.

Without ``step`` it draws the overview: the environment, the start and goal
poses, the object's outline at every drawn step fading in from start to goal,
the fingers' paths and the regrasps, numbered. With ``step=i`` it draws that
one step instead: the object, the finger disks and the contact forces as
arrows.

Matplotlib is optional (``pip install 'graspless[plot]'``) and imported only
when a picture is drawn. World frame: x right, y up, as in the plan.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, List, Mapping, Optional

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_figure", "plot_robust_margins"]


def _matplotlib() -> Any:
    try:
        import matplotlib.patches as patches
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("plotting a plan needs matplotlib: pip install 'graspless[plot]'") from e
    return patches


def _environment(ax: "Axes", patches: Any, figure: Mapping[str, Any]) -> None:
    """Solid sides hatched, boundaries drawn (half-planes come clipped to the bounds)."""
    colours = figure["colours"]
    env = colours["environment"]
    for shape in figure["environment"]:
        if shape["kind"] == "half_plane":
            if shape["polygon"]:
                ax.add_patch(
                    patches.Polygon(
                        shape["polygon"],
                        closed=True,
                        facecolor=env["fill"],
                        edgecolor=colours["hatch"],
                        hatch="///",
                        lw=0,
                        zorder=0,
                    )
                )
            if shape["boundary"] is not None:
                (x1, y1), (x2, y2) = shape["boundary"]
                ax.plot([x1, x2], [y1, y2], color=env["stroke"], lw=1.5, zorder=1)
        else:
            ax.add_patch(
                patches.Polygon(
                    shape["polygon"],
                    closed=True,
                    facecolor=env["fill"],
                    edgecolor=env["stroke"],
                    hatch="///",
                    lw=1.5,
                    zorder=0,
                )
            )


def _regrasp(ax: "Axes", patches: Any, move: Mapping[str, Any], r: float) -> None:
    """The finger's old place dashed, an arrow to the new place, the number."""
    old, new, colour = move["old"], move["new"], move["colour"]
    ax.add_patch(patches.Circle(old, r, fill=False, edgecolor=colour, ls="--", lw=1.2, zorder=4))
    dx, dy = new[0] - old[0], new[1] - old[1]
    length = (dx * dx + dy * dy) ** 0.5
    if length > 2 * r:
        ux, uy = dx / length, dy / length
        ax.annotate(
            "",
            xy=(new[0] - ux * r, new[1] - uy * r),
            xytext=(old[0] + ux * r, old[1] + uy * r),
            arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.4, shrinkA=0, shrinkB=0),
            zorder=5,
        )
    ax.annotate(
        str(move["number"]),
        ((old[0] + new[0]) / 2, (old[1] + new[1]) / 2),
        color="white",
        fontsize=8,
        fontweight="bold",
        ha="center",
        va="center",
        bbox=dict(boxstyle="circle,pad=0.25", fc=colour, ec="none"),
        zorder=6,
    )


def _finger_move(ax: "Axes", patches: Any, move: Mapping[str, Any], r: float) -> None:
    """A sliding or rolling finger: its old place dashed and its centre's path with an arrow."""
    old, path, colour = move["old"], move["path"], move["colour"]
    ax.add_patch(patches.Circle(old, r, fill=False, edgecolor=colour, ls=":", lw=1.1, zorder=4))
    xs, ys = [p[0] for p in path], [p[1] for p in path]
    ax.plot(xs, ys, color=colour, lw=1.4, zorder=5)
    if len(path) >= 2:
        ax.annotate(
            "",
            xy=tuple(path[-1]),
            xytext=tuple(path[-2]),
            arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.4, shrinkA=0, shrinkB=0),
            zorder=5,
        )


def _step(ax: "Axes", patches: Any, figure: Mapping[str, Any], s: Mapping[str, Any]) -> None:
    """One step: object, centroid, fingers, forces, and a regrasp's move."""
    ax.add_patch(
        patches.Polygon(
            s["outline"],
            closed=True,
            facecolor=s["colour"]["fill"],
            edgecolor=s["colour"]["stroke"],
            lw=1.8,
            zorder=3,
        )
    )
    ax.plot(*s["centroid"], marker="+", color=figure["colours"]["ink"], ms=7, zorder=4)
    if s["regrasp"] is not None:
        _regrasp(ax, patches, s["regrasp"], float(figure["finger_radius"]))
    if s.get("finger_move") is not None:
        _finger_move(ax, patches, s["finger_move"], float(figure["finger_radius"]))
    for disk in s["fingers"]:
        ax.add_patch(
            patches.Circle(
                disk["centre"],
                disk["radius"],
                facecolor=disk["fill"],
                edgecolor=disk["stroke"],
                lw=1.3,
                zorder=4,
            )
        )
        ax.annotate(
            str(disk["finger"]),
            disk["centre"],
            color=disk["stroke"],
            ha="center",
            va="center",
            fontsize=9,
            zorder=5,
        )
    for arrow in s["forces"]:
        ax.annotate(
            "",
            xy=tuple(arrow["to"]),
            xytext=tuple(arrow["from"]),
            arrowprops=dict(arrowstyle="-|>", color=arrow["colour"], lw=1.8, shrinkA=0, shrinkB=0),
            zorder=6,
        )


def _overview(ax: "Axes", patches: Any, figure: Mapping[str, Any]) -> None:
    """Finger paths, each drawn step's outline fading in, the goal's fingers, the regrasps."""
    steps = figure["steps"]
    colours = figure["colours"]
    for paths in figure["finger_paths"]:
        for path in paths:
            ax.plot(
                [p[0] for p in path],
                [p[1] for p in path],
                color=colours["finger"]["stroke"],
                ls=":",
                lw=1,
                zorder=2,
            )
    for i, alpha in zip(figure["drawn"], figure["opacity"]):
        s = steps[i]
        ax.add_patch(
            patches.Polygon(
                s["outline"],
                closed=True,
                fill=False,
                edgecolor=s["colour"]["stroke"],
                lw=1.4,
                alpha=alpha,
                zorder=3,
            )
        )
    if steps:
        for disk in steps[-1]["fingers"]:
            ax.add_patch(
                patches.Circle(
                    disk["centre"],
                    disk["radius"],
                    facecolor=colours["finger"]["fill"],
                    edgecolor=colours["finger"]["stroke"],
                    alpha=0.6,
                    zorder=3,
                )
            )
    for s in steps:
        if s["regrasp"] is not None:
            _regrasp(ax, patches, s["regrasp"], float(figure["finger_radius"]))
        if s.get("finger_move") is not None:
            _finger_move(ax, patches, s["finger_move"], float(figure["finger_radius"]))


def plot_figure(
    figure: Mapping[str, Any],
    ax: Optional["Axes"] = None,
    *,
    step: Optional[int] = None,
) -> "Axes":
    """Draws ``figure`` (the dict of ``Plan.figure()``) into ``ax`` (a new figure's axes if None).

    Without ``step`` the overview of the figure's drawn steps, the fingers'
    paths and the regrasps; with ``step=i``, step ``i`` with its finger disks
    and force arrows. A plan without steps shows the start and goal poses, with
    the reason in the title. Returns the axes.
    """
    patches = _matplotlib()
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(9, 5))
    assert ax is not None
    colours = figure["colours"]
    muted = colours["muted"]

    _environment(ax, patches, figure)
    for pose in figure["poses"]:
        ax.add_patch(
            patches.Polygon(
                pose["outline"], closed=True, fill=False, edgecolor=muted, ls="--", lw=1, zorder=2
            )
        )
        ax.annotate(
            pose["name"],
            tuple(pose["label_at"]),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            va="bottom",
            color=muted,
            fontsize=8,
        )

    # Extra outlines: the poses the start reached when there is no path, the
    # furthest of them bolder and labelled.
    for extra in figure.get("outlines", []):
        ax.add_patch(
            patches.Polygon(
                extra["outline"],
                closed=True,
                fill=False,
                edgecolor=extra["stroke"],
                lw=2.4 if extra["emphasis"] else 1.0,
                alpha=1.0 if extra["emphasis"] else 0.6,
                zorder=2,
            )
        )
        if extra["name"]:
            ax.annotate(
                extra["name"],
                tuple(extra["label_at"]),
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                va="bottom",
                color=extra["stroke"],
                fontsize=8,
            )

    kinds = ["state", "finger"]
    if figure["status"] != "found":
        ax.set_title(figure["heading"], fontsize=10, color=colours["status"], wrap=True)
    elif step is not None:
        s = figure["steps"][step]
        ax.set_title(s["title"], fontsize=10)
        _step(ax, patches, figure, s)
        kinds += ["force", "scale"]
    else:
        ax.set_title(figure["heading"], fontsize=10)
        _overview(ax, patches, figure)

    handles: List[Any] = []
    for entry in figure["legend"]:
        if entry["kind"] not in kinds:
            continue
        if entry["kind"] in ("state", "finger"):
            handles.append(
                patches.Patch(
                    facecolor=entry["fill"], edgecolor=entry["stroke"], label=entry["label"]
                )
            )
        else:
            handles.append(patches.Patch(color=entry["colour"], label=entry["label"]))
    ax.legend(
        handles=handles, loc="upper left", fontsize=8, frameon=False, ncol=max(1, min(len(handles), 4))
    )
    (x0, y0), (x1, y1) = figure["bounds"]["lo"], figure["bounds"]["hi"]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return ax


def plot_robust_margins(
    plan: Any,
    mus: List[float],
    ax: Optional["Axes"] = None,
    overrides: Optional[Mapping[str, Any]] = None,
) -> "Axes":
    """Draws the worst margin d of each step of ``plan`` over μ_env.

    For every value in ``mus`` the plan is certified at that μ_env (with
    ``overrides`` for the other parameters, as in ``Plan.certify``); one line
    per step gives its worst d, and a dashed line d_min. Steps whose line
    falls below d_min fail at those μ.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    certs = []
    for mu in mus:
        o = dict(overrides or {})
        o["friction.environment"] = mu
        certs.append(plan.certify(o))
    steps = len(certs[0]["steps"]) if certs else 0
    nan = float("nan")
    for i in range(steps):
        d = [c["steps"][i]["d_worst"] for c in certs]
        ax.plot(mus, [nan if v is None else v for v in d], lw=0.8, alpha=0.7)
    if certs:
        ax.axhline(certs[0]["d_min"], ls="--", color="black", lw=1.0, label="d_min")
    ax.set_xlabel("μ environment")
    ax.set_ylabel("worst d of each step")
    ax.legend()
    return ax
