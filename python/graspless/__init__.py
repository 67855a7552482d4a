"""Planning of graspless manipulation by multiple robot fingers.

A planar polygonal object rests on a polygonal environment under gravity with
Coulomb friction, and N disk fingers push, tumble and slide it (Maeda,
Kijimoto, Aiyama and Arai, ICRA 2001). The API mirrors the ``gm`` command:

- :class:`Scene` reads and validates a scene (``Scene.from_toml``,
  ``Scene.from_str``, ``Scene.from_dict``; ``scene.to_dict()``).
- :func:`stability` is ``gm stability``: the margin d and contact forces of
  one configuration, as a :class:`Stability`.
- :func:`check` is ``gm check``: the scene's lattice, budgets and warnings as
  a :class:`Check`, whose ``str()`` is the text ``gm check`` prints.
- :func:`plan` is ``gm plan``: a :class:`Plan` from the start to the goal pose
  (``plan.report()`` is what ``gm plan`` prints; in Jupyter a plan shows as
  its animated page and a scene as its picture).
- :func:`sweep` plans one scene under many override sets, on a local process
  pool or any ``concurrent.futures`` executor (a dask.distributed cluster's
  among them).
- :func:`simulate` executes a found plan in MuJoCo (``pip install
  'graspless[sim]'``) and reports whether the object follows it, as a
  :class:`Simulation`; ``python -m graspless.simulate PLAN.json`` from a shell.

Errors derive from :class:`GrasplessError`: :class:`SceneError` for a bad
scene, :class:`ArgumentError` for a bad query argument,
:class:`PlanFileError` for unreadable plan JSON and :class:`InternalError`
for a bug. Unreadable files raise the built-in ``OSError`` subclasses, and
Ctrl-C during :func:`plan` raises ``KeyboardInterrupt``.
"""

from ._graspless import (
    ArgumentError,
    Check,
    Contacts,
    GrasplessError,
    InternalError,
    Plan,
    PlanFileError,
    Scene,
    SceneError,
    Stability,
    __version__,
    check,
    plan,
    stability,
)
from .simulation import Simulation, simulate
from .sweep import sweep

__all__ = [
    "ArgumentError",
    "Check",
    "Contacts",
    "GrasplessError",
    "InternalError",
    "Plan",
    "PlanFileError",
    "Scene",
    "SceneError",
    "Simulation",
    "Stability",
    "__version__",
    "check",
    "plan",
    "simulate",
    "stability",
    "sweep",
]
