"""Every kind of bad input raises the right exception, with the field or argument named."""

import pickle

import pytest

import graspless
from conftest import example

TEXT = example("tumbling").read_text()


def test_exception_tree():
    for e in (graspless.SceneError, graspless.ArgumentError, graspless.PlanFileError, graspless.InternalError):
        assert issubclass(e, graspless.GrasplessError)
        assert e.__module__ == "graspless"
    assert issubclass(graspless.GrasplessError, Exception)


def test_missing_file_is_file_not_found():
    with pytest.raises(FileNotFoundError) as e:
        graspless.Scene.from_toml("no/such/scene.toml")
    assert e.value.filename == "no/such/scene.toml"


def test_toml_syntax_error_has_a_location():
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_str("version = 1\n[object\n")
    assert e.value.location == (2, 8)
    assert e.value.field == "object"
    assert e.value.file is None


def test_scene_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(TEXT.replace("count = 2", "count = 0"))
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_toml(path)
    assert e.value.file == str(path)
    assert e.value.field == "fingers.count"
    assert str(path) in str(e.value)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("environment = 0.5", "environment = -0.5", "friction.environment"),
        ("environment = 0.5", 'environment = "wet"', "friction.environment"),
        ("step = -3.0", "step = 0.0", "state[0].theta.step"),
        ("version = 1", "version = 2", "version"),
        ('on = "floor"', 'on = "ceiling"', "state[0].contacts[0].on"),
    ],
)
def test_bad_scene_text_names_the_field(old, new, field):
    assert old in TEXT
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_str(TEXT.replace(old, new, 1))
    assert e.value.field == field
    assert e.value.reason
    assert field in str(e.value)


def set_path(d, path, value):
    *parents, last = path
    for key in parents:
        d = d[key]
    if value is KeyError:
        del d[last]
    else:
        d[last] = value


@pytest.mark.parametrize(
    "path, value, field, words",
    [
        (("friction", "environment"), "wet", "friction.environment", "str"),
        (("friction", "environment"), float("nan"), "friction.environment", "finite"),
        (("friction", "wet"), 1.0, "friction.wet", "unknown field"),
        (("object", "weight"), KeyError, "object", "missing field `weight`"),
        (("object", "vertices"), [[0.0, 0.0], [1.0, 0.0]], "object.vertices", ""),
        (("state", 0, "theta", "step"), 0.0, "state[0].theta.step", "zero"),
        (("state", 0, "theta"), {"from": 0.0}, "state[0].theta", ""),
        (("fingers", "count"), -1, "fingers.count", ""),
        (("start", "pose"), [0.0, 1.0], "start.pose", ""),
        # A bow tie: its edges 0 and 2 cross.
        (("object", "vertices"), [[-2.0, -1.0], [2.0, 1.0], [2.0, -1.0], [-2.0, 1.0]], "object.vertices", "edges 0 and 2 meet"),
        (("object", "vertices"), [[-2.0, 1.0], [2.0, 1.0], [2.0, -1.0], [-2.0, -1.0]], "object.vertices", "clockwise"),
        (("object", "vertices"), [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], "object.vertices", "degenerate"),
    ],
)
def test_bad_scene_dict_names_the_field(tumbling, path, value, field, words):
    d = tumbling.to_dict()
    set_path(d, path, value)
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == field
    assert words in e.value.reason


@pytest.mark.parametrize("d", [[1, 2], 5, {1: 2}, None])
def test_scene_dict_that_is_no_table(d):
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == ""


@pytest.mark.parametrize(
    "state, coords, fingers, velocity, solver, name",
    [
        ("nope", {"theta": -30}, [7.75, 10.25], None, None, "state"),
        ("pivot", {"phi": -30}, [7.75, 10.25], None, None, "coords"),
        ("pivot", {}, [7.75, 10.25], None, None, "coords"),
        # Down into the floor at the pivot, and up off it.
        ("pivot", {"theta": -30}, [7.75, 10.25], [0.0, -1.0, 0.0], None, "velocity"),
        ("pivot", {"theta": -30}, [7.75, 10.25], [0.0, 1.0, 0.0], None, "velocity"),
        ("pivot", {"theta": float("nan")}, [7.75, 10.25], None, None, "coords"),
        ("pivot", {"theta": -30}, [7.75, 9.0, 10.25], None, None, "fingers"),
        ("pivot", {"theta": -30}, [7.75, float("inf")], None, None, "fingers"),
        ("pivot", {"theta": -30}, [7.75, 10.25], [1.0, 0.0], None, "velocity"),
        ("pivot", {"theta": -30}, [7.75, 10.25], [1.0, 0.0, float("nan")], None, "velocity"),
        ("pivot", {"theta": -30}, [7.75, 10.25], None, "simplex", "solver"),
    ],
)
def test_bad_stability_arguments(tumbling, state, coords, fingers, velocity, solver, name):
    with pytest.raises(graspless.ArgumentError) as e:
        graspless.stability(tumbling, state, coords, fingers, velocity=velocity, solver=solver)
    assert e.value.name == name
    assert e.value.reason
    assert str(e.value).startswith(f"{name}: ")


