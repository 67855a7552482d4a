"""Executing a plan in a physics engine (MuJoCo): does it work when run?

``simulate(plan)`` builds a MuJoCo model of the plan's own scene, drives the
finger disks along the plan's trajectory (``Plan.trajectory``) with stiff
position actuators and measures where the object goes. It returns a
:class:`Simulation`: per phase the object's pose error against the plan, the
contact forces against the plan's, ``success`` by the fixed rule below, and for
a plan that fails the first phase that strays with its mechanical cause.

The model (the README's "Executing a plan in MuJoCo" describes it in full):

- The scene's plane is MuJoCo's x-z plane (scene y is MuJoCo z), gravity
  ``-z`` with g = 9.81, so a body of mass ``weight / g`` weighs ``weight`` and
  forces come out in the scene's unit.
- The object is one body, a prism of depth ``size`` (the largest vertex
  distance from the centroid) along MuJoCo y, every convex piece of its polygon
  one mesh geom, on three joints: slide x, slide z and a hinge about -y, so
  that the joint values are the plan's pose (x, y, θ) exactly. Its mass comes
  from the weight, its inertia from the polygon (uniform density).
- Half-planes are MuJoCo planes, polygons one fixed mesh prism per convex
  piece.
- Each finger is a cylinder of the finger radius (mass: the object's, gravity
  compensated) on slide x, slide z and a hinge, each driven by a position
  actuator of stiffness ``kp = 1000 weight / size`` (``kp r²`` for the hinge),
  critical damping, and a 20 ms first-order filter on its target. A finger
  that pushes with the plan's force f is commanded to its planned centre plus
  f / kp, into the object, and its hinge to the object's angle (a finger fixed
  on the object turns with it) less the contact torque over the hinge's
  stiffness: the springs then push with f when the disk sits where the plan
  puts it. Nothing is teleported after the start.
- Every contact pair is listed with the scene's friction (object-environment
  μ_env, object-finger μ_fingers, finger-environment μ_env, finger-finger
  μ_fingers), ``condim`` 3, elliptic cones, ``impratio`` 10, stiff contacts
  (``solref`` 4 ms, ``solimp`` 0.99-0.999), 10 noslip iterations (no creep
  at sticking contacts), timestep 2 ms.

The speed is quasi-static: a run of consecutive displacements is one motion with
a smoothstep time law over the whole run, any other phase one of its own, each
long enough that the longest path of an object vertex or finger centre,
travelled that way (peak acceleration 6 L / T²), never accelerates by more than
1 % of g: inertial forces stay below 1 % of the weight. Every phase lasts at
least ``MIN_PHASE`` seconds, so that changes of force settle.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._graspless import Plan

__all__ = ["simulate", "Simulation", "PhaseReport", "mjcf", "plan_holds", "convex_pieces"]

GRAVITY = 9.81
#: Success: the object ends within this fraction of its size of the goal ...
FINAL_POSITION_TOLERANCE = 0.05
#: ... and this many degrees,
FINAL_ANGLE_TOLERANCE = 5.0
#: and never strays more than this fraction of its size from the planned path ...
POSITION_TOLERANCE = 0.10
#: ... or this many degrees.
ANGLE_TOLERANCE = 10.0
#: Largest acceleration of any point, as a fraction of g (quasi-static speed).
ACCELERATION_FRACTION = 0.01
#: Shortest phase, seconds.
MIN_PHASE = 0.3
#: Finger stiffness per axis, in weight / size.
STIFFNESS = 1000.0
#: MuJoCo's timestep, seconds.
TIMESTEP = 0.002
#: Contact time constant (MuJoCo solref), seconds: two timesteps, the stiffest MuJoCo advises.
SOLREF = 0.004
#: Contact impedance (MuJoCo solimp): stiff, for penetrations of about 1e-5 of the size.
SOLIMP = "0.99 0.999 0.001"
#: Noslip iterations: no creep at contacts that should stick.
NOSLIP = 10
#: Control updates (the commanded finger positions) every this many steps.
CONTROL_EVERY = 10
#: Time constant of the actuators' first-order filters on the commanded positions, seconds: it
#: smooths the staircase of control updates, whose steps would otherwise kick the contact forces.
FILTER = 0.02
#: Indicators of a cause: a slip or lift-off beyond this fraction of the size.
SLIP_FRACTION = 0.02
#: A finger meant to touch that touches nothing for this long has lost contact.
LOST_CONTACT_TIME = 0.05
#: Samples per phase of the phases where a finger moves by itself (regrasps, finger slides, rolls).
FINE_SAMPLES = 64
#: Settling at the start: forces ramp from 0 over this time, then hold as long again.
SETTLE = 0.5


# --------------------------------------------------------------------------
# Polygons


def _area2(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _polygon_moments(p: np.ndarray) -> Tuple[float, np.ndarray, np.ndarray]:
    """Area, centroid and the second moments [Σx², Σy², Σxy] per unit density about the centroid."""
    x, y = p[:, 0], p[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = cross.sum() / 2.0
    cx = ((x + x1) * cross).sum() / (6.0 * area)
    cy = ((y + y1) * cross).sum() / (6.0 * area)
    ixx = ((x * x + x * x1 + x1 * x1) * cross).sum() / 12.0  # ∫x² dA about the origin
    iyy = ((y * y + y * y1 + y1 * y1) * cross).sum() / 12.0
    ixy = ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * cross).sum() / 24.0
    return (
        float(area),
        np.array([cx, cy]),
        np.array([ixx - area * cx * cx, iyy - area * cy * cy, ixy - area * cx * cy]),
    )


def _convex(p: np.ndarray) -> bool:
    n = len(p)
    for i in range(n):
        a, b, c = p[i], p[(i + 1) % n], p[(i + 2) % n]
        if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) < -1e-12:
            return False
    return True


def convex_pieces(polygon: Union[Sequence[Sequence[float]], np.ndarray]) -> List[np.ndarray]:
    """Convex pieces of a simple counter-clockwise polygon: ear clipping, then Hertel-Mehlhorn.

    The planner does the same in Rust (``polygon.rs``, parry's ear clipping and
    a Hertel-Mehlhorn merge) but does not expose it to Python, and MuJoCo takes
    convex meshes only; so this small version lives here, for the few vertices
    of a scene's polygons.
    """
    p = np.asarray(polygon, dtype=float)
    if _area2(p) < 0:
        p = p[::-1]
    if _convex(p):
        return [p]
    idx = list(range(len(p)))
    triangles: List[List[int]] = []
    guard = 0
    while len(idx) > 3 and guard < 10000:
        guard += 1
        n = len(idx)
        for k in range(n):
            i, j, l = idx[(k - 1) % n], idx[k], idx[(k + 1) % n]
            a, b, c = p[i], p[j], p[l]
            if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 1e-12:
                continue  # reflex or flat
            inside = False
            for m in idx:
                if m in (i, j, l):
                    continue
                q = p[m]
                d1 = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])
                d2 = (c[0] - b[0]) * (q[1] - b[1]) - (c[1] - b[1]) * (q[0] - b[0])
                d3 = (a[0] - c[0]) * (q[1] - c[1]) - (a[1] - c[1]) * (q[0] - c[0])
                if d1 >= -1e-12 and d2 >= -1e-12 and d3 >= -1e-12:
                    inside = True
                    break
            if not inside:
                triangles.append([i, j, l])
                idx.pop(k)
                break
        else:
            raise ValueError("polygon: ear clipping found no ear (not a simple polygon?)")
    triangles.append(idx)
    # Hertel-Mehlhorn: merge pieces across a shared diagonal while the union stays convex.
    pieces = [list(t) for t in triangles]
    merged = True
    while merged:
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                union = _merge(pieces[a], pieces[b])
                if union is not None and _convex(p[union]):
                    pieces[a] = union
                    pieces.pop(b)
                    merged = True
                    break
            if merged:
                break
    return [p[piece] for piece in pieces]


def _merge(a: List[int], b: List[int]) -> Optional[List[int]]:
    """Two counter-clockwise index cycles sharing an edge, joined along it."""
    for i in range(len(a)):
        u, v = a[i], a[(i + 1) % len(a)]
        for j in range(len(b)):
            if b[j] == v and b[(j + 1) % len(b)] == u:
                # a: ... u v ...; b: ... v u ...: walk a up to u, then b from u round to v.
                out = a[: i + 1]
                k = (j + 2) % len(b)
                while b[k] != v:
                    out.append(b[k])
                    k = (k + 1) % len(b)
                out.extend(a[i + 1 :])
                return out
    return None


# --------------------------------------------------------------------------
# The model


def _fmt(values: Sequence[float]) -> str:
    return " ".join(f"{float(v):.10g}" for v in values)


def _prism(points: np.ndarray, depth: float) -> str:
    """The vertices of a prism over a polygon of scene points, along MuJoCo y."""
    out: List[float] = []
    for x, y in points:
        out += [x, -depth / 2, y, x, depth / 2, y]
    return _fmt(out)


@dataclass
class _Model:
    xml: str
    object_geoms: List[str]
    finger_geoms: List[str]
    env_geoms: List[Tuple[str, str]]  # (geom, element name)
    kp: float
    kv: float
    kp_turn: float
    kv_turn: float


def _build(scene: Mapping[str, Any], mu_env: float, mu_fingers: float, removed: Sequence[int] = ()) -> _Model:
    obj = np.asarray(scene["object"]["vertices"], dtype=float)
    weight = float(scene["object"]["weight"])
    fingers = scene["fingers"]
    count = int(fingers["count"])
    radius = float(fingers["radius"])
    area, centroid, moments = _polygon_moments(obj)
    size = float(np.max(np.linalg.norm(obj - centroid, axis=1)))
    depth = size
    mass = weight / GRAVITY
    rho = mass / area
    sxx, syy, sxy = moments * rho  # ∫x² dm, ∫y² dm, ∫xy dm about the centroid (scene frame)
    lat = mass * depth * depth / 12.0
    # MuJoCo frame: X = scene x, Y = depth, Z = scene y.
    inertia = [syy + lat, sxx + syy, sxx + lat, 0.0, -sxy, 0.0]  # Ixx Iyy Izz Ixy Ixz Iyz
    kp = STIFFNESS * weight / size
    finger_mass = mass
    kv = 2.0 * math.sqrt(kp * finger_mass)
    finger_inertia = finger_mass * radius * radius / 2.0
    kv_turn = 2.0 * math.sqrt(kp * radius * radius * finger_inertia)

    assets: List[str] = []
    world: List[str] = []
    env_geoms: List[Tuple[str, str]] = []
    for e, element in enumerate(scene["environment"]):
        name = element["name"]
        if "half_plane" in element:
            hp = element["half_plane"]
            px, py = hp["point"]
            nx, ny = hp["normal"]
            g = f"env{e}"
            world.append(
                f'<geom name="{g}" type="plane" pos="{_fmt([px, 0, py])}" zaxis="{_fmt([nx, 0, ny])}" '
                f'size="0 0 1" rgba="0.8 0.8 0.8 1"/>'
            )
            env_geoms.append((g, name))
        else:
            for k, piece in enumerate(convex_pieces(element["polygon"])):
                g = f"env{e}_{k}"
                assets.append(f'<mesh name="{g}" vertex="{_prism(piece, 4 * depth)}"/>')
                world.append(f'<geom name="{g}" type="mesh" mesh="{g}" rgba="0.8 0.8 0.8 1"/>')
                env_geoms.append((g, name))
    object_geoms = []
    body: List[str] = []
    for k, piece in enumerate(convex_pieces(obj)):
        g = f"object{k}"
        assets.append(f'<mesh name="{g}" vertex="{_prism(piece, depth)}"/>')
        body.append(f'<geom name="{g}" type="mesh" mesh="{g}" rgba="0.2 0.4 0.8 1"/>')
        object_geoms.append(g)
    finger_bodies: List[str] = []
    actuators: List[str] = []
    finger_geoms = []
    for i in range(count):
        g = f"finger{i}"
        finger_geoms.append(g)
        finger_bodies.append(
            f'<body name="finger{i}" gravcomp="1">'
            f'<joint name="f{i}x" type="slide" axis="1 0 0"/>'
            f'<joint name="f{i}z" type="slide" axis="0 0 1"/>'
            f'<joint name="f{i}turn" type="hinge" axis="0 -1 0"/>'
            f'<inertial pos="0 0 0" mass="{finger_mass:.10g}" '
            f'diaginertia="{_fmt([finger_inertia, finger_inertia, finger_inertia])}"/>'
            f'<geom name="{g}" type="cylinder" size="{_fmt([radius, depth / 2])}" zaxis="0 1 0" '
            f'rgba="0.9 0.5 0.1 1"/></body>'
        )
        actuators += [
            f'<position name="a{i}x" joint="f{i}x" kp="{kp:.10g}" kv="{kv:.10g}" timeconst="{FILTER:g}"/>',
            f'<position name="a{i}z" joint="f{i}z" kp="{kp:.10g}" kv="{kv:.10g}" timeconst="{FILTER:g}"/>',
            f'<position name="a{i}turn" joint="f{i}turn" kp="{kp * radius * radius:.10g}" kv="{kv_turn:.10g}" '
            f'timeconst="{FILTER:g}"/>',
        ]

    def pair(a: str, b: str, mu: float) -> str:
        return (
            f'<pair geom1="{a}" geom2="{b}" condim="3" solref="{SOLREF:g} 1" solimp="{SOLIMP}" '
            f'friction="{_fmt([mu, mu, 0.005, 0.0001, 0.0001])}"/>'
        )

    # A removed finger keeps its body and actuators but touches nothing.
    touching = [f for i, f in enumerate(finger_geoms) if i not in removed]
    pairs: List[str] = []
    for g, _ in env_geoms:
        pairs += [pair(g, o, mu_env) for o in object_geoms]
        pairs += [pair(g, f, mu_env) for f in touching]
    for f in touching:
        pairs += [pair(f, o, mu_fingers) for o in object_geoms]
    for i, f in enumerate(touching):
        for other in touching[i + 1 :]:
            pairs.append(pair(f, other, mu_fingers))

    xml = f"""<mujoco model="graspless">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" gravity="0 0 {-GRAVITY}" cone="elliptic" impratio="10" noslip_iterations="{NOSLIP}" integrator="implicitfast"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    {"".join(world)}
    <body name="object">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="theta" type="hinge" axis="0 -1 0"/>
      <inertial pos="{_fmt([centroid[0], 0, centroid[1]])}" mass="{mass:.10g}" fullinertia="{_fmt(inertia)}"/>
      {"".join(body)}
    </body>
    {"".join(finger_bodies)}
  </worldbody>
  <contact>{"".join(pairs)}</contact>
  <actuator>{"".join(actuators)}</actuator>
