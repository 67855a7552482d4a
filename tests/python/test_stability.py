"""`graspless.stability` on hand-checked configurations of the tumbling box.

The box is 4 x 2 with vertices (-2, -1), (2, -1), (2, 1), (-2, 1) and weight 1;
in state `pivot` its vertex 1 stays at (2, 0) on the floor and the box turns by
theta. Arc lengths u run counter-clockwise from vertex 0: the bottom edge is
0..4, the right edge 4..6, the top edge 6..10 and the left edge 10..12.
"""

import json
import math

import numpy as np
import pytest

import graspless


def rotate(theta_deg, p):
    c, s = math.cos(math.radians(theta_deg)), math.sin(math.radians(theta_deg))
    return np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])


def world(theta_deg, p):
    """Object point p at pivot angle theta: vertex 1 = (2, -1) sits at (2, 0)."""
    origin = np.array([2.0, 0.0]) - rotate(theta_deg, (2.0, -1.0))
    return origin + rotate(theta_deg, p)


THETA = -30.0
# u = 7.75 is (0.25, 1) on the top edge, u = 10.25 is (-2, 0.75) on the left edge.
FINGERS = [7.75, 10.25]


@pytest.fixture(scope="module")
def held(tumbling):
    return graspless.stability(tumbling, "pivot", {"theta": THETA}, FINGERS)


def test_pose_and_contact_geometry(held):
    origin = world(THETA, (0.0, 0.0))
    np.testing.assert_allclose(held.pose, [origin[0], origin[1], THETA], atol=1e-12)
    # By hand: origin = (2, 0) - R(-30°)(2, -1) = (2 - sqrt(3) + 1/2, 1 + sqrt(3)/2).
    np.testing.assert_allclose(held.pose[:2], [2.5 - math.sqrt(3), 1 + math.sqrt(3) / 2], atol=1e-12)
    np.testing.assert_allclose(held.centroid, origin, atol=1e-12)
    c = held.contacts
    assert len(c) == 3
    assert c.kinds == ["environment", "finger", "finger"]
    assert c.elements == ["floor", None, None]
    assert c.fingers == [None, 0, 1]
    assert c.modes == ["stick"] * 3
    expected_points = [(2.0, 0.0), world(THETA, (0.25, 1.0)), world(THETA, (-2.0, 0.75))]
    np.testing.assert_allclose(c.points, expected_points, atol=1e-12)
    # Inward normals: up from the floor, down from the top edge, right from the left edge.
    expected_normals = [(0.0, 1.0), rotate(THETA, (0.0, -1.0)), rotate(THETA, (1.0, 0.0))]
    np.testing.assert_allclose(c.normals, expected_normals, atol=1e-12)
    np.testing.assert_allclose(held.finger_points, expected_points[1:], atol=1e-12)
    # Disk centres lie one radius outside the contact points.
    np.testing.assert_allclose(
        held.finger_centers, np.array(expected_points[1:]) - np.array(expected_normals[1:]), atol=1e-12
    )
    np.testing.assert_allclose(c.mu, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(c.fmax, [10.0, 10.0, 10.0])


def test_forces_balance_gravity_inside_the_cones(held):
    assert held.status == "stable"
    assert held.d > 0
    assert held.reason is None
    f, p, n = held.contacts.forces, held.contacts.points, held.contacts.normals
    weight = np.array([0.0, -1.0])
    np.testing.assert_allclose(f.sum(axis=0) + weight, 0.0, atol=1e-6)
    r = p - held.centroid
    moment = (r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]).sum()
    assert moment == pytest.approx(0.0, abs=1e-6)
    for force, normal in zip(f, n):
        fn = float(np.dot(force, normal))
        ft = float(np.dot(force, (-normal[1], normal[0])))
        assert 0.0 <= fn <= 10.0 + 1e-9
        assert abs(ft) <= 0.5 * fn + 1e-9


def test_agrees_with_gm_stability(held, gm):
    from conftest import example

    run = gm(
        "stability", str(example("tumbling")), "--state", "pivot", "--coords", f"theta={THETA}",
        "--fingers", ",".join(map(str, FINGERS)), "--json",
    )
    assert run.returncode == 0, run.stderr
    assert held.to_dict() == json.loads(run.stdout)


def test_sliding_floor_contact_pushes_against_the_motion(tumbling):
    # Moving right, the floor contact at vertex 1 slides: its friction force is
    # -mu * fn along x, at the edge of the cone.
    s = graspless.stability(tumbling, "pivot", {"theta": THETA}, FINGERS, velocity=(1.0, 0.0, 0.0))
    assert s.contacts.modes == ["slide", "stick", "stick"]
    assert s.status == "stable"
    fx, fy = s.contacts.forces[0]
    assert fy > 0
    assert fx == pytest.approx(-0.5 * fy, abs=1e-6)
    # Turning about vertex 1 at rate w (deg per unit), the origin O moves at
    # w x (O - (2, 0)): vertex 1 stays, so its contact sticks and nothing changes.
    w = -3.0
    o = world(THETA, (0.0, 0.0)) - (2.0, 0.0)
    v = math.radians(w) * np.array([-o[1], o[0]])
    t = graspless.stability(tumbling, "pivot", {"theta": THETA}, FINGERS, velocity=(v[0], v[1], w))
    held = graspless.stability(tumbling, "pivot", {"theta": THETA}, FINGERS)
    assert t.contacts.modes == ["stick"] * 3
    assert t.d == pytest.approx(held.d, abs=1e-9)


def test_overlapping_fingers_are_invalid_geometry(tumbling):
    # Both on the left edge, 1 apart, with radius 1: the disks overlap.
    s = graspless.stability(tumbling, "pivot", {"theta": THETA}, [10.5, 11.5])
    assert s.status == "invalid_geometry"
    assert s.d is None
    assert "overlap" in s.reason
    assert len(s.contacts) == 0
    assert s.contacts.points.shape == (0, 2)
    assert s.contacts.forces.shape == (0, 2)


def test_finger_below_the_floor_is_invalid_geometry(tumbling):
    # Flat box (origin (0, 1)): u = 11.5 is (-2, -0.5), its disk centre (-3, 0.5)
    # reaches down to y = -0.5, into the floor.
    s = graspless.stability(tumbling, "pivot", {"theta": 0, "slide": 2}, [7.0, 11.5])
    assert s.status == "invalid_geometry"
    assert "finger 1 penetrates `floor`" == s.reason
    np.testing.assert_allclose(s.finger_centers[1], [-3.0, 0.5], atol=1e-12)


def test_finger_positions_wrap_around_the_perimeter(tumbling, held):
    wrapped = graspless.stability(tumbling, "pivot", {"theta": THETA}, [f + 12.0 for f in FINGERS])
    assert wrapped.d == held.d
    assert [f["u"] for f in wrapped.to_dict()["fingers"]] == FINGERS
    assert repr(held).startswith('Stability(status="stable"')


def test_a_held_coordinate_takes_any_value(tumbling):
    # The pivot state holds slide at 2; a query may put the corner at 3,
    # which shifts the object by 1 and leaves the statics on a flat floor.
    at_2 = graspless.stability(tumbling, "pivot", {"theta": THETA}, FINGERS)
    at_3 = graspless.stability(tumbling, "pivot", {"theta": THETA, "slide": 3.0}, FINGERS)
    assert at_3.pose[0] == pytest.approx(at_2.pose[0] + 1.0, abs=1e-12)
    assert at_3.d == pytest.approx(at_2.d, abs=1e-9)
