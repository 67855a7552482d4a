"""Planning from Python: agreement with `gm plan`, the arrays, JSON and pickling."""

import json
import pickle
import threading
import time

import numpy as np
import pytest

import graspless


def coarse(scene: graspless.Scene, **goal) -> graspless.Scene:
    """`scene` (the tumbling example) on a coarse lattice, which plans in a second."""
    d = scene.to_dict()
    d["fingers"]["spacing"] = 0.5
    d["state"][0]["theta"]["step"] = -6.0
    for key, pose in goal.items():
        d[key]["pose"] = pose
    return graspless.Scene.from_dict(d)


@pytest.mark.parametrize(
    "name, plan_fixture",
    [("tumbling", "tumbling_plan"), ("slide-tumble-slide", "slide_tumble_slide_plan")],
)
def test_examples_agree_with_gm_plan(name, plan_fixture, gm_plan_json, request):
    ours = request.getfixturevalue(plan_fixture)
    theirs = gm_plan_json(name)
    assert ours.status == theirs["status"] == "found"
    assert ours.regrasps == theirs["summary"]["regrasps"]
    assert ours.cost == pytest.approx(theirs["summary"]["cost"], rel=1e-12)
    assert len(ours.steps) == len(theirs["steps"])
    for a, b in zip(ours.steps, theirs["steps"]):
        assert (a["kind"], a["state"], a["coords"]) == (b["kind"], b["state"], b["coords"])
        assert [f["u"] for f in a["fingers"]] == [f["u"] for f in b["fingers"]]


def test_slide_tumble_slide_regrasps_twice(slide_tumble_slide_plan):
    # The paper's composite manipulation at mu_env = 0.2: sliding, tumbling
    # with two regrasps, sliding.
    p = slide_tumble_slide_plan
    kinds = [s["kind"] for s in p.steps]
    assert p.regrasps == kinds.count("regrasp") == 2
    assert {s["state"] for s in p.steps if s["kind"] == "regrasp"} == {"pivot"}
    assert kinds.count("transition") == 2
    assert [s["state"] for s in p.steps][0] == "lying"
    assert [s["state"] for s in p.steps][-1] == "standing"
    assert p.cost > 1e7


def test_arrays_are_the_steps(tumbling_plan):
    p = tumbling_plan
    steps = p.steps
    k, n = len(steps), p.scene.finger_count
    assert p.poses.shape == (k, 3)
    assert p.finger_points.shape == (k, n, 2)
    assert p.finger_forces.shape == (k, n, 2)
    assert p.poses.dtype == np.float64
    np.testing.assert_array_equal(p.poses, [s["pose"] for s in steps])
    np.testing.assert_array_equal(p.finger_points, [[f["point"] for f in s["fingers"]] for s in steps])
    forces = [[c["force"] for c in s["contacts"] if c["kind"] == "finger"] for s in steps]
    np.testing.assert_array_equal(p.finger_forces, forces)
    # Start and goal poses of the scene file.
    np.testing.assert_allclose(p.poses[0], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p.poses[-1], [3.0, 2.0, -90.0], atol=1e-12)
    # Fingers push: every finger force has a positive component along the
    # object's inward normal at its contact.
    for s in steps:
        for c in s["contacts"]:
            if c["kind"] == "finger":
                assert np.dot(c["force"], c["normal"]) >= -1e-9


def test_plan_summary_and_stats(tumbling_plan, tumbling):
    p = tumbling_plan
    assert p.reason is None
    assert p.scene == tumbling
    stats = p.stats
    assert stats["candidates"] >= stats["valid_nodes"] >= stats["usable_nodes"] > 0
    assert stats["solver"] == "dense"
    phases = {"lazy": {"poses"}, "eager": {"nodes", "arcs"}}[stats["graph"]]
    assert set(stats["seconds"]) >= phases | {"search", "total"}
    assert stats["nodes_evaluated"] > 0 and stats["nodes_expanded"] > 0
    assert repr(p).startswith('Plan(status="found"')