</mujoco>
"""
    return _Model(xml, object_geoms, finger_geoms, env_geoms, kp, kv, kp * radius * radius, kv_turn)


def mjcf(plan: Union[Plan, str, os.PathLike], friction: Any = None) -> str:
    """The MJCF text of the model :func:`simulate` builds for a plan."""
    p = _load(plan)
    scene = p.scene.to_dict()
    mu_env, mu_f = _friction(scene, friction)
    return _build(scene, mu_env, mu_f).xml


# --------------------------------------------------------------------------
# Reports


@dataclass
class PhaseReport:
    """One phase of the plan as executed: phase k moves from step k-1 to step k."""

    phase: int
    kind: str
    state: str
    duration: float
    #: The largest position error during the phase, a fraction of the object's size.
    position_error: float
    #: The largest angle error during the phase, degrees.
    angle_error: float
    #: The errors at the end of the phase (step k's configuration).
    final_position_error: float
    final_angle_error: float
    #: Per finger, the force it exerts on the object: planned at the end of the phase, and
    #: simulated, averaged over the phase's second half.
    planned_finger_forces: List[List[float]]
    finger_forces: List[List[float]]
    #: The environment's total force on the object, planned and simulated (likewise).
    planned_environment_force: List[float]
    environment_force: List[float]
    strays: bool
    cause: Optional[str] = None
    #: The contact events seen in the phase (slips, lift-offs, lost contacts), in order.
    events: List[str] = field(default_factory=list)

    def to_dict(self) -> Dict[str, Any]:
        """The phase's report as plain data."""
        return dict(self.__dict__)


