"""`Scene`: reading, dicts, TOML, equality and pickling."""

import pickle

import pytest

import graspless
from conftest import example


def test_from_toml_accepts_str_and_path(tumbling):
    assert graspless.Scene.from_toml(str(example("tumbling"))) == tumbling
    assert tumbling.file.endswith("tumbling.toml")
    assert tumbling.states == ["pivot"]
    assert tumbling.finger_count == 2


def test_dict_mirrors_the_file(tumbling, slide_tumble_slide):
    d = tumbling.to_dict()
    assert d["friction"] == {"environment": 0.5, "fingers": 0.5}
    assert d["object"]["vertices"] == [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]
    assert d["state"][0]["theta"] == {"from": 0.0, "to": -90.0, "step": -3.0}
    assert graspless.Scene.from_dict(d) == tumbling
    assert slide_tumble_slide.states == ["lying", "pivot", "standing"]
    assert graspless.Scene.from_dict(slide_tumble_slide.to_dict()) == slide_tumble_slide


def test_changed_parameter(tumbling):
    d = tumbling.to_dict()
    d["friction"]["environment"] = 0.2
    changed = graspless.Scene.from_dict(d)
    assert changed != tumbling
    assert changed.to_dict()["friction"]["environment"] == 0.2
    assert tumbling.to_dict()["friction"]["environment"] == 0.5  # scenes are immutable
    assert changed.file is None


def test_from_dict_accepts_tuples_and_numpy_numbers(tumbling):
    np = pytest.importorskip("numpy")
    d = tumbling.to_dict()
    d["object"]["vertices"] = np.array(d["object"]["vertices"]).tolist()
    d["start"]["pose"] = (0.0, 1.0, 0.0)
    d["friction"]["environment"] = np.float64(0.5)
    assert graspless.Scene.from_dict(d) == tumbling


def test_toml_round_trip(tumbling, slide_tumble_slide):
    for scene in (tumbling, slide_tumble_slide):
        assert graspless.Scene.from_str(scene.to_toml()) == scene
    assert graspless.Scene.from_str(example("tumbling").read_text()) == tumbling


def test_pickle_round_trip(tumbling, slide_tumble_slide):
    for scene in (tumbling, slide_tumble_slide):
        again = pickle.loads(pickle.dumps(scene))
        assert again == scene and again is not scene
        assert again.to_dict() == scene.to_dict()


def test_equality_and_hash(tumbling, slide_tumble_slide):
    assert tumbling != slide_tumble_slide
    assert tumbling != "tumbling"
    with pytest.raises(TypeError):
        hash(tumbling)
    assert repr(tumbling).startswith("Scene(file=")
