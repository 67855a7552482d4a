"""What `gm check` and `gm plan` print, from Python: `check()`, `Plan.report()`,
and the Jupyter displays of scenes and plans."""

import json
import xml.etree.ElementTree as ET

import pytest

import graspless
from conftest import example

CHECKED = ["tumbling", "slide-tumble-slide", "book", "corner", "tasks/box-quarter-turn"]


@pytest.mark.parametrize("name", CHECKED)
def test_check_prints_what_gm_check_prints(gm, name):
    scene = graspless.Scene.from_toml(str(example(name)))
    run = gm("check", str(example(name)))
    assert run.returncode == 0, run.stderr
    report = graspless.check(scene)
    assert str(report) == run.stdout
    assert repr(report) == run.stdout
    assert report.exit_code == 0
    # The data is the text's: the total is the sum over the states.
    assert report.candidates == sum(s["candidates"] for s in report.states)
    assert [s["name"] for s in report.states] == scene.states
    for s in report.states:
        assert f"state {s['name']}: {s['dof']} DOF" in run.stdout
    # Plain, JSON-ready values.
    assert json.loads(json.dumps(report.to_dict())) == report.to_dict()


def test_check_counts_the_tumbling_lattice_by_hand(tumbling):
    report = graspless.check(tumbling)
    # Perimeter 12 at spacing 0.2: 60 cells; θ from 0 to -90 in steps of 3:
    # 31 lattice points; two fingers: 60^2 placements each.
    assert report.fingers == {"count": 2, "radius": 1.0, "cells": 60}
    assert report.object == {"vertices": 4, "perimeter": 12.0, "weight": 1.0}
    (pivot,) = report.states
    assert pivot["theta"] == {"kind": "range", "count": 31, "from": 0.0, "to": -90.0}
    assert pivot["slide"] == {"kind": "fixed", "value": 2.0}
    assert pivot["lattice_points"] == 31
    assert report.candidates == 31 * 60**2 == report.planned_candidates
    assert report.contact_states is None and report.invalid is None
    assert report.near_misses == []
    m = report.memory
    assert m["max_memory"] == 4 * 2**30
    assert m["sampling_bytes"] < m["worst_case_bytes"]
    assert report.file == str(example("tumbling"))
    # Built without a file, the scene is named as gm names it.
    assert str(graspless.check(graspless.Scene.from_str(tumbling.to_toml()))).startswith("scene: ok\n")


def test_check_warns_of_a_lattice_over_the_node_budget(gm, tumbling):
    scene = tumbling.with_overrides({"planner.max_candidates": 1000})
    report = graspless.check(scene)
    assert report.memory is None
    assert ("warning: the lattice has 111600 candidates, more than planner.max_candidates = 1000: "
            "`gm plan --graph eager` will refuse it; the lazy search (the default) stops once it "
            "has evaluated 1000 finger sets in an attempt") in str(report)
    run = gm("check", str(example("tumbling")), "--set", "planner.max_candidates=1000")
    assert str(report) == run.stdout


def test_check_of_an_endpoint_touching_nothing_exits_3_as_gm_does(gm):
    scene = graspless.Scene.from_toml(str(example("generated-tumbling")))
    lifted = scene.with_overrides({"start.pose": [0.0, 2.0, 0.0]})
    report = graspless.check(lifted)
    run = gm("check", str(example("generated-tumbling")), "--set", "start.pose=[0.0, 2.0, 0.0]")
    assert run.returncode == 3 == report.exit_code
    assert str(report) == run.stdout
    assert report.invalid["endpoint"] == "start"
    assert "touches nothing" in report.invalid["reason"]


def test_check_refuses_what_gm_check_refuses(tumbling):
    # Over the memory budget: an error (gm check exits 2), not a panic.
    with pytest.raises(graspless.SceneError) as e:
        graspless.check(tumbling.with_overrides({"planner.max_memory": 1000}))
    assert e.value.field == "planner.max_memory"
    with pytest.raises(TypeError):
        graspless.check("examples/tumbling.toml")  # type: ignore[arg-type]
    # A NUL byte is named as such, with its key.
    text = tumbling.to_toml().replace("weight = 1.0", "weight = 1.0\0", 1)
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_str(text)
    assert e.value.field == "object.weight"
    assert "NUL byte" in e.value.reason
    # From Python a NUL arrives escaped in a string: the value's type is wrong.
    with pytest.raises(graspless.SceneError) as e:
        tumbling.with_overrides({"planner.d_min": "0.05\0"})
    assert e.value.field == "planner.d_min"


def test_plan_report_is_what_gm_plan_prints(gm, tumbling, tumbling_plan):
    run = gm("plan", str(example("tumbling")), "--quiet")
    assert run.returncode == 0, run.stderr
    ours = tumbling_plan.report().splitlines()
    theirs = run.stdout.splitlines()
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs):
        if a.startswith("seconds:"):
            assert b.startswith("seconds:")
        elif a.startswith("memory:"):
            # The process's peak is gm's own; Python leaves it out.
            assert b.startswith(a + "; process peak "), (a, b)
        else:
            assert a == b
    assert ours[0] == "status: found"


def test_plan_displays_in_jupyter(tumbling_plan):
    svg = tumbling_plan._repr_svg_()
    assert svg == tumbling_plan.to_svg()
    assert ET.fromstring(svg).tag.endswith("svg")
    html = tumbling_plan._repr_html_()
    assert "<html" in html and "</html>" in html
    # The page carries the plan it animates.
    assert '"status":"found"' in html.replace(" ", "")


def test_a_plan_without_steps_still_displays(tumbling):
    plan = graspless.plan(tumbling.with_overrides({"start.pose": [0.0, 1.5, 0.0]}))
    assert plan.status == "invalid_start"
    assert ET.fromstring(plan._repr_svg_()).tag.endswith("svg")
    assert "</html>" in plan._repr_html_()
    assert plan.report().startswith("status: invalid_start\nreason: ")


def test_scene_displays_as_gm_check_draws_it(gm, tmp_path):
    path = example("slide-tumble-slide")
    out = tmp_path / "scene.svg"
    run = gm("check", str(path), "--svg", str(out))
    assert run.returncode == 0, run.stderr
    scene = graspless.Scene.from_toml(str(path))
    assert scene._repr_svg_() == out.read_text()
    root = ET.fromstring(scene._repr_svg_())
    assert root.tag.endswith("svg")
    # A scene without a file, and one over the memory budget, draw too.
    bare = graspless.Scene.from_str(scene.to_toml())
    assert ET.fromstring(bare._repr_svg_()).tag.endswith("svg")
    over = scene.with_overrides({"planner.max_memory": 1000})
    assert ET.fromstring(over._repr_svg_()).tag.endswith("svg")


@pytest.mark.parametrize("name", ["tumbling", "book", "generated-tumbling"])
def test_states_report_is_what_gm_states_prints(gm, name):
    scene = graspless.Scene.from_toml(str(example(name)))
    run = gm("states", str(example(name)))
    assert run.returncode == 0, run.stderr
    assert scene.states_report() == run.stdout
    graph = scene.contact_states()
    if graph is None:
        assert "written by hand" in run.stdout
    else:
        assert f"{len(graph['states'])} contact states generated" in run.stdout