@dataclass
class Simulation:
    """The outcome of :func:`simulate`."""

    success: bool
    #: Why it failed (the first phase that strays and its mechanical cause), or None.
    reason: Optional[str]
    phases: List[PhaseReport]
    #: The first phase whose pose strays more than 10 % / 10° from the plan, or None.
    first_stray: Optional[int]
    #: The largest error along the run: fraction of size, degrees.
    max_position_error: float
    max_angle_error: float
    #: The error at the end against the goal: fraction of size, degrees.
    final_position_error: float
    final_angle_error: float
    size: float
    friction: Tuple[float, float]
    #: Time series, one row per record: columns as in :meth:`to_csv`.
    series: Dict[str, np.ndarray] = field(repr=False)
    #: The plan executed.
    plan: Any = field(repr=False)
    #: The model's MJCF text.
    mjcf: str = field(repr=False, default="")
    frames: List[Dict[str, Any]] = field(repr=False, default_factory=list)
    wall_time: float = 0.0
    simulated_time: float = 0.0

    def summary(self) -> str:
        """A few lines for people."""
        head = "success" if self.success else "FAILURE"
        lines = [
            f"{head}: largest error {self.max_position_error * 100:.2f} % of size, "
            f"{self.max_angle_error:.2f} deg; final {self.final_position_error * 100:.2f} %, "
            f"{self.final_angle_error:.2f} deg (mu_env {self.friction[0]}, mu_fingers {self.friction[1]}; "
            f"{len(self.phases)} phases, {self.simulated_time:.1f} s simulated in {self.wall_time:.1f} s)"
        ]
        if self.reason:
            lines.append(self.reason)
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        """The report as plain data (what ``--json`` writes), without the time series."""
        return {
            "success": self.success,
            "reason": self.reason,
            "first_stray": self.first_stray,
            "max_position_error": self.max_position_error,
            "max_angle_error": self.max_angle_error,
            "final_position_error": self.final_position_error,
            "final_angle_error": self.final_angle_error,
            "size": self.size,
            "friction": {"environment": self.friction[0], "fingers": self.friction[1]},
            "phases": [p.to_dict() for p in self.phases],
        }

    def to_csv(self, path: Union[str, os.PathLike]) -> None:
        """The time series: ``time`` (simulated seconds), ``t`` (plan time), ``phase``, planned
        ``x_plan, y_plan, theta_plan``, simulated ``x, y, theta``, ``position_error`` (fraction of
        size), ``angle_error`` (degrees), per finger ``cx_i, cy_i`` (simulated centre),
        ``fx_i, fy_i`` (simulated force on the object), ``fx_plan_i, fy_plan_i``, ``touch_i``."""
        keys = list(self.series)
        rows = np.column_stack([self.series[k] for k in keys])
        with open(path, "w") as f:
            f.write(",".join(keys) + "\n")
            for row in rows:
                f.write(",".join("" if math.isnan(v) else f"{v:.9g}" for v in row) + "\n")

    def plot(self, axes: Any = None) -> Any:
        """Planned against simulated pose (x, y, θ) and the errors over plan time; returns the figure."""
        import matplotlib.pyplot as plt

        if axes is None:
            fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
        else:
            fig = axes[0].figure
        s = self.series
        t = s["t"]
        for ax, key, label in zip(axes, ("x", "y", "theta"), ("x", "y", "θ (deg)")):
            ax.plot(t, s[key + "_plan"], "k--", lw=1.2, label="planned")
            ax.plot(t, s[key], color="tab:blue", lw=1.2, label="simulated")
            ax.set_ylabel(label)
        axes[0].legend(loc="best", fontsize=8)
        ax = axes[3]
        ax.plot(t, s["position_error"] * 100, color="tab:red", label="position error (% of size)")
        ax.plot(t, s["angle_error"], color="tab:purple", label="angle error (deg)")
        ax.axhline(POSITION_TOLERANCE * 100, color="grey", lw=0.8, ls=":")
        ax.set_ylabel("error")
        ax.set_xlabel("plan time t (phase k runs from k-1 to k)")
        ax.legend(loc="best", fontsize=8)
        if self.first_stray is not None:
            for a in axes:
                a.axvspan(self.first_stray - 1, self.first_stray, color="tab:red", alpha=0.12)
        title = "success" if self.success else f"failure at phase {self.first_stray}"
        axes[0].set_title(f"MuJoCo execution: {title}")
        fig.tight_layout()
        return fig

    def to_html(self, path: Union[str, os.PathLike]) -> None:
        """A self-contained page: the simulated object (filled) over the planned one (dashed),
        the finger disks, frame by frame, with play/pause and a slider, and the report."""
        Path(path).write_text(_html(self))


# --------------------------------------------------------------------------
# Running


