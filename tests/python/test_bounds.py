"""Bounded memory and input size, and strict parsing, from Python: every bad
input raises a graspless error; nothing aborts the interpreter."""

import json
import os
import resource
import threading

import pytest

import graspless
from conftest import example

TEXT = example("tumbling").read_text()

# Peak resident memory (KiB on Linux) that a refusal may leave behind.
SMALL_KIB = 300 * 1024


def without_blocking(f):
    """Runs f on a daemon thread; fails if it has not returned in a minute
    (a guard against blocking forever, not a measure of speed)."""
    out = {}

    def run():
        try:
            out["value"] = f()
        except BaseException as e:  # noqa: BLE001 - handed back to the test
            out["error"] = e

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(60)
    assert not t.is_alive(), "reading the input blocked"
    if "error" in out:
        raise out["error"]
    return out.get("value")


@pytest.mark.parametrize("spacing", [1e-9, 1e-7])
def test_a_tiny_spacing_is_refused_without_allocating(tumbling, spacing):
    d = tumbling.to_dict()
    d["fingers"]["spacing"] = spacing
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == "fingers.spacing"
    assert "more than the 65536 the planner can index" in e.value.reason
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < SMALL_KIB


def test_a_lattice_over_the_memory_budget_is_refused(tumbling):
    d = tumbling.to_dict()
    d["fingers"]["spacing"] = 0.001
    d["planner"]["max_candidates"] = 10**12
    scene = graspless.Scene.from_dict(d)
    with pytest.raises(graspless.SceneError) as e:
        graspless.plan(scene, graph="eager")
    assert e.value.field == "planner.max_memory"
    # Lazily: the finger sets at the start and goal are counted before any
    # is evaluated.
    plan = graspless.plan(scene)
    assert plan.status == "over_budget"
    assert plan.reason.startswith("planner.max_memory: the lattice points' geometry and the finger sets")
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < SMALL_KIB


def test_a_search_past_the_memory_budget_is_a_status_not_an_error():
    scene = graspless.Scene.from_toml(str(example("step"))).with_overrides(
        {"planner.max_memory": 20_000_000})
    plan = graspless.plan(scene)
    assert plan.status == "over_budget"
    assert "planner.max_memory: the search holds" in plan.reason
    assert "in the attempt k = 8" in plan.reason
    assert plan.stats["lp_solves"] > 0


def test_gm_refuses_a_huge_lattice_with_a_small_peak(gm):
    r = gm("plan", str(example("tumbling")), "-q", "--set", "fingers.spacing=0.001",
           "--set", "planner.max_candidates=1000000000000")
    assert r.returncode == 8, r.stderr
    assert "planner.max_memory" in r.stdout
    r = gm("check", str(example("tumbling")), "--set", "fingers.spacing=1e-9")
    assert r.returncode == 2 and "fingers.spacing" in r.stderr, r.stderr
    assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss < SMALL_KIB


def test_a_fifo_without_a_writer_is_refused_at_once(tmp_path):
    fifo = tmp_path / "scene.fifo"
    os.mkfifo(fifo)
    with pytest.raises(graspless.SceneError) as e:
        without_blocking(lambda: graspless.Scene.from_toml(fifo))
    assert "FIFO" in e.value.reason and e.value.file


def test_a_device_and_a_huge_file_are_refused(tmp_path):
    with pytest.raises(graspless.SceneError) as e:
        without_blocking(lambda: graspless.Scene.from_toml("/dev/zero"))
    assert "character device" in e.value.reason
    huge = tmp_path / "huge.toml"
    with open(huge, "wb") as f:
        f.truncate(64 * 1024 * 1024 + 1)
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_toml(huge)
    assert "input limit" in e.value.reason
    with pytest.raises(graspless.PlanFileError):
        graspless.Plan.from_json(" " * (64 * 1024 * 1024 + 1))


@pytest.mark.parametrize(
    "old,new",
    [
        ("vertices = [[-2.0, -1.0],", "vertices = [[-2, -1, 5],"),
        ("pose = [0.0, 1.0, 0.0]", "pose = [0, 1, 0, 99]"),
    ],
)
def test_truncated_arrays_are_refused_in_text(old, new):
    assert old in TEXT
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_str(TEXT.replace(old, new))
    assert "invalid length" in e.value.reason


def test_truncated_arrays_are_refused_in_dicts(tumbling):
    d = tumbling.to_dict()
    d["start"]["pose"] = [0, 1, 0, 99]
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field.startswith("start.pose")


def test_control_characters_and_duplicate_contacts(tumbling):
    d = tumbling.to_dict()
    d["state"][0]["name"] = "piv\x1b[2Jot"
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == "state[0].name"
    assert "\x1b" not in str(e.value)
    d = tumbling.to_dict()
    d["state"][0]["contacts"] = d["state"][0]["contacts"] * 2
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == "state[0].contacts[1]"
    assert "duplicated contact" in e.value.reason


def test_an_inconsistent_plan_is_refused(tumbling_plan):
    good = json.loads(tumbling_plan.to_json())
    bad = json.loads(json.dumps(good))
    bad["steps"][1]["fingers"].pop()
    with pytest.raises(graspless.PlanFileError) as e:
        graspless.Plan.from_json(json.dumps(bad))
    assert "steps[1].fingers" in e.value.reason
    bad = json.loads(json.dumps(good))
    bad["scene"]["object"]["weight"] = -1
    with pytest.raises(graspless.PlanFileError) as e:
        graspless.Plan.from_json(json.dumps(bad))
    assert "scene.object.weight" in e.value.reason
    bad = json.loads(json.dumps(good))
    bad["steps"][0]["pose"][0] = float("nan")
    with pytest.raises(graspless.PlanFileError):
        graspless.Plan.from_json(json.dumps(bad))
