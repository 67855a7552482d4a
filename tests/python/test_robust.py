"""Intervals of friction in scenes, and Plan.certify."""

import pytest

import graspless


def test_intervals_in_overrides_and_certify(tumbling):
    boxed = tumbling.with_overrides({"friction.environment": [0.2, 0.5]})
    assert boxed.to_dict()["friction"]["environment"] == [0.2, 0.5]
    plan = graspless.plan(boxed, threads=1)
    assert plan.status == "found"
    assert plan.regrasps == 2
    assert all(s["robust"]["holds"] for s in plan.steps)
    nominal = graspless.plan(tumbling, threads=1)
    cert = nominal.certify({"friction.environment": [0.2, 0.5]})
    assert cert["holds"] is False
    lo, _ = cert["mu_environment_range"]
    assert 0.2 < lo < 0.5
    assert nominal.certify()["holds"] is True


def test_bad_interval_names_the_key(tumbling):
    with pytest.raises(graspless.SceneError) as e:
        tumbling.with_overrides({"friction.environment": [0.5, 0.2]})
    assert e.value.field == "friction.environment"


def test_plot_robust_margins(tumbling):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from graspless.plot import plot_robust_margins

    plan = graspless.plan(tumbling, threads=1)
    ax = plot_robust_margins(plan, [0.3, 0.45, 0.6])
    # One line per step, and d_min.
    assert len(ax.lines) == len(plan.steps) + 1
    ys = ax.lines[-2].get_ydata()
    assert ys[0] < ys[-1]  # the last step's worst d grows with μ