def _load(plan: Union[Plan, str, os.PathLike]) -> Plan:
    if isinstance(plan, Plan):
        return plan
    text = Path(plan).read_text()
    return Plan.from_json(text)


def _friction(scene: Mapping[str, Any], friction: Any) -> Tuple[float, float]:
    mu_env = float(scene["friction"]["environment"])
    mu_f = float(scene["friction"]["fingers"])
    if friction is None:
        return mu_env, mu_f
    if isinstance(friction, Mapping):
        unknown = set(friction) - {"environment", "fingers"}
        if unknown:
            raise ValueError(f"friction: unknown key {sorted(unknown)[0]!r} (expected 'environment', 'fingers')")
        mu_env = float(friction.get("environment", mu_env))
        mu_f = float(friction.get("fingers", mu_f))
    else:
        mu_env = float(friction)
    for name, mu in (("environment", mu_env), ("fingers", mu_f)):
        if not (mu >= 0 and math.isfinite(mu)):
            raise ValueError(f"friction.{name}: {mu} is not a finite number >= 0")
    return mu_env, mu_f


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _closest_on_boundary(verts: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The point of a polygon's boundary nearest c."""
    a = verts
    b = np.roll(verts, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    q = a + t[:, None] * ab
    return q[np.argmin(np.linalg.norm(q - c, axis=1))]


def _smoothstep(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def simulate(
    plan: Union[Plan, str, os.PathLike],
    samples: int = 4,
    engine: str = "mujoco",
    friction: Any = None,
    seed: Optional[int] = None,
    frames: int = 120,
    without_fingers: Sequence[int] = (),
) -> Simulation:
    """Execute a found plan in MuJoCo and report whether the object follows it.

    ``plan`` is a :class:`Plan` or the path of a plan file (``gm plan --out``).
    ``samples`` is the trajectory's samples per phase (``Plan.trajectory``): the
    fingers' commanded path is interpolated linearly between them. ``friction``
    overrides the scene's: a number for μ_env, or a mapping with
    ``environment`` and/or ``fingers``; the plan itself is not re-planned.
    ``seed``, when given, displaces the object's start pose at random by up to
    1 % of its size and 1° (the fingers start at their planned places), to see
    whether the plan tolerates a small placement error; without it the run is
    exact and deterministic. ``frames`` is the number of pictures kept for
    :meth:`Simulation.to_html`. ``without_fingers`` breaks the plan on purpose:
    the listed fingers (0-based) still move but touch nothing, as if removed.
    """
    import time

    if engine != "mujoco":
        raise ValueError(f"engine: {engine!r} is not supported (only 'mujoco')")
    if not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples: {samples!r} is not a whole number >= 1")
    try:
        import mujoco  # type: ignore[import-untyped,unused-ignore]
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("simulating a plan needs MuJoCo: pip install 'graspless[sim]'") from e

    started = time.perf_counter()
    p = _load(plan)
    scene = p.scene.to_dict()
    mu_env, mu_f = _friction(scene, friction)
    obj = np.asarray(scene["object"]["vertices"], dtype=float)
    _, centroid, _ = _polygon_moments(obj)
    size = float(np.max(np.linalg.norm(obj - centroid, axis=1)))
    if p.status != "found":
        return Simulation(
            success=False,
            reason=f"nothing to execute: the plan's status is {p.status} ({p.reason})",
            phases=[],
            first_stray=None,
            max_position_error=math.nan,
            max_angle_error=math.nan,
            final_position_error=math.nan,
            final_angle_error=math.nan,
            size=size,
            friction=(mu_env, mu_f),
            series={},
            plan=p,
        )
    count = int(scene["fingers"]["count"])
    for i in without_fingers:
        if not isinstance(i, int) or not 0 <= i < count:
            raise ValueError(f"without_fingers: {i!r} is not a finger index from 0 to {count - 1}")
    model_spec = _build(scene, mu_env, mu_f, tuple(without_fingers))
    model = mujoco.MjModel.from_xml_string(model_spec.xml)
    data = mujoco.MjData(model)
    runner = _Runner(mujoco, model, data, model_spec, p, scene, samples, size, centroid, seed, frames)
    result = runner.run()
    result.mjcf = model_spec.xml
    result.friction = (mu_env, mu_f)
    result.wall_time = time.perf_counter() - started
    return result


class _Runner:
    def __init__(
        self,
        mujoco: Any,
        model: Any,
        data: Any,
        spec: _Model,
        plan: Plan,
        scene: Mapping[str, Any],
        samples: int,
        size: float,
        centroid: np.ndarray,
        seed: Optional[int],
        frames: int,
    ) -> None:
        self.mj = mujoco
        self.m = model
        self.d = data
        self.spec = spec
        self.plan = plan
        self.scene = scene
        self.size = size
        self.centroid = centroid
        self.seed = seed
        self.frames_wanted = frames
        self.n = int(scene["fingers"]["count"])
        self.radius = float(scene["fingers"]["radius"])
        self.verts = np.asarray(scene["object"]["vertices"], dtype=float)
        self.steps = plan.steps
        tr = plan.trajectory(samples=samples, frame=False)
        self.tr = tr
        # A finger that moves on its own (regrasp, finger slide or roll) follows a polyline
        # around the object: interpolating between a few samples would cut its corners, through
        # the object. Those phases take their rows from a finer sampling.
        moving = any(st["kind"] not in ("start", "displace", "transition") for st in plan.steps)
        self.fine = plan.trajectory(samples=max(samples, FINE_SAMPLES), frame=False) if moving else tr
        self.K = samples
        geom = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(model.ngeom)}
        self.object_ids = {geom[g] for g in spec.object_geoms}
        self.finger_ids = {geom[g]: i for i, g in enumerate(spec.finger_geoms)}
        self.env_ids = {geom[g]: name for g, name in spec.env_geoms}

    # Planned configuration at a row of the trajectory.
    def row(self, r: int, tr: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
        tr = self.tr if tr is None else tr
        out: Dict[str, Any] = {
            "pose": np.array([tr["x"][r], tr["y"][r], math.radians(tr["theta"][r])]),
            "centres": np.array([[tr[f"cx_{i}"][r], tr[f"cy_{i}"][r]] for i in range(self.n)]),
            "turns": np.array([math.radians(tr[f"turn_{i}"][r]) for i in range(self.n)]),
            "forces": np.array([[tr[f"fx_{i}"][r], tr[f"fy_{i}"][r]] for i in range(self.n)]),
            "torques": np.zeros(self.n),
            "contact": np.array([tr[f"contact_{i}"][r] for i in range(self.n)], dtype=bool),
            "path_found": bool(tr["path_found"][r]),
        }
        # The object pushes disk i back with -f at its contact point p, a torque (c - p) x f
        # about the disk's centre c that the disk's hinge must hold.
        verts = self.verts @ _rot(out["pose"][2]).T + out["pose"][:2]
        for i in range(self.n):
            c, f = out["centres"][i], out["forces"][i]
            if np.isfinite(c).all() and np.isfinite(f).all():
                lever = c - _closest_on_boundary(verts, c)
                out["torques"][i] = lever[0] * f[1] - lever[1] * f[0]
        return out

    def commands(self, a: Dict[str, Any], b: Dict[str, Any], u: float) -> Tuple[np.ndarray, Dict[str, Any]]:
        """Actuator targets between rows a and b at fraction u, and the planned state there."""
        pose = (1 - u) * a["pose"] + u * b["pose"]
        centres = (1 - u) * a["centres"] + u * b["centres"]
        # A finger fixed on the object turns with it (its contact point stays put on both
        # bodies), plus the turns of its rolls.
        turns = (1 - u) * (a["turns"] + a["pose"][2]) + u * (b["turns"] + b["pose"][2])
        turns = turns - ((1 - u) * a["torques"] + u * b["torques"]) / self.spec.kp_turn
        fa = np.where(np.isnan(a["forces"]), 0.0, a["forces"])
        fb = np.where(np.isnan(b["forces"]), 0.0, b["forces"])
        forces = (1 - u) * fa + u * fb
        # A finger pushes the object with f, so the object pushes it back with -f: the
        # actuator's spring supplies f from an offset f / kp towards the object.
        target = centres + forces / self.spec.kp
        ctrl = np.column_stack([target, turns]).ravel()
        planned = {
            "pose": pose,
            "centres": centres,
            "forces": forces,
            "contact": a["contact"] & b["contact"] if u < 1 else b["contact"],
        }
        return ctrl, planned

    def duration(self, length: float) -> float:
        """Quasi-static: a path of length L moved with a smoothstep time law (peak acceleration
        6 L / T²) accelerates by at most ACCELERATION_FRACTION g."""
        t = math.sqrt(6.0 * length / (ACCELERATION_FRACTION * GRAVITY)) if length > 0 else 0.0
        return max(MIN_PHASE, t)

    def path_length(self, rows: List[Dict[str, Any]]) -> float:
        """The longest path of an object vertex or a finger centre over one phase (bounded by the
        sum of the largest moves between samples)."""
        length = 0.0
        verts = np.asarray(self.scene["object"]["vertices"], dtype=float)
        for a, b in zip(rows, rows[1:]):
            va = verts @ _rot(a["pose"][2]).T + a["pose"][:2]
            vb = verts @ _rot(b["pose"][2]).T + b["pose"][:2]
            step = float(np.max(np.linalg.norm(vb - va, axis=1)))
            ca, cb = a["centres"], b["centres"]
            if not (np.isnan(ca).any() or np.isnan(cb).any()):
                step = max(step, float(np.max(np.linalg.norm(cb - ca, axis=1))))
            length += step
        return length

    def end_theta(self, k: int) -> float:
        """The planned angle at the end of phase k, radians."""
        idx = np.nonzero(self.tr["phase"] == k)[0]
        return math.radians(float(self.tr["theta"][idx[-1]])) if len(idx) else 0.0

    def object_pose(self) -> np.ndarray:
        q = self.d.qpos
        return np.array([q[0], q[1], q[2]])

    def finger_centres(self) -> np.ndarray:
        q = self.d.qpos
        return np.array([[q[3 + 3 * i], q[4 + 3 * i]] for i in range(self.n)])

    def contact_forces(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, Dict[str, np.ndarray]]:
        """Forces on the object: per finger, in total from the environment, finger touches, and
        the environment contacts' points per element."""
        mj, m, d = self.mj, self.m, self.d
        fingers = np.zeros((self.n, 2))
        touch = np.zeros(self.n, dtype=bool)
        env = np.zeros(2)
        points: Dict[str, List[np.ndarray]] = {}
        f6 = np.zeros(6)
        for c in range(d.ncon):
            con = d.contact[c]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            if g1 in self.object_ids:
                other, sign = g2, -1.0
            elif g2 in self.object_ids:
                other, sign = g1, 1.0
            else:
                continue
            mj.mj_contactForce(m, d, c, f6)
            frame = np.asarray(con.frame).reshape(3, 3)
            world = frame.T @ f6[:3] * sign  # the force on the object
            f = np.array([world[0], world[2]])
            if other in self.finger_ids:
                i = self.finger_ids[other]
                fingers[i] += f
                touch[i] = True
            elif other in self.env_ids:
                env += f
                points.setdefault(self.env_ids[other], []).append(np.array([con.pos[0], con.pos[2]]))
        return fingers, env, touch, {k: np.array(v) for k, v in points.items()}

    def run(self) -> Simulation:
        mj, m, d = self.mj, self.m, self.d
        tr = self.tr
        rows_total = len(tr["phase"])
        phases = tr["phase"]
        start = self.row(0)
        pose0 = start["pose"].copy()
        if self.seed is not None:
            rng = np.random.default_rng(self.seed)
            pose0[:2] += rng.uniform(-1, 1, 2) * 0.01 * self.size / math.sqrt(2)
            pose0[2] += math.radians(rng.uniform(-1, 1))
        d.qpos[:3] = pose0
        for i in range(self.n):
            d.qpos[3 + 3 * i : 5 + 3 * i] = start["centres"][i]
            d.qpos[5 + 3 * i] = start["turns"][i] + start["pose"][2]
        d.act[:] = d.qpos[3:]  # the actuators' filters start where the fingers are
        mj.mj_forward(m, d)

        size = self.size
        rec: Dict[str, List[float]] = {}
        keys = ["time", "t", "phase", "x_plan", "y_plan", "theta_plan", "x", "y", "theta"]
        keys += ["position_error", "angle_error"]
        for i in range(self.n):
            keys += [f"cx_{i}", f"cy_{i}", f"fx_{i}", f"fy_{i}", f"fx_plan_{i}", f"fy_plan_{i}", f"touch_{i}"]
        for key in keys:
            rec[key] = []
        frame_log: List[Dict[str, Any]] = []

        def errors(planned_pose: np.ndarray) -> Tuple[float, float, np.ndarray]:
            pose = self.object_pose()
            c_sim = _rot(pose[2]) @ self.centroid + pose[:2]
            c_plan = _rot(planned_pose[2]) @ self.centroid + planned_pose[:2]
            dpos = float(np.linalg.norm(c_sim - c_plan)) / size
            dang = abs(math.degrees(pose[2] - planned_pose[2]))
            return dpos, dang, pose

        def record(t_plan: float, phase: int, planned: Dict[str, Any]) -> Tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
            dpos, dang, pose = errors(planned["pose"])
            ff, fe, touch, _ = self.contact_forces()
            centres = self.finger_centres()
            vals = [d.time, t_plan, phase, planned["pose"][0], planned["pose"][1]]
            vals += [math.degrees(planned["pose"][2]), pose[0], pose[1], math.degrees(pose[2]), dpos, dang]
            for i in range(self.n):
                vals += [centres[i, 0], centres[i, 1], ff[i, 0], ff[i, 1]]
                vals += [planned["forces"][i, 0], planned["forces"][i, 1], float(touch[i])]
            for key, v in zip(keys, vals):
                rec[key].append(float(v))
            return dpos, dang, touch, ff, fe

        # Settle: the fingers press from 0 to the start's forces, then hold.
        n_settle = int(round(SETTLE / (TIMESTEP * CONTROL_EVERY)))
        zero = dict(start)
        zero["forces"] = np.zeros_like(start["forces"])
        zero["torques"] = np.zeros_like(start["torques"])
        for tick in range(2 * n_settle):
            u = _smoothstep(tick / n_settle)
            ctrl, planned = self.commands(zero, start, u)
            d.ctrl[:] = ctrl
            mj.mj_step(m, d, nstep=CONTROL_EVERY)
        settled = np.array(d.ctrl)
        planned = self.commands(start, start, 1.0)[1]
        record(0.0, 0, planned)

        reports: List[PhaseReport] = []
        first_stray: Optional[int] = None
        reason: Optional[str] = None
        max_pos = max_ang = 0.0
        lost = False
        r = 1
        prev = start
        schedule = []
        fine_phase = self.fine["phase"]
        while r < rows_total:
            k = int(phases[r])
            rows = [prev]
            if self.steps[k]["kind"] in ("displace", "transition"):
                while r < rows_total and int(phases[r]) == k:
                    rows.append(self.row(r))
                    r += 1
            else:
                rows += [self.row(int(f), self.fine) for f in np.nonzero(fine_phase == k)[0]]
                while r < rows_total and int(phases[r]) == k:
                    r += 1
            schedule.append((k, rows))
            prev = rows[-1]
        # The time law: consecutive displacements are one smooth motion (a smoothstep over the
        # whole run, so the object never stops between them and sliding never turns into
        # stick-slip); any other phase is a smoothstep of its own.
        dt_c = TIMESTEP * CONTROL_EVERY
        s_lists: List[List[float]] = []
        durations: List[float] = []
        i = 0
        while i < len(schedule):
            j = i + 1
            if self.steps[schedule[i][0]]["kind"] == "displace":
                while j < len(schedule) and self.steps[schedule[j][0]]["kind"] == "displace":
                    j += 1
            length = sum(self.path_length(rows) for _, rows in schedule[i:j])
            T = self.duration(length)
            ticks = int(math.ceil(T / dt_c))
            lists: List[List[float]] = [[] for _ in range(j - i)]
            for tick in range(1, ticks + 1):
                P = _smoothstep(tick / ticks) * (j - i)
                q = min(int(math.ceil(P)) - 1, j - i - 1) if P > 0 else 0
                lists[q].append(min(1.0, max(0.0, P - q)))
            for q in range(j - i):
                if not lists[q] or lists[q][-1] < 1.0:
                    lists[q].append(1.0)
                s_lists.append(lists[q])
                durations.append(len(lists[q]) * dt_c)
            i = j
        all_ticks = sum(len(x) for x in s_lists)
        frame_every = max(1, all_ticks // max(1, self.frames_wanted))
        tick_count = 0

        def snapshot(t_plan: float, planned: Dict[str, Any]) -> None:
            frame_log.append(
                {
                    "t": t_plan,
                    "pose": self.object_pose().tolist(),
                    "plan_pose": planned["pose"].tolist(),
                    "fingers": self.finger_centres().tolist(),
                }
            )

        snapshot(0.0, planned)
        prev_ctrl = settled
        feed = np.tile([self.spec.kv / self.spec.kp] * 2 + [self.spec.kv_turn / self.spec.kp_turn], self.n)
        # The targets are held over a control period and smoothed by the actuators' first-order
        # filters: leading by half a period plus the filter's time constant cancels both lags.
        lead = dt_c / 2 + FILTER
        for (k, rows), T, s_list in zip(schedule, durations, s_lists):
            step = self.steps[k]
            kind = step["kind"]
            if lost:
                break
            if kind == "regrasp" and not all(row["path_found"] for row in rows[1:]):
                j = step["finger_moved"]
                cause = (
                    f"finger {j} has no collision-free regrasp path (the trajectory's path_found is 0): "
                    "the phase cannot be executed"
                )
                reports.append(
                    PhaseReport(k, kind, step["state"], 0.0, math.nan, math.nan, math.nan, math.nan, [], [], [], [], True, cause)
                )
                if first_stray is None:
                    first_stray = k
                    reason = f"phase {k} ({kind}, state {step['state']}): {cause}"
                lost = True
                break
            seg = len(rows) - 1
            ph_pos = ph_ang = 0.0
            stray_here = False
            events: List[Tuple[float, str]] = []
            monitor = _Monitor(self, k, rows[0], step)
            forces_log: List[Tuple[np.ndarray, np.ndarray]] = []
            for sv in s_list:
                s = sv * seg
                i0 = min(int(math.floor(s)), seg - 1)
                ctrl, planned = self.commands(rows[i0], rows[i0 + 1], s - i0)
                # Velocity feed-forward: the actuators' damping acts on the joint's velocity,
                # so the target leads by kv / kp times the commanded velocity, and the finger
                # follows its path without lagging behind by its damping.
                velocity = (ctrl - prev_ctrl) / dt_c
                prev_ctrl = ctrl
                d.ctrl[:] = ctrl + (feed + lead) * velocity
                mj.mj_step(m, d, nstep=CONTROL_EVERY)
                tick_count += 1
                t_plan = k - 1 + s / seg
                dpos, dang, touch, ff, fe = record(t_plan, k, planned)
                forces_log.append((ff, fe))
                if tick_count % frame_every == 0:
                    snapshot(t_plan, planned)
                ph_pos, ph_ang = max(ph_pos, dpos), max(ph_ang, dang)
                if not stray_here:
                    monitor.check(planned, rows[i0 + 1], touch, events)
                if not stray_here and (dpos > POSITION_TOLERANCE or dang > ANGLE_TOLERANCE):
                    stray_here = True
                    if first_stray is None:
                        first_stray = k
                        why = monitor.cause(events, dang)
                        reason = (
                            f"phase {k} ({kind}, state {step['state']}) strays: "
                            f"{dpos * 100:.1f} % of size, {dang:.1f} deg off the plan at t = {t_plan:.3f}; {why}"
                        )
                if dpos > 1.0 or not np.all(np.isfinite(d.qpos)):
                    lost = True
                    break
            fpos, fang = errors(rows[-1]["pose"])[:2]
            # Contact forces jitter from step to step: the report averages the last half of the phase.
            half = forces_log[len(forces_log) // 2 :] or [self.contact_forces()[:2]]
            ff = np.mean([f for f, _ in half], axis=0)
            fe = np.mean([e for _, e in half], axis=0)
            end = rows[-1]
            pf = np.where(np.isnan(end["forces"]), 0.0, end["forces"])
            contacts = step["motion"]["contacts"] if kind == "displace" and step.get("motion") else step["contacts"]
            pe = np.zeros(2)
            for c in contacts:
                if c["kind"] == "environment":
                    pe += np.asarray(c["force"], dtype=float)
            reports.append(
                PhaseReport(
                    phase=k,
                    kind=kind,
                    state=step["state"],
                    duration=T,
                    position_error=ph_pos,
                    angle_error=ph_ang,
                    final_position_error=fpos,
                    final_angle_error=fang,
                    planned_finger_forces=pf.tolist(),
                    finger_forces=ff.tolist(),
                    planned_environment_force=pe.tolist(),
                    environment_force=fe.tolist(),
                    strays=stray_here,
                    cause=monitor.cause(events, ph_ang) if stray_here else None,
                    events=[msg for _, msg in sorted(events, key=lambda e: e[0])],
                )
            )
            max_pos, max_ang = max(max_pos, ph_pos), max(max_ang, ph_ang)
        if lost and len(reports) < len(schedule):
            left = len(schedule) - len(reports)
            note = f"the run stopped at phase {reports[-1].phase if reports else 0}: {left} phases not executed"
            reason = f"{reason}; {note}" if reason else note
        goal = self.row(rows_total - 1)["pose"]
        fpos, fang, _ = errors(goal)
        if lost:
            fpos = max(fpos, math.inf if not np.all(np.isfinite(d.qpos)) else fpos)
        success = (
            first_stray is None
            and not lost
            and fpos <= FINAL_POSITION_TOLERANCE
            and fang <= FINAL_ANGLE_TOLERANCE
        )
        if not success and reason is None:
            reason = f"the object ends {fpos * 100:.1f} % of its size and {fang:.1f} deg from the goal"
            # Never strayed, but ended too far: name the phase where the error grew most.
            done = [p for p in reports if not math.isnan(p.final_position_error)]
            if done:
                angle = fang > FINAL_ANGLE_TOLERANCE and fpos <= FINAL_POSITION_TOLERANCE
                scaled = [
                    p.final_angle_error / FINAL_ANGLE_TOLERANCE if angle else p.final_position_error / FINAL_POSITION_TOLERANCE
                    for p in done
                ]
                growth = [scaled[0]] + [b - a for a, b in zip(scaled[:-1], scaled[1:])]
                worst = done[int(np.argmax(growth))]
                what = "; ".join(worst.events[:3]) or "no contact event above the thresholds"
                reason += (
                    f"; the error grows most in phase {worst.phase} ({worst.kind}, state {worst.state}): {what}"
                )
        series = {name: np.array(v) for name, v in rec.items()}
        return Simulation(
            success=success,
            reason=reason,
            phases=reports,
            first_stray=first_stray,
            max_position_error=max_pos,
            max_angle_error=max_ang,
            final_position_error=fpos,
            final_angle_error=fang,
            size=size,
            friction=(0.0, 0.0),
            series=series,
            plan=self.plan,
            frames=frame_log,
            simulated_time=float(d.time),
        )


class _Monitor:
    """Watches one phase for the mechanical events that explain a stray: a contact meant to
    stick that slips, a contact meant to hold that lifts off, a finger that loses the object,
    and the turn's direction."""

    def __init__(self, runner: _Runner, k: int, first: Dict[str, Any], step: Mapping[str, Any]) -> None:
        self.r = runner
        self.k = k
        self.theta0_plan = float(first["pose"][2])
        self.theta0_sim = float(runner.object_pose()[2])
        self.kind = step["kind"]
        contacts = step["motion"]["contacts"] if self.kind == "displace" and step.get("motion") else step["contacts"]
        pose = first["pose"]
        rinv = _rot(-pose[2])
        self.env: List[Tuple[str, np.ndarray, np.ndarray, str]] = []
        for c in contacts:
            if c["kind"] == "environment":
                local = rinv @ (np.asarray(c["point"], dtype=float) - pose[:2])
                self.env.append((c["element"], local, np.asarray(c["normal"], dtype=float), c["mode"]))
        self.finger_modes = {c["finger"]: c["mode"] for c in contacts if c["kind"] == "finger"}
        self.untouched = np.zeros(runner.n)
        self.seen: set = set()

    def check(
        self, planned: Dict[str, Any], target_row: Dict[str, Any], touch: np.ndarray, events: List[Tuple[float, str]]
    ) -> None:
        r = self.r
        size = r.size
        pose = r.object_pose()
        R = _rot(pose[2])
        Rp = _rot(planned["pose"][2])
        t = r.d.time
        for name, local, normal, mode in self.env:
            sim = R @ local + pose[:2]
            plan = Rp @ local + planned["pose"][:2]
            delta = sim - plan
            tangent = np.array([normal[1], -normal[0]])
            lift = float(delta @ normal)
            slip = float(delta @ tangent)
            if lift > SLIP_FRACTION * size and ("lift", name) not in self.seen:
                self.seen.add(("lift", name))
                events.append((t, f"the object lifted off `{name}` ({lift / size * 100:.1f} % of its size) where the plan keeps it in contact"))
            if mode == "stick" and abs(slip) > SLIP_FRACTION * size and ("slip", name) not in self.seen:
                self.seen.add(("slip", name))
                events.append((t, f"slip at the contact with `{name}` meant to stick ({slip / size * 100:.1f} % of its size along it)"))
        centres = r.finger_centres()
        for i in range(r.n):
            meant = bool(planned["contact"][i]) and bool(target_row["contact"][i])
            if meant and not touch[i]:
                self.untouched[i] += TIMESTEP * CONTROL_EVERY
                if self.untouched[i] >= LOST_CONTACT_TIME and ("lost", i) not in self.seen:
                    self.seen.add(("lost", i))
                    events.append((t, f"finger {i} lost contact with the object"))
            else:
                self.untouched[i] = 0.0
            if meant and touch[i] and self.finger_modes.get(i, "stick") == "stick":
                sim_local = R.T @ (centres[i] - pose[:2])
                plan_local = Rp.T @ (planned["centres"][i] - planned["pose"][:2])
                shift = float(np.linalg.norm(sim_local - plan_local))
                if shift > SLIP_FRACTION * size and ("fslip", i) not in self.seen:
                    self.seen.add(("fslip", i))
                    events.append((t, f"finger {i} slipped on the object ({shift / size * 100:.1f} % of its size) where it is meant to stick"))

    def cause(self, events: List[Tuple[float, str]], dang: float) -> str:
        """The events in order of time, and how the object turned against the plan."""
        turn_plan = math.degrees(self.r.end_theta(self.k) - self.theta0_plan)
        turn_sim = math.degrees(float(self.r.object_pose()[2]) - self.theta0_sim)
        parts = [msg for _, msg in sorted(events, key=lambda e: e[0])]
        if abs(turn_sim) > 1.0 and turn_plan * turn_sim < 0:
            parts.append(f"the object tipped the other way ({turn_sim:+.1f} deg, planned {turn_plan:+.1f} deg)")
        elif dang > ANGLE_TOLERANCE and abs(turn_plan) <= 1e-9:
            parts.append(f"the object tipped ({turn_sim:+.1f} deg) where the plan holds its angle")
        if not parts:
            parts.append("the object drifted off the planned path with no contact event above the thresholds")
        return "; ".join(parts[:3])




def plan_holds(plan: Union[Plan, str, os.PathLike], friction: Any = None) -> Tuple[bool, float]:
    """The planner's own verdict on a found plan under other friction: every step's
    configuration (object pose and finger places) checked again by the stability LP of
    ``graspless.stability``, with the step's velocity for a displacement, without planning
    anew. Returns whether every step is stable and the least margin d met."""
    from ._graspless import stability

    p = _load(plan)
    scene = p.scene
    mu_env, mu_f = _friction(scene.to_dict(), friction)
    scene = scene.with_overrides({"friction.environment": mu_env, "friction.fingers": mu_f})
    least = math.inf
    holds = True
    for st in p.steps:
        us = [f["u"] for f in st["fingers"]]
        velocity = st["motion"]["velocity"] if st["kind"] == "displace" and st.get("motion") else None
        s = stability(scene, st["state"], dict(st["coords"]), us, velocity=velocity)
        if s.status != "stable":
            holds = False
        if s.d is not None:
            least = min(least, float(s.d))
        else:
            least = -math.inf
    return holds, least


# --------------------------------------------------------------------------
# HTML frames


def _html(sim: Simulation) -> str:
    import html as h

    fig = sim.plan.figure()
    bounds = fig["bounds"]
    scene = sim.plan.scene.to_dict()
    verts = np.asarray(scene["object"]["vertices"], dtype=float)
    radius = float(scene["fingers"]["radius"])
    x0, y0 = bounds["lo"]
    x1, y1 = bounds["hi"]
    w, hgt = x1 - x0, y1 - y0
    env_svg = []
    for shape in fig["environment"]:
        poly = shape.get("polygon")
        if poly:
            pts = " ".join(f"{x:.4f},{-y:.4f}" for x, y in poly)
            env_svg.append(f'<polygon points="{pts}" fill="#ddd" stroke="#888" stroke-width="{w / 400:.4f}"/>')

    def outline(pose: Sequence[float]) -> str:
        pts = verts @ _rot(pose[2]).T + np.asarray(pose[:2])
        return " ".join(f"{x:.4f},{-y:.4f}" for x, y in pts)

    frames = []
    for f in sim.frames:
        plan_pose = [f["plan_pose"][0], f["plan_pose"][1], f["plan_pose"][2]]
        body = [
            f'<polygon points="{outline(f["pose"])}" fill="#4a7bd0" fill-opacity="0.6" stroke="#234"'
            f' stroke-width="{w / 400:.4f}"/>',
            f'<polygon points="{outline(plan_pose)}" fill="none" stroke="#000" stroke-dasharray="{w / 150:.4f}"'
            f' stroke-width="{w / 400:.4f}"/>',
        ]
        for cx, cy in f["fingers"]:
            body.append(f'<circle cx="{cx:.4f}" cy="{-cy:.4f}" r="{radius:.4f}" fill="#e8923a" fill-opacity="0.8"/>')
        frames.append("".join(body))
    frames_js = json.dumps(frames)
    times_js = json.dumps([round(f["t"], 4) for f in sim.frames])
    report = h.escape(sim.summary())
    rows = "".join(
        f"<tr><td>{p.phase}</td><td>{h.escape(p.kind)}</td><td>{h.escape(p.state)}</td>"
        f"<td>{p.position_error * 100:.2f}</td><td>{p.angle_error:.2f}</td>"
        f"<td>{'yes' if p.strays else ''}</td><td>{h.escape(p.cause or '')}</td></tr>"
        for p in sim.phases
    )
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>graspless: MuJoCo execution</title>
<style>body{{font-family:sans-serif;margin:1em}} svg{{border:1px solid #ccc;background:#fff}}
table{{border-collapse:collapse;font-size:12px}} td,th{{border:1px solid #ccc;padding:2px 6px}}</style></head>
<body><h1>MuJoCo execution of a plan</h1><pre>{report}</pre>
<p>Filled: the simulated object; dashed: the plan; orange: the finger disks as simulated.</p>
<svg id="view" width="800" height="{800 * hgt / w:.0f}" viewBox="{x0:.4f} {-y1:.4f} {w:.4f} {hgt:.4f}">
{"".join(env_svg)}<g id="frame"></g></svg>
<div><button id="play">pause</button> <input id="slider" type="range" min="0" max="{len(frames) - 1}" value="0"
style="width:600px"> <span id="time"></span></div>
<table><tr><th>phase</th><th>kind</th><th>state</th><th>largest position error (% size)</th>
<th>largest angle error (deg)</th><th>strays</th><th>cause</th></tr>{rows}</table>
<script>
const frames = {frames_js}; const times = {times_js};
let i = 0, playing = true;
const g = document.getElementById("frame"), slider = document.getElementById("slider"),
  label = document.getElementById("time"), button = document.getElementById("play");
function show(k) {{ i = k; g.innerHTML = frames[k]; slider.value = k; label.textContent = "t = " + times[k]; }}
slider.oninput = () => show(+slider.value);
button.onclick = () => {{ playing = !playing; button.textContent = playing ? "pause" : "play"; }};
setInterval(() => {{ if (playing) show((i + 1) % frames.length); }}, 80);
show(0);
</script></body></html>
"""


# --------------------------------------------------------------------------
# Command line


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m graspless.simulate PLAN.json [--html out.html] [--csv out.csv]``."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(
        prog="python -m graspless.simulate", description="Execute a saved plan in MuJoCo and report whether it works."
    )
    parser.add_argument("plan", help="a plan file (gm plan --out)")
    parser.add_argument("--html", help="write a page with the simulated frames")
    parser.add_argument("--csv", help="write the time series")
    parser.add_argument("--plot", help="write the planned against simulated pose (matplotlib, e.g. out.png)")
    parser.add_argument("--json", help="write the report as JSON")
    parser.add_argument("--samples", type=int, default=4, help="trajectory samples per phase (default 4)")
    parser.add_argument("--friction-environment", type=float, help="override the scene's mu_env")
    parser.add_argument("--friction-fingers", type=float, help="override the scene's mu_fingers")
    parser.add_argument("--seed", type=int, help="perturb the start pose (1 %% of size, 1 deg) from this seed")
    args = parser.parse_args(argv)
    friction: Dict[str, float] = {}
    if args.friction_environment is not None:
        friction["environment"] = args.friction_environment
    if args.friction_fingers is not None:
        friction["fingers"] = args.friction_fingers
    from . import _graspless

    try:
        sim = simulate(args.plan, samples=args.samples, friction=friction or None, seed=args.seed)
    except (OSError, ValueError, _graspless.GrasplessError) as e:
        print(f"error: {args.plan}: {e}", file=sys.stderr)
        return 2
    for p in sim.phases:
        mark = "  STRAYS" if p.strays else ""
        print(
            f"phase {p.phase:3d} {p.kind:10s} {p.state:24s} error {p.position_error * 100:6.2f} % "
            f"{p.angle_error:6.2f} deg{mark}"
        )
    print(sim.summary())
    if args.csv:
        sim.to_csv(args.csv)
    if args.html:
        sim.to_html(args.html)
    if args.json:
        Path(args.json).write_text(json.dumps(sim.to_dict(), indent=1))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        sim.plot().savefig(args.plot)
    return 0 if sim.success else 1
