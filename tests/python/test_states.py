"""Generated contact states from Python: Scene.contact_states() and Plan.contact_states."""

import json
import pickle

import graspless

from conftest import corner_scene, example, toml_text

# The corner scene (conftest.corner_scene), its states generated.
CORNER = toml_text(corner_scene())


def test_scene_contact_states_is_gm_states_json(gm, tmp_path):
    scene = graspless.Scene.from_str(CORNER)
    report = scene.contact_states()
    assert set(report) == {"states", "edges", "start", "goal", "k", "paths", "attempts"}
    assert [s["name"] for s in report["states"]] == scene.states
    assert {"v1@floor", "e0@floor"} <= set(report["start"])
    assert "e1@floor+e2@wall" in report["goal"]
    # The 4 shortest paths, and those as cheap as the 4th.
    paths = report["paths"]
    assert report["k"] == 4 and len(paths) >= 4 and report["attempts"] == []
    assert all(abs(p["cost"] - paths[3]["cost"]) < 1e-6 for p in paths[4:])
    on_paths = {s for p in report["paths"] for s in p["states"]}
    assert {s["name"] for s in report["states"] if s["elaborated"]} == on_paths
    # The same as `gm states --json`.
    path = tmp_path / "corner.toml"
    path.write_text(CORNER)
    run = gm("states", str(path), "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout) == report
    # k follows planner.contact_paths.
    two = scene.with_overrides({"planner.contact_paths": 2}).contact_states()
    assert two["k"] == 2 and two["paths"][:2] == report["paths"][:2]
    assert all(abs(p["cost"] - paths[1]["cost"]) < 1e-6 for p in two["paths"][2:])
    # Hand-written states have no graph.
    assert graspless.Scene.from_toml(example("tumbling")).contact_states() is None


def test_plan_contact_states_round_trip(tumbling_plan):
    scene = graspless.Scene.from_str(CORNER)
    p = graspless.plan(scene, threads=2)
    assert p.status == "found"
    cs = p.contact_states
    before = scene.contact_states()
    for key in ("states", "edges", "start", "goal", "k", "paths"):
        assert cs[key] == before[key], key
    assert cs["attempts"] and cs["attempts"][-1]["status"] == "found"
    assert cs["attempts"][0] == {
        "k": 4,
        "states": sum(s["elaborated"] for s in before["states"]),
        "status": "found",
    }
    # Kept through JSON and pickling, and part of equality.
    again = graspless.Plan.from_json(p.to_json())
    assert again.contact_states == cs and again == p
    assert pickle.loads(pickle.dumps(p)).contact_states == cs
    changed = json.loads(p.to_json())
    changed["contact_states"]["k"] = 99
    assert graspless.Plan.from_json(json.dumps(changed)) != p
    # A plan of hand-written states has none.
    assert tumbling_plan.contact_states is None
    assert "contact_states" not in json.loads(tumbling_plan.to_json())
