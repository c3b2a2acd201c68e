"""What a Python analyst reaches for: result.to_pandas(), result.plot(), errors naming `overrides`."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

import backstep
from backstep.figures import FIGURE_NAMES
from conftest import optional


@pytest.fixture(scope="module")
def run():
    return backstep.simulate({"name": "analysis", "duration": 2.0, "trajectory": {"type": "circular"},
                              "controller": {"gains": {"k_y": 5.0, "k_theta": 2.0}}}, "adaptive-exact")


def test_to_pandas(run):
    pd = optional("pandas", "pandas")
    df = run.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "t" and np.array_equal(df.index.to_numpy(), run.log["t"])
    assert list(df.columns) == [c for c in backstep.log_column_names if c != "t"]
    assert len(df) == run.log.rows == 200
    for name in df.columns:
        assert np.array_equal(df[name].to_numpy(), run.log[name]), name
    assert df["status"].dtype == np.uint32 and df["tau_r"].dtype == np.float64
    assert df.attrs["units"]["tau_r"] == "N m" and df.attrs["controller"] == "adaptive-exact"
    assert df.attrs["metrics"]["position_iae_m_s"] == run.metrics["position_iae_m_s"]
    df.loc[df.index[0], "x"] = 123.0  # a copy: writable, and the run's log does not change
    assert run.log["x"][0] != 123.0


def test_to_pandas_float_keeps_float32():
    optional("pandas", "pandas")
    r = backstep.simulate({"name": "f", "duration": 0.2, "trajectory": {"type": "linear"}}, scalar="float")
    df = r.to_pandas()
    assert df["x"].dtype == np.float32 and np.array_equal(df["e_y"].to_numpy(), r.log["e_y"])


def test_to_pandas_without_pandas_says_what_to_install(run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # what `import pandas` meets when it is not installed
    with pytest.raises(ImportError, match=r"to_pandas\(\) needs pandas.*pip install pandas") as e:
        run.to_pandas()
    assert e.value.name == "pandas"


def test_plot_all_seven(run, tmp_path):
    figs = run.plot(save=tmp_path)
    assert list(figs) == FIGURE_NAMES == ["path", "states", "errors", "velocities", "velocity_errors", "torques",
                                          "gains"]
    assert all(isinstance(f, Figure) for f in figs.values())
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"fig{i + 1}_{n}.png" for i, n in enumerate(FIGURE_NAMES))


def test_plot_one_draws_the_log(run):
    fig = run.plot("torques")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]  # tau_R over the whole run
    lines = [ln for ln in ax.get_lines() if ln.get_label() == "adaptive-exact"]
    assert len(lines) == 1
    assert np.array_equal(lines[0].get_xdata(), run.log["t"]) and np.array_equal(lines[0].get_ydata(),
                                                                                run.log["tau_r"])
    assert isinstance(run.plot("fig6_torques"), Figure)


def test_plot_overlays_others(run):
    other = backstep.simulate({"name": "analysis", "duration": 2.0, "trajectory": {"type": "circular"},
                               "controller": {"gains": {"k_y": 5.0, "k_theta": 2.0}}}, "fixed")
    fig = run.plot("errors", others=[other])
    labels = {ln.get_label() for ln in fig.axes[0].get_lines()}
    assert {"adaptive-exact", "fixed"} <= labels


def test_plot_unknown_name(run):
    with pytest.raises(ValueError, match=r"which = 'nope': expected one of path, states"):
        run.plot("nope")


@pytest.mark.parametrize("how", [lambda s: backstep.simulate(s, overrides={"controller.gains.k_yy": 3}),
                                 lambda s: backstep.load_scenario(s, ["controller.gains.k_yy=3"]),
                                 lambda s: backstep.simulate({"trajectory": {"type": "linear"}},
                                                             overrides={"controller.gains.k_yy": 3})])
def test_override_errors_name_the_argument(scenarios, how):
    with pytest.raises(backstep.ConfigError) as e:
        how(scenarios / "linear.yaml")
    assert str(e.value).startswith("overrides: controller.gains.k_yy: unknown key; did you mean controller.gains.k_y?")
    assert e.value.file == "overrides" and e.value.line == 0 and "--set" not in str(e.value)


def test_override_errors_name_given_by_the_caller(scenarios):
    with pytest.raises(backstep.ConfigError, match=r"^--set: 'nokey': expected KEY=VALUE"):
        backstep.load_scenario(scenarios / "linear.yaml", "nokey", overrides_name="--set")
