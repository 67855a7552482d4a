"""Plans executed in MuJoCo (graspless.simulate): the shipped examples' outcomes, plans broken
on purpose that must fail, a friction sweep against the planner's own verdict, and the model's
mass, inertia and statics against hand-derived values."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import graspless
from graspless.simulation import convex_pieces, mjcf, plan_holds

from conftest import example

mujoco = pytest.importorskip("mujoco")

SAMPLES = 3

# Examples whose plans succeed in simulation (within 5 % / 5° of the goal, never more than
# 10 % / 10° off the path), and those that fail, with the first phase that strays and a
# phrase of its mechanical cause; the README's table lists the same. `step` is left out here
# only because its plan takes 15 s to make; `scripts/simulate-examples.py` runs it.
SUCCEED = [
    "tumbling",
    "generated-tumbling",
    "tumbling-three-fingers",
    "l-bracket",
    "generated-slide-tumble-slide",
    "corner",
    "hexagon",
]
FAIL = {
    "slide-tumble-slide": (12, "slip at the contact with `floor` meant to stick"),
    "u-channel": (4, "lost contact"),
    "book": (24, "lost contact"),
    # Never 10 % off the path, but ends 9 % of its size short: the fingers slide along the
    # object during the last slide, which the plan carries almost off the floor.
    "t-shape": (None, "finger 0 slipped on the object"),
}

_plans = {}


def planned(name: str) -> graspless.Plan:
    if name not in _plans:
        p = graspless.plan(graspless.Scene.from_toml(example(name)))
        assert p.status == "found", (name, p.reason)
        _plans[name] = p
    return _plans[name]


@pytest.mark.parametrize("name", SUCCEED)
def test_examples_that_succeed(name):
    sim = graspless.simulate(planned(name), samples=SAMPLES)
    assert sim.success, sim.summary()
    assert sim.first_stray is None and sim.reason is None
    assert sim.max_position_error <= 0.10 and sim.max_angle_error <= 10.0
    assert sim.final_position_error <= 0.05 and sim.final_angle_error <= 5.0
    assert [p.phase for p in sim.phases] == list(range(1, len(planned(name).steps)))
    assert not any(p.strays for p in sim.phases)


@pytest.mark.parametrize("name", sorted(FAIL))
def test_examples_that_fail_name_phase_and_cause(name):
    phase, cause = FAIL[name]
    sim = graspless.simulate(planned(name), samples=SAMPLES)
    assert not sim.success
    assert sim.first_stray == phase, sim.reason
    assert cause in sim.reason, sim.reason
    if phase is None:
        assert sim.final_position_error > 0.05 or sim.final_angle_error > 5.0
        assert "the error grows most in phase" in sim.reason
        return
    assert f"phase {phase} " in sim.reason
    report = next(p for p in sim.phases if p.phase == phase)
    assert report.strays and cause in report.cause


def test_low_environment_friction_breaks_the_tumble():
    """The tumbling plan needs μ_env of about 0.39 at its start: at 0.2 the pivot slips."""
    sim = graspless.simulate(planned("tumbling"), samples=SAMPLES, friction=0.2)
    assert not sim.success
    assert sim.friction == (0.2, 0.5)
    assert "slip at the contact with `floor` meant to stick" in sim.reason
    assert sim.first_stray is not None and sim.first_stray <= 5


def test_low_finger_friction_breaks_the_tumble():
    sim = graspless.simulate(planned("tumbling"), samples=SAMPLES, friction={"fingers": 0.1})
    assert not sim.success
    assert sim.friction == (0.5, 0.1)
    assert "slipped on the object" in sim.reason or "lost contact" in sim.reason, sim.reason


def test_a_removed_finger_breaks_the_tumble():
    """Without finger 1 (its disk touches nothing) the other cannot tip the box alone."""
    sim = graspless.simulate(planned("tumbling"), samples=SAMPLES, without_fingers=[1])
    assert not sim.success
    assert sim.first_stray is not None and sim.first_stray <= 3, sim.reason
    assert "finger 1 lost contact" in sim.reason
    with pytest.raises(ValueError, match="without_fingers"):
        graspless.simulate(planned("tumbling"), without_fingers=[2])


def test_friction_sweep_agrees_with_the_planner():
    """Where the plan's configurations are stable at μ_env by the planner's LP, the
    simulation succeeds; where they are not, it fails."""
    plan = planned("tumbling")
    outcomes = []
    for mu in (0.3, 0.35, 0.4, 0.5, 0.7):
        holds, _ = plan_holds(plan, mu)
        sim = graspless.simulate(plan, samples=SAMPLES, friction=mu)
        outcomes.append((mu, holds, sim.success))
        assert sim.success == holds, (mu, holds, sim.summary())
    assert any(h for _, h, _ in outcomes) and not all(h for _, h, _ in outcomes)


def test_model_mass_inertia_and_pieces_by_hand():
    plan = planned("tumbling")
    m = mujoco.MjModel.from_xml_string(mjcf(plan))
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    mass = 1.0 / 9.81  # weight 1 under g = 9.81
    assert m.body_mass[body] == pytest.approx(mass, rel=1e-9)
    # A 4 x 2 box about its centroid: m (a² + b²) / 12 about the hinge (MuJoCo y); the prism's
    # depth w is the object's size, sqrt(5), which gives the other two principal moments.
    w2 = 5.0
    expected = sorted([mass * (16 + 4) / 12, mass * (4 + w2) / 12, mass * (16 + w2) / 12])
    assert sorted(m.body_inertia[body]) == pytest.approx(expected, rel=1e-9)
    assert m.opt.timestep <= 0.002
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert all(m.pair_dim == 3)
    # The hinge's axis and the slides make the joint values the plan's pose.
    assert [m.jnt_type[j] for j in range(3)] == [
        mujoco.mjtJoint.mjJNT_SLIDE,
        mujoco.mjtJoint.mjJNT_SLIDE,
        mujoco.mjtJoint.mjJNT_HINGE,
    ]
    # Friction per pair: object-floor μ_env, object-finger μ_fingers.
    lbr = mujoco.MjModel.from_xml_string(mjcf(planned("l-bracket"), friction={"environment": 0.3, "fingers": 0.7}))
    names = [mujoco.mj_id2name(lbr, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(lbr.ngeom)]
    assert sum(n.startswith("object") for n in names) == 2  # the L is two convex pieces
    for k in range(lbr.npair):
        a = names[lbr.pair_geom1[k]]
        b = names[lbr.pair_geom2[k]]
        mu = lbr.pair_friction[k][0]
        if a.startswith("env") and b.startswith("object"):
            assert mu == pytest.approx(0.3)
        if a.startswith("finger") and b.startswith("object"):
            assert mu == pytest.approx(0.7)


def test_convex_pieces_cover_the_polygon():
    for poly in (
        [[-1.1, -1.1], [1.9, -1.1], [1.9, -0.1], [-0.1, -0.1], [-0.1, 1.9], [-1.1, 1.9]],
        [[-1.0, 0.0], [1.0, 0.0], [1.0, 1.2], [0.6, 1.2], [0.6, 0.4], [-0.6, 0.4], [-0.6, 1.2], [-1.0, 1.2]],
        [[-1.5, 0.0], [1.5, 0.0], [1.5, 0.8], [0.4, 0.8], [0.4, 2.0], [-0.4, 2.0], [-0.4, 0.8], [-1.5, 0.8]],
    ):
        pieces = convex_pieces(poly)
        p = np.asarray(poly)
        area = 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))
        total = 0.0
        for q in pieces:
            n = len(q)
            cross = [
                (q[(i + 1) % n][0] - q[i][0]) * (q[(i + 2) % n][1] - q[(i + 1) % n][1])
                - (q[(i + 1) % n][1] - q[i][1]) * (q[(i + 2) % n][0] - q[(i + 1) % n][0])
                for i in range(n)
            ]
            assert min(cross) >= -1e-12  # convex, counter-clockwise
            total += 0.5 * (np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(np.roll(q[:, 0], -1), q[:, 1]))
        assert total == pytest.approx(area, rel=1e-12)
        assert len(pieces) < len(poly) - 2  # merged, not just triangles


def test_statics_at_rest_and_forces_against_the_plan():
    """At the goal the object rests: the simulated contact forces balance the weight, and each
    finger's force is near the plan's (the same force rule, a different solver)."""
    sim = graspless.simulate(planned("tumbling"), samples=SAMPLES)
    last = sim.phases[-1]
    total = np.sum(last.finger_forces, axis=0) + np.asarray(last.environment_force)
    assert total == pytest.approx([0.0, 1.0], abs=0.05)
    for sim_f, plan_f in zip(last.finger_forces, last.planned_finger_forces):
        assert np.linalg.norm(np.subtract(sim_f, plan_f)) < 0.1 * 10.0  # a tenth of f_max


def test_seed_perturbs_the_start_and_is_reproducible():
    plan = planned("tumbling")
    a = graspless.simulate(plan, samples=SAMPLES, seed=3)
    b = graspless.simulate(plan, samples=SAMPLES, seed=3)
    exact = graspless.simulate(plan, samples=SAMPLES)
    assert a.series["x"][0] == b.series["x"][0]
    assert a.series["x"][0] != exact.series["x"][0]
    assert a.success == b.success and a.max_position_error == b.max_position_error


def test_outputs_csv_html_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    sim = graspless.simulate(planned("tumbling"), samples=SAMPLES, frames=20)
    sim.to_csv(tmp_path / "s.csv")
    header = (tmp_path / "s.csv").read_text().splitlines()[0].split(",")
    assert header[:11] == [
        "time", "t", "phase", "x_plan", "y_plan", "theta_plan", "x", "y", "theta", "position_error", "angle_error",
    ]
    assert "fx_plan_1" in header and "touch_1" in header
    sim.to_html(tmp_path / "s.html")
    page = (tmp_path / "s.html").read_text()
    assert "const frames" in page and "<circle" in page
    assert len(sim.frames) >= 20
    fig = sim.plot()
    assert len(fig.axes) == 4
    d = sim.to_dict()
    assert json.loads(json.dumps(d))["success"] is True


def test_command_line(tmp_path):
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(planned("tumbling").to_json())
    html, csv, out = tmp_path / "o.html", tmp_path / "o.csv", tmp_path / "o.json"
    run = subprocess.run(
        [sys.executable, "-m", "graspless.simulate", str(plan_file), "--html", str(html), "--csv", str(csv),
         "--json", str(out), "--samples", "3"],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "success" in run.stdout and html.is_file() and csv.is_file()
    assert json.loads(out.read_text())["success"] is True
    low = subprocess.run(
        [sys.executable, "-m", "graspless.simulate", str(plan_file), "--samples", "3", "--friction-environment", "0.2"],
        capture_output=True, text=True,
    )
    assert low.returncode == 1 and "FAILURE" in low.stdout
    missing = subprocess.run(
        [sys.executable, "-m", "graspless.simulate", str(tmp_path / "nope.json")], capture_output=True, text=True
    )
    assert missing.returncode == 2 and "nope.json" in missing.stderr


def test_bad_arguments_and_plans_without_a_path():
    plan = planned("tumbling")
    with pytest.raises(ValueError, match="engine"):
        graspless.simulate(plan, engine="bullet")
    with pytest.raises(ValueError, match="samples"):
        graspless.simulate(plan, samples=0)
    with pytest.raises(ValueError, match="friction.environment"):
        graspless.simulate(plan, friction=-0.1)
    with pytest.raises(ValueError, match="friction: unknown key"):
        graspless.simulate(plan, friction={"floor": 0.3})
    none = graspless.plan(graspless.Scene.from_toml(example("tumbling")).with_overrides({"friction.environment": 0.05}))
    assert none.status != "found"
    sim = graspless.simulate(none)
    assert not sim.success and none.status in sim.reason and sim.phases == []
    assert math.isnan(sim.max_position_error)
