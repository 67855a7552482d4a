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