def test_json_matches_gm_plan_file(tumbling_plan, gm_plan_json):
    ours = json.loads(tumbling_plan.to_json())
    theirs = gm_plan_json("tumbling")
    assert ours.keys() == theirs.keys()
    assert ours["summary"] == theirs["summary"]
    assert ours["scene"] == theirs["scene"]
    # A `gm plan` file reads back as a Plan.
    read = graspless.Plan.from_json(json.dumps(theirs))
    assert read.status == "found"
    assert read.cost == tumbling_plan.cost
    np.testing.assert_array_equal(read.poses, tumbling_plan.poses)


def test_json_round_trip(tumbling_plan):
    again = graspless.Plan.from_json(tumbling_plan.to_json())
    assert again == tumbling_plan
    assert again.to_json() == tumbling_plan.to_json()


def test_pickle_round_trip(tumbling_plan):
    again = pickle.loads(pickle.dumps(tumbling_plan))
    assert again == tumbling_plan
    assert again is not tumbling_plan
    np.testing.assert_array_equal(again.finger_forces, tumbling_plan.finger_forces)
    other = json.loads(tumbling_plan.to_json())
    other["stats"]["lp_solves"] += 1
    assert again != graspless.Plan.from_json(json.dumps(other))


def test_equality_ignores_timings(tumbling_plan):
    d = json.loads(tumbling_plan.to_json())
    d["stats"]["seconds"] = {phase: t + 1.0 for phase, t in d["stats"]["seconds"].items()}
    slower = graspless.Plan.from_json(json.dumps(d))
    assert slower.stats["seconds"] != tumbling_plan.stats["seconds"]
    assert slower == tumbling_plan
    d["stats"]["seconds"] = {}
    assert graspless.Plan.from_json(json.dumps(d)) == tumbling_plan
    # Anything else still counts, statistics included.
    d["stats"]["lp_solves"] += 1
    assert graspless.Plan.from_json(json.dumps(d)) != tumbling_plan
    d = json.loads(tumbling_plan.to_json())
    d["steps"][1]["cost"] += 1e-9
    assert graspless.Plan.from_json(json.dumps(d)) != tumbling_plan


def test_invalid_goal_is_a_status_with_empty_arrays(tumbling):
    p = graspless.plan(coarse(tumbling, goal=[3.0, 2.0, -91.0]))
    assert p.status == "invalid_goal"
    assert "goal pose" in p.reason
    assert p.cost is None and p.regrasps == 0 and p.steps == []
    assert p.poses.shape == (0, 3)
    assert p.finger_points.shape == (0, 2, 2)
    assert p.finger_forces.shape == (0, 2, 2)
    assert pickle.loads(pickle.dumps(p)) == p


def test_invalid_start_is_a_status(tumbling):
    p = graspless.plan(coarse(tumbling, start=[0.0, 1.5, 0.0]))
    assert p.status == "invalid_start"
    assert "start pose" in p.reason


def test_threads_do_not_change_the_plan(tumbling):
    scene = coarse(tumbling)
    one, two = graspless.plan(scene, threads=1), graspless.plan(scene, threads=2)
    assert one.status == "found"
    assert one.steps == two.steps and one.cost == two.cost
    assert (one.stats["threads"], two.stats["threads"]) == (1, 2)
    # Planned again, only the timings differ: the plans are equal.
    assert graspless.plan(scene, threads=1) == one


def test_gil_is_released_while_planning(tumbling):
    scene = coarse(tumbling)
    # The reference solver makes the plan slow enough to count ticks.
    kwargs = {"threads": 1, "solver": "clarabel"}
    worker = threading.Thread(target=graspless.plan, args=(scene,), kwargs=kwargs)
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    # With the GIL held for the whole plan, this thread could not run at all.
    assert ticks > 20


