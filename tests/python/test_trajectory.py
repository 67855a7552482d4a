"""Plan.trajectory: the columns `gm export --csv` writes, as numpy arrays or a DataFrame."""

import csv
import importlib.util

import numpy as np
import pytest

import graspless


@pytest.fixture(scope="module")
def slippery(tumbling):
    plan = graspless.plan(tumbling.with_overrides({"friction.environment": 0.2}))
    assert plan.status == "found" and plan.regrasps == 2
    return plan


def test_columns_hit_the_plan_at_step_boundaries(slippery):
    k = 5
    t = slippery.trajectory(samples=k, frame=False)
    steps = len(slippery.steps)
    rows = 1 + k * (steps - 1)
    assert t["notes"] == []
    for name in ["phase", "s", "t", "x", "y", "theta", "cx_0", "fy_1", "contact_1", "path_found"]:
        assert isinstance(t[name], np.ndarray) and t[name].shape == (rows,), name
    assert list(t["kind"][:2]) == ["start", "displace"]
    np.testing.assert_array_equal(t["phase"], [0] + [1 + i // k for i in range(rows - 1)])
    at_steps = t["s"] == 1.0
    at_steps[0] = True
    poses = np.stack([t["x"], t["y"], t["theta"]], axis=1)[at_steps]
    np.testing.assert_array_equal(poses, slippery.poses)
    # Each regrasp lifts one finger for k - 1 samples, with no force then.
    lifted = (t["contact_0"] == 0) | (t["contact_1"] == 0)
    assert lifted.sum() == 2 * (k - 1)
    for i in range(2):
        off = t[f"contact_{i}"] == 0
        assert np.isnan(t[f"fx_{i}"][off]).all() and np.isfinite(t[f"cx_{i}"][off]).all()
    assert (t["path_found"] == 1).all()
    np.testing.assert_array_equal(t["turn_0"], 0.0)


def test_matches_gm_export(slippery, gm, tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(slippery.to_json())
    out = tmp_path / "t.csv"
    run = gm("export", str(path), "--csv", str(out), "--samples", "3")
    assert run.returncode == 0, run.stderr
    with open(out) as f:
        table = list(csv.DictReader(f))
    t = slippery.trajectory(samples=3, frame=False)
    assert len(table) == len(t["s"])
    for name in ["x", "theta", "cx_1", "fy_0"]:
        np.testing.assert_allclose([float(r[name]) for r in table], t[name], rtol=0, atol=0)
    assert [r["kind"] for r in table] == list(t["kind"])


def test_bad_requests_raise_argument_error(slippery, tumbling):
    for bad in [0, -1, 10**18]:
        with pytest.raises(graspless.ArgumentError) as e:
            slippery.trajectory(samples=bad)
        assert e.value.name == "samples"
    none = graspless.plan(
        tumbling.with_overrides({"friction.environment": 0.2, "fingers.spacing": 0.25})
    )
    assert none.status == "no_path"
    with pytest.raises(graspless.ArgumentError, match="no_path"):
        none.trajectory()


def test_a_dataframe_when_pandas_is_installed(slippery):
    if importlib.util.find_spec("pandas") is None:
        assert isinstance(slippery.trajectory(samples=2), dict)
        with pytest.raises(ImportError):
            slippery.trajectory(samples=2, frame=True)
        return
    df = slippery.trajectory(samples=2)
    assert list(df.columns[:7]) == ["phase", "kind", "s", "t", "x", "y", "theta"]
    assert len(df) == 1 + 2 * (len(slippery.steps) - 1)
    assert df.attrs["notes"] == []
