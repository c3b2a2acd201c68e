"""simulate(): the same numbers as the CLI, the log as views of one buffer, names, units, metrics."""

from __future__ import annotations

import gc
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

import backstep

EXPECTED_COLUMNS = (
    "t", "x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r", "e_x", "e_y", "e_theta",
    "v", "omega", "v_c", "omega_c", "tau_r", "tau_l", "k_x", "k_y", "k_theta", "e_v", "e_omega", "status",
    "x_m", "y_m", "theta_m", "v_m", "omega_m", "tau_r_applied", "tau_l_applied")

METRIC_KEYS = {
    "position_iae_m_s", "position_ise_m2_s", "position_rms_m", "position_max_m", "position_steady_state_rms_m",
    "position_steady_state_max_m", "heading_iae_rad_s", "heading_rms_rad", "heading_max_rad", "reach_time_s", "angular_acceleration_integral_rad2_s3",
    "control_effort_n2m2_s", "torque_max_n_m", "saturated_fraction", "duration_s", "samples"}


def run_cli(cli: Path, scenario: Path, out: Path, *args: str) -> None:
    proc = subprocess.run([str(cli), "run", str(scenario), "--out", str(out), *args], capture_output=True, text=True)
    assert proc.returncode == 0, f"{cli} failed (a stale build? run `make build`): {proc.stderr}"


