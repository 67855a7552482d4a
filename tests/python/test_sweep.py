"""A parameter sweep over environment friction fanned out to processes: Scenes
go to the workers and Plans come back by pickling."""

import multiprocessing

import pytest

import graspless


def plan_at(scene: graspless.Scene, mu: float) -> graspless.Plan:
    """The scene planned with environment friction mu, on one thread."""
    d = scene.to_dict()
    d["friction"]["environment"] = mu
    return graspless.plan(graspless.Scene.from_dict(d), threads=1)


def test_friction_sweep_in_processes(tumbling, tumbling_plan):
    frictions = [0.3, 0.5, 0.6]
    # spawn, not fork: the parent's planner threads do not survive a fork.
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        plans = pool.starmap(plan_at, [(tumbling, mu) for mu in frictions])
    assert [p.scene.to_dict()["friction"]["environment"] for p in plans] == frictions
    for p in plans:
        assert isinstance(p, graspless.Plan)
        assert p.status in ("found", "invalid_start", "invalid_goal", "no_path")
        assert p.stats["threads"] == 1
    # The example's own friction gives the example's plan.
    at_half = plans[1]
    assert at_half.status == "found"
    assert at_half.steps == tumbling_plan.steps
    assert at_half.cost == pytest.approx(tumbling_plan.cost, rel=1e-12)