@pytest.mark.parametrize(
    "args",
    [
        ("pivot", {"theta": "a"}, [7.75, 10.25]),
        ("pivot", {"theta": -30}, "7.75,10.25"),
        ("pivot", [-30], [7.75, 10.25]),
        (3, {"theta": -30}, [7.75, 10.25]),
    ],
)
def test_wrong_argument_types_are_type_errors(tumbling, args):
    with pytest.raises(TypeError):
        graspless.stability(tumbling, *args)


def test_a_dict_is_not_a_scene(tumbling):
    with pytest.raises(TypeError):
        graspless.stability(tumbling.to_dict(), "pivot", {"theta": -30}, [7.75, 10.25])
    with pytest.raises(TypeError):
        graspless.plan(tumbling.to_dict())


@pytest.mark.parametrize("threads", [0, -1])
def test_bad_thread_count(tumbling, threads):
    with pytest.raises(graspless.ArgumentError) as e:
        graspless.plan(tumbling, threads=threads)
    assert e.value.name == "threads"


def test_unknown_solver(tumbling):
    with pytest.raises(graspless.ArgumentError) as e:
        graspless.plan(tumbling, solver="simplex")
    assert e.value.name == "solver"


def test_unknown_graph_mode(tumbling):
    with pytest.raises(graspless.ArgumentError) as e:
        graspless.plan(tumbling, graph="greedy")
    assert e.value.name == "graph"
    assert "lazy" in str(e.value)


def test_lattice_over_the_budget_is_refused_before_work(tumbling):
    d = tumbling.to_dict()
    d["planner"]["max_candidates"] = 1000
    scene = graspless.Scene.from_dict(d)
    # Eager: every candidate of the lattice counts.
    with pytest.raises(graspless.SceneError) as e:
        graspless.plan(scene, graph="eager")
    assert e.value.field == "planner.max_candidates"
    assert "111600 candidates" in e.value.reason
    # Lazy: it counts what it evaluates, first the finger sets at the
    # start's and goal's lattice points, and stops with a plan.
    plan = graspless.plan(scene)
    assert plan.status == "over_budget"
    assert "start's and goal's 2 lattice points number 3540" in plan.reason


def test_a_lazy_search_past_the_node_budget_stops_with_a_plan(tumbling):
    evaluated = graspless.plan(tumbling).stats["nodes_evaluated"]
    d = tumbling.to_dict()
    d["planner"]["max_candidates"] = evaluated - 1
    plan = graspless.plan(graspless.Scene.from_dict(d))
    assert plan.status == "over_budget"
    assert "planner.max_candidates: the search evaluated" in plan.reason
    assert not plan.steps


@pytest.mark.parametrize("text", ["", "{", "{}", '{"status": "lost"}', "[]"])
def test_bad_plan_json(text):
    with pytest.raises(graspless.PlanFileError) as e:
        graspless.Plan.from_json(text)
    assert e.value.reason


def test_exceptions_pickle():
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_str(TEXT.replace("environment = 0.5", "environment = -0.5"))
    again = pickle.loads(pickle.dumps(e.value))
    assert type(again) is graspless.SceneError
    assert (again.field, again.reason, str(again)) == (e.value.field, e.value.reason, str(e.value))


def test_no_constructors():
    for cls in (graspless.Scene, graspless.Plan, graspless.Stability, graspless.Contacts):
        with pytest.raises(TypeError):
            cls()


def test_a_state_on_a_reflex_vertex_is_refused_with_the_reason():
    d = graspless.Scene.from_toml(str(example("l-bracket"))).to_dict()
    d["state"] = [{"name": "inner", "contacts": [{"vertex": 3, "on": "floor"}], "theta": 0.0, "slide": 0.0}]
    with pytest.raises(graspless.SceneError) as e:
        graspless.Scene.from_dict(d)
    assert e.value.field == "state[0].contacts[0].vertex"
    assert "reflex" in e.value.reason and "cannot rest on an environment edge" in e.value.reason