@pytest.mark.parametrize("controller", backstep._core.controller_types())  # the ones the CLI runs
def test_log_and_metrics_match_the_cli(cli, scenarios, tmp_path, controller):
    scenario = scenarios / "circular.yaml"
    run_cli(cli, scenario, tmp_path, "--controller", controller)
    with open(tmp_path / "log.csv", encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    cli_log = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    r = backstep.simulate(scenario, controller)
    assert tuple(header) == tuple(r.log)
    assert cli_log.shape == r.log.array.shape
    scale = np.maximum(1.0, np.abs(cli_log))
    assert np.max(np.abs(cli_log - r.log.array) / scale) <= 1e-12
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert set(doc["metrics"]) == set(r.metrics)
    assert doc["controller"] == r.controller == controller
    assert doc["scenario"] == r.scenario
    for key, value in doc["metrics"].items():
        if value is None:
            assert r.metrics[key] is None, key
        else:
            assert r.metrics[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert r.metrics_document["faults"] == doc["faults"]


def test_columns_shapes_dtypes_units(scenarios):
    r = backstep.simulate(scenarios / "linear.yaml")
    assert tuple(r.log) == EXPECTED_COLUMNS == tuple(backstep.log_column_names)
    rows = round(r.config.duration / r.config.control_period)
    assert r.log.rows == rows == 2000
    for name in EXPECTED_COLUMNS:
        col = r.log[name]
        assert col.shape == (rows,) and col.dtype == np.float64, name
    assert r.log.array.shape == (rows, len(EXPECTED_COLUMNS))
    assert dict(r.units) == dict(zip(EXPECTED_COLUMNS, backstep.log_column_units))
    assert r.units["x"] == "m" and r.units["omega"] == "rad/s" and r.units["tau_r"] == "N m"
    assert np.allclose(np.diff(r.log["t"]), r.config.control_period)
    assert METRIC_KEYS <= set(r.metrics)
    assert r.scenario == "linear" and r.controller == "fixed"
    with pytest.raises(KeyError, match="no such log column"):
        r.log["nope"]


def test_float_scalar(scenarios):
    r = backstep.simulate(scenarios / "linear.yaml", scalar="float")
    assert r.log["x"].dtype == np.float32
    assert r.metrics_document["scalar"] == "float"
    d = backstep.simulate(scenarios / "linear.yaml")
    assert abs(r.metrics["position_iae_m_s"] - d.metrics["position_iae_m_s"]) < 1e-3 * d.metrics["position_iae_m_s"]


def test_columns_are_views_of_one_buffer(scenarios):
    r = backstep.simulate(scenarios / "circular.yaml")
    whole = r.log.array
    x, y = r.log["x"], r.log["y"]
    # Strided views into the run's buffer: no copies.
    assert x.base is whole and y.base is whole
    assert not isinstance(whole.base, np.ndarray)  # the C++ run owns the memory
    assert np.shares_memory(x, whole) and np.shares_memory(y, whole)
    assert np.may_share_memory(x, y)
    assert x.strides == (len(EXPECTED_COLUMNS) * 8,)
    assert x.__array_interface__["data"][0] - r.log["t"].__array_interface__["data"][0] == 8
    assert not x.flags.writeable and not whole.flags.writeable
    with pytest.raises(ValueError):
        x[0] = 1.0
    # The columns keep the buffer alive without the result.
    theta = r.log["theta"]
    expected = float(theta.sum())
    del r, x, y, whole
    gc.collect()
    assert float(theta.sum()) == expected


def test_dict_scenario_and_overrides(scenarios):
    path = scenarios / "circular.yaml"
    data = yaml.safe_load(path.read_text())
    data["robot"] = str(scenarios / data["robot"])  # a dict's relative paths are relative to the working directory
    from_dict = backstep.simulate(data)
    from_file = backstep.simulate(path)
    assert np.array_equal(from_dict.log.array, from_file.log.array)
    a = backstep.simulate(path, "fixed", {"controller.gains.k_y": 5, "duration": 2.0})
    b = backstep.simulate(path, "fixed", ["controller.gains.k_y=5", "duration=2"])
    assert np.array_equal(a.log.array, b.log.array)
    assert a.log.rows == 200 and np.all(a.log["k_y"] == 5.0)
    c = backstep.simulate(path, overrides={"initial_pose": np.array([0.0, 0.5, 0.1]), "duration": 1})
    assert c.log["y"][0] == 0.5 and c.log["theta"][0] == pytest.approx(0.1)


def test_scenario_config_object(scenarios):
    cfg = backstep.paper_scenario("circular")
    cfg.duration = 3.0
    cfg.controller.backstepping.gains.k_y = 20.0
    r = backstep.simulate(cfg)
    assert r.log.rows == 300 and np.all(r.log["k_y"] == 20.0)
    assert cfg.duration == 3.0  # simulate() worked on a copy
    loaded = backstep.load_scenario(scenarios / "circular.yaml", {"duration": 3.0})
    assert isinstance(loaded, backstep.ScenarioConfig) and loaded.duration == 3.0
    own = backstep.simulate(scenarios / "circular.yaml", controller=None, overrides={"duration": 1})
    assert own.controller == loaded.controller.type


def test_run_object_steps_and_writes(scenarios, tmp_path):
    cfg = backstep.load_scenario(scenarios / "linear.yaml", {"duration": 0.5})
    run = backstep.ScenarioRun(cfg, "fixed")
    assert run.rows == 0 and not run.done and run.periods == 50
    status = run.step()
    assert isinstance(status, backstep.Status) and run.rows == 1
    assert run.run() == 0 and run.done and run.log.shape == (50, len(EXPECTED_COLUMNS))
    run.write_log_csv(tmp_path / "log.csv")
    assert (tmp_path / "log.csv").read_text().splitlines()[0] == ",".join(EXPECTED_COLUMNS)
    assert backstep.Status(int(run.log[0, 23])) == status


def test_status_flags():
    s = backstep.Status.command_limited | backstep.Status.torque_saturated
    assert int(s) == 3
    assert backstep.Status.ok == 0 and int(backstep.Status.fault_invalid_dt) == 128
    assert backstep.is_fault(backstep.Status.fault_invalid_input) and not backstep.is_fault(s)


def test_the_loop_runs_without_the_gil(scenarios):
    """While one thread simulates in C++, another keeps running Python."""
    import threading

    cfg = backstep.load_scenario(scenarios / "circular.yaml", {"duration": 400.0})
    run = backstep.ScenarioRun(cfg, "fixed")
    worker = threading.Thread(target=run.run)
    count = 0
    worker.start()
    while worker.is_alive():
        count += 1
    worker.join()
    assert run.done and run.rows == 40000
    assert count > 1000, f"the main thread ran only {count} iterations while C++ simulated"


@pytest.mark.parametrize("scenario", ["rectangular.yaml", "circular_mismatch.yaml"])
def test_steady_state_max_is_the_max_position_error_of_the_last_fifth(scenarios, scenario):
    # The sweep's success criterion reads this metric; here it is recomputed from the log.
    r = backstep.simulate(scenarios / scenario, "fixed")
    t, e = r.log["t"], np.hypot(r.log["e_x"], r.log["e_y"])
    window = t >= 0.8 * r.config.duration - 1e-9 * r.config.control_period
    assert r.metrics["position_steady_state_max_m"] == pytest.approx(e[window].max(), rel=1e-12)
    assert r.metrics["position_steady_state_max_m"] >= r.metrics["position_steady_state_rms_m"]
    assert e[window].max() < e.max()  # the window leaves out the start
