"""Parameter sweeps: graspless.sweep on a local process pool, on a thread pool
and on a dask.distributed cluster give the plans of planning one by one."""

import concurrent.futures
import multiprocessing

import pytest

import graspless


def plan_at(scene: graspless.Scene, mu: float) -> graspless.Plan:
    """The scene planned with environment friction mu, on one thread."""
    d = scene.to_dict()
    d["friction"]["environment"] = mu
    return graspless.plan(graspless.Scene.from_dict(d), threads=1)


def same(a: graspless.Plan, b: graspless.Plan) -> None:
    assert a.status == b.status
    assert a.reason == b.reason
    assert a.steps == b.steps
    assert a.cost == b.cost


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


def test_with_overrides_sets_values_and_names_bad_keys(tumbling):
    s = tumbling.with_overrides({"friction.environment": 0.3, "fingers.spacing": 0.5})
    d = s.to_dict()
    assert d["friction"]["environment"] == 0.3
    assert d["fingers"]["spacing"] == 0.5
    assert tumbling.to_dict()["friction"]["environment"] == 0.5  # unchanged
    assert tumbling.with_overrides({}) == tumbling
    with pytest.raises(graspless.SceneError) as e:
        tumbling.with_overrides({"friction.enviroment": 0.3})
    assert "friction.enviroment" in str(e.value)
    with pytest.raises(graspless.SceneError) as e:
        tumbling.with_overrides({"friction.environment": -1.0})
    assert e.value.field == "friction.environment"
    with pytest.raises(graspless.ArgumentError):
        tumbling.with_overrides([("friction.environment", 0.3)])


def test_sweep_matches_plans_one_by_one(tumbling):
    overrides = [{"friction.environment": mu} for mu in (0.6, 0.5, 0.0)]
    plans = graspless.sweep(tumbling, overrides)
    assert len(plans) == 3
    for o, p in zip(overrides, plans):
        same(p, graspless.plan(tumbling.with_overrides(o), threads=1))
        assert p.scene.to_dict()["friction"]["environment"] == o["friction.environment"]
    assert plans[1].status == "found"
    assert plans[2].status == "invalid_start"  # no friction: nothing is stable


def test_sweep_checks_every_override_before_planning(tumbling):
    class Refuse(concurrent.futures.Executor):
        def submit(self, *args, **kwargs):
            raise AssertionError("nothing may run before every override is checked")

    with pytest.raises(graspless.SceneError) as e:
        graspless.sweep(
            tumbling,
            [{"friction.environment": 0.4}, {"planner.no_such_key": 1}],
            executor=Refuse(),
        )
    assert "planner.no_such_key" in str(e.value)
    with pytest.raises(TypeError):
        graspless.sweep(tumbling, {"friction.environment": 0.4})
    assert graspless.sweep(tumbling, []) == []


def test_sweep_on_any_executor(tumbling):
    overrides = [{"friction.environment": mu} for mu in (0.4, 0.5)]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        plans = graspless.sweep(tumbling, overrides, executor=pool)
    for o, p in zip(overrides, plans):
        same(p, graspless.plan(tumbling.with_overrides(o), threads=1))


def test_sweep_passes_the_graph_mode(tumbling):
    overrides = [{"friction.environment": 0.5}]
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        (eager,) = graspless.sweep(tumbling, overrides, executor=pool, graph="eager")
        (lazy,) = graspless.sweep(tumbling, overrides, executor=pool, graph="lazy")
        with pytest.raises(graspless.ArgumentError):
            graspless.sweep(tumbling, overrides, executor=pool, graph="sideways")
    assert eager.stats["graph"] == "eager" and lazy.stats["graph"] == "lazy"
    same(eager, lazy)


def test_sweep_on_a_dask_cluster(tumbling):
    # dask is the package's `dask` extra, which the test command installs.
    from dask import distributed

    overrides = [{"friction.environment": mu} for mu in (0.3, 0.5, 0.6)]
    local = [graspless.plan(tumbling.with_overrides(o), threads=1) for o in overrides]
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        plans = graspless.sweep(tumbling, overrides, executor=client.get_executor())
    assert len(plans) == 3
    for a, b in zip(plans, local):
        same(a, b)
        assert a.stats["threads"] == 1