def test_motion_forces_are_the_steps_motion(slide_tumble_slide_plan):
    p = slide_tumble_slide_plan
    steps = p.steps
    k, n = len(steps), p.scene.finger_count
    assert p.motion_forces.shape == (k, n, 2)
    assert p.motion_margins.shape == (k,)
    for i, s in enumerate(steps):
        m = s["motion"]
        if s["kind"] != "displace":
            assert m is None
            assert np.isnan(p.motion_forces[i]).all() and np.isnan(p.motion_margins[i])
            continue
        forces = [c["force"] for c in m["contacts"] if c["kind"] == "finger"]
        np.testing.assert_array_equal(p.motion_forces[i], forces)
        assert p.motion_margins[i] == m["d"] > 0
    # While the box slides on the floor its floor contacts slide, and the
    # fingers push differently from when it stands still.
    sliding = [
        i
        for i, s in enumerate(steps)
        if s["motion"] and any(c["mode"] == "slide" for c in s["motion"]["contacts"])
    ]
    assert sliding
    for i in sliding:
        assert not np.allclose(p.motion_forces[i], p.finger_forces[i], atol=1e-3)


def test_stats_count_transitions_per_pair(slide_tumble_slide):
    # The eager graph holds every transition arc; the lazy one counts those
    # the search relaxed.
    stats = graspless.plan(slide_tumble_slide, graph="eager").stats
    pairs = {(t["from"], t["to"]): t["count"] for t in stats["transitions"]}
    assert sum(pairs.values()) == stats["arcs"]["transition"]
    assert set(pairs) == {
        ("lying", "pivot"),
        ("pivot", "lying"),
        ("pivot", "standing"),
        ("standing", "pivot"),
    }
    assert pairs["lying", "pivot"] == pairs["pivot", "lying"]


def test_a_failed_plan_keeps_and_draws_what_the_start_reached(slide_tumble_slide):
    d = slide_tumble_slide.to_dict()
    d["fingers"]["spacing"] = 0.25
    p = graspless.plan(graspless.Scene.from_dict(d))
    assert p.status == "no_path"
    reached = json.loads(p.to_json())["reached"]
    assert reached["furthest"]["state"] == "pivot"
    assert reached["furthest"]["pose"][2] == -39.0
    figure = p.figure()
    samples = sum(len(s["poses"]) for s in reached["states"])
    assert len(figure["outlines"]) == samples + 1
    assert [o["name"] for o in figure["outlines"] if o["emphasis"]] == ["furthest reached"]

def test_without_regrasp_cost_the_cost_is_the_load_and_pickles(slide_tumble_slide, slide_tumble_slide_plan):
    d = slide_tumble_slide.to_dict()
    x = d["planner"].pop("regrasp_cost")
    scene = graspless.Scene.from_dict(d)
    assert "regrasp_cost" not in scene.to_dict()["planner"]
    p = graspless.plan(scene)
    weighted = slide_tumble_slide_plan
    assert p.status == "found" and p.regrasps == weighted.regrasps
    assert isinstance(p.cost, float) and np.isfinite(p.cost)
    assert p.cost == pytest.approx(weighted.cost - x * weighted.regrasps, rel=1e-9)
    assert json.loads(p.to_json())["summary"]["cost"] is not None
    again = pickle.loads(pickle.dumps(p))
    assert again == p and again.cost == p.cost


def test_a_regrasp_cost_that_swamps_the_load_is_refused(tumbling):
    d = tumbling.to_dict()
    d["planner"]["regrasp_cost"] = 1.7e308
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert "planner.regrasp_cost" in str(e.value)


def test_lazy_and_eager_graphs_give_the_same_plan(tumbling):
    scene = coarse(tumbling)
    lazy, eager = graspless.plan(scene, graph="lazy"), graspless.plan(scene, graph="eager")
    assert lazy.status == eager.status == "found"
    assert lazy.steps == eager.steps and lazy.cost == eager.cost and lazy.reason == eager.reason
    assert (lazy.stats["graph"], eager.stats["graph"]) == ("lazy", "eager")
    assert lazy.stats["lp_solves"] < eager.stats["lp_solves"]
    assert graspless.plan(scene).stats["graph"] == "lazy"
