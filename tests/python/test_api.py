"""The public API: docstrings everywhere, stubs that match the module, the installed package."""

import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import graspless


def public_objects():
    for name in graspless.__all__:
        obj = getattr(graspless, name)
        if name.startswith("__"):
            continue
        yield name, obj
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if not attr.startswith("_"):
                    yield f"{name}.{attr}", member


@pytest.mark.parametrize("name, obj", list(public_objects()), ids=lambda v: v if isinstance(v, str) else "")
def test_docstring(name, obj):
    assert (obj.__doc__ or "").strip(), f"{name} has no docstring"


def test_module_docstring():
    assert "graspless" in graspless.__doc__
    assert graspless.__version__


def test_stubs_match_the_module():
    pytest.importorskip("mypy")
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "graspless"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_package_ships_stubs_and_marker():
    folder = Path(graspless.__file__).parent
    assert (folder / "py.typed").is_file()
    assert (folder / "_graspless.pyi").is_file()
