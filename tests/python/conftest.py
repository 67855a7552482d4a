"""Fixtures: the example scenes, their plans, and the `gm` binary to compare with.

These tests run against the installed `graspless` package (`pip install .`),
never the source folder: `scripts/test.sh` builds the wheel into `.venv`.
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

import graspless

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def pytest_report_header(config):
    return f"graspless {graspless.__version__} from {Path(graspless.__file__).parent}"


def example(name: str) -> Path:
    """The path of an example scene file."""
    return EXAMPLES / f"{name}.toml"


def toml_value(v) -> str:
    """One TOML value: a number, string, bool, array or inline table."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    return repr(v)


def toml_text(scene: dict) -> str:
    """A scene as TOML text: each key a table, a list of dicts an array of tables."""
    lines = []
    for table, body in scene.items():
        rows, header = (body, f"[[{table}]]") if isinstance(body, list) else ([body], f"[{table}]")
        for row in rows:
            lines.append(header)
            lines += [f"{k} = {toml_value(v)}" for k, v in row.items()]
    return "\n".join(lines) + "\n"


def corner_scene() -> dict:
    """A 4 x 2 box on a floor in a corner with a wall at x = 5, without
    [[state]] tables: its contact states are generated. It lies at the start
    and stands in the corner at the goal. The same scene as the Rust tests'
    `SceneToml::corner()` (tests/common/scene.rs)."""
    return {
        "object": {"vertices": [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]], "weight": 1.0},
        "environment": [
            {"name": "floor", "half_plane": {"point": [0.0, 0.0], "normal": [0.0, 1.0]}},
            {"name": "wall", "half_plane": {"point": [5.0, 0.0], "normal": [-1.0, 0.0]}},
        ],
        "workspace": {"min": [-0.5, -1.0], "max": [6.0, 6.0]},
        "friction": {"environment": 0.5, "fingers": 0.5},
        "limits": {"environment_normal_force": 10.0, "finger_normal_force": 10.0},
        "fingers": {"count": 2, "radius": 1.0, "max_gap": 2.0, "spacing": 0.2},
        "planner": {"d_min": 0.05, "regrasp_cost": 1e7, "arc_samples": 3, "slide_step": 0.5},
        "start": {"pose": [2.0, 1.0, 0.0]},
        "goal": {"pose": [4.0, 2.0, -90.0]},
    }


def gm_binary():
    """The `gm` binary: $GM, else one built in the repository's target folder, else on PATH."""
    if os.environ.get("GM"):
        path = Path(os.environ["GM"])
        if not path.is_file():
            raise FileNotFoundError(f"GM={path} does not exist")
        return path
    for profile in ("release", "debug"):
        path = REPO / "target" / profile / "gm"
        if path.is_file():
            return path
    found = shutil.which("gm")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def gm():
    """Runs `gm` with arguments and returns the completed process."""
    binary = gm_binary()
    if binary is None:
        pytest.skip("no gm binary: build it with `cargo build -p gm-cli` or set GM")

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(binary), *args], capture_output=True, text=True)

    return run


@pytest.fixture(scope="session")
def tumbling() -> graspless.Scene:
    """The tumbling example (Maeda et al. 2001, figure 8)."""
    return graspless.Scene.from_toml(example("tumbling"))


@pytest.fixture(scope="session")
def slide_tumble_slide() -> graspless.Scene:
    """The slide-tumble-slide example (Maeda et al. 2001, figures 9 and 10)."""
    return graspless.Scene.from_toml(example("slide-tumble-slide"))


@pytest.fixture(scope="session")
def tumbling_plan(tumbling) -> graspless.Plan:
    """The tumbling example planned from Python."""
    return graspless.plan(tumbling)


@pytest.fixture(scope="session")
def slide_tumble_slide_plan(slide_tumble_slide) -> graspless.Plan:
    """The slide-tumble-slide example planned from Python."""
    return graspless.plan(slide_tumble_slide)


@pytest.fixture(scope="session")
def gm_plan_json(gm, tmp_path_factory):
    """`gm plan NAME --out` of an example, as parsed JSON (cached per example)."""
    cache = {}

    def plan(name: str) -> dict:
        if name not in cache:
            out = tmp_path_factory.mktemp("gm") / f"{name}.json"
            run = gm("plan", str(example(name)), "--out", str(out), "--quiet")
            assert out.is_file(), run.stderr
            cache[name] = json.loads(out.read_text())
        return cache[name]

    return plan
