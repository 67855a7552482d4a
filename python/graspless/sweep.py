"""Parameter sweeps: one plan per set of scene overrides, on any executor.

``sweep(scene, overrides)`` plans ``scene.with_overrides(o)`` for each dict
``o`` of ``overrides`` and returns the plans in the same order. Every override
set is applied and validated before anything is submitted, so a misspelt key
fails at once, naming the key.

The work goes to ``executor``, any :class:`concurrent.futures.Executor`: by
default a local process pool (``spawn`` start method; the planner's threads
do not survive a ``fork``). Scenes travel to the workers and plans come back
by pickling. A dask.distributed cluster is one more executor::

    from dask.distributed import Client
    with Client("scheduler-address:8786") as client:
        plans = graspless.sweep(scene, overrides, executor=client.get_executor())
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from typing import Any, List, Literal, Mapping, Optional, Sequence

from ._graspless import Plan, Scene, plan


def _plan_one(
    scene: Scene,
    threads: Optional[int],
    solver: Optional[Literal["dense", "clarabel"]],
    graph: Optional[Literal["lazy", "eager"]],
) -> Plan:
    return plan(scene, threads=threads, solver=solver, graph=graph)


def sweep(
    scene: Scene,
    overrides: Sequence[Mapping[str, Any]],
    executor: Optional[concurrent.futures.Executor] = None,
    *,
    threads: Optional[int] = 1,
    solver: Optional[Literal["dense", "clarabel"]] = None,
    graph: Optional[Literal["lazy", "eager"]] = None,
) -> List[Plan]:
    """Plans ``scene`` under each override set of ``overrides`` and returns the
    plans in order.

    ``overrides`` holds dicts in the ``gm --set`` syntax, for example
    ``{"friction.environment": 0.3, "fingers.spacing": 0.2}``. ``threads`` is
    each plan's worker threads (1 by default: the executor supplies the
    parallelism); ``solver`` and ``graph`` as in :func:`plan`. Raises ``SceneError`` naming
    the key before any planning when an override set is invalid.
    """
    if isinstance(overrides, Mapping):
        raise TypeError("overrides is a list of dicts, one per plan")
    scenes = [scene.with_overrides(dict(o)) for o in overrides]
    if not scenes:
        return []
    if executor is None:
        context = multiprocessing.get_context("spawn")
        workers = min(len(scenes), multiprocessing.cpu_count() or 1)
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            return _run(pool, scenes, threads, solver, graph)
    return _run(executor, scenes, threads, solver, graph)


def _run(
    executor: concurrent.futures.Executor,
    scenes: List[Scene],
    threads: Optional[int],
    solver: Optional[Literal["dense", "clarabel"]],
    graph: Optional[Literal["lazy", "eager"]],
) -> List[Plan]:
    futures = [executor.submit(_plan_one, s, threads, solver, graph) for s in scenes]
    return [f.result() for f in futures]
