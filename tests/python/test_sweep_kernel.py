"""The sweep's kernel: one batch of runs, the same result through the batched simulator and the loop;
a run the core rejects is recorded with its error and loses no other run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import backstep
from backstep.sweep import kernel

RUNS = [{"duration": 2.0, "plant.robot.chassis_mass": m, "initial_pose": [0.0, y, 0.0]}
        for m, y in ((17.0, 0.0), (30.0, -0.5), (9.0, 0.7))]


def test_the_loop_gives_each_run_its_own_metrics_and_keeps_a_bad_run_apart(scenarios):
    path = str(scenarios / "circular.yaml")
    bad = {"duration": 2.0, "plant.friction.viscous": -1.0}
    metrics, errors = kernel.simulate_loop(path, "fixed", RUNS[:2] + [bad] + RUNS[2:])
    assert errors[:2] == [None, None] and errors[3] is None
    assert "plant.friction.viscous" in errors[2] and ">= 0" in errors[2]
    for i, ov in ((0, RUNS[0]), (1, RUNS[1]), (3, RUNS[2])):
        r = backstep.simulate(path, "fixed", ov)
        for key, value in r.metrics.items():
            got = metrics[key][i]
            assert (value is None and (got == -1 or math.isnan(got))) or got == value, key
        assert metrics["faults"][i] == r.faults
    assert all(math.isnan(metrics[k][2]) for k in metrics if k not in kernel.INTEGER_METRICS)
    assert metrics["faults"][2] == -1


def test_run_batch_reports_its_batch_and_compute_time(scenarios):
    task = kernel.Task(7, str(scenarios / "linear.yaml"), "computed-torque", RUNS)
    res = kernel.run_batch(task)
    assert res.batch == 7 and len(res.errors) == 3 and res.seconds > 0
    assert res.batched == kernel.batched_simulator()
    assert set(res.metrics) >= {"position_steady_state_max_m", "saturated_fraction", "faults"}


@pytest.mark.skipif(not hasattr(backstep, "simulate_batch"),
                    reason="the batched simulator (backstep.simulate_batch) is not in this build")
def test_the_batched_simulator_gives_the_loops_metrics(scenarios):
    path = str(scenarios / "circular.yaml")
    for controller in backstep._core.controller_types():  # a sweep runs the core's (nmpc: simulate only)
        batched, errors, used = kernel.simulate_runs(path, controller, RUNS)
        assert used and errors == [None] * len(RUNS)
        loop, _ = kernel.simulate_loop(path, controller, RUNS)
        assert set(batched) == set(loop)
        for key in loop:
            np.testing.assert_allclose(batched[key], loop[key], rtol=1e-9, atol=1e-12, err_msg=f"{controller} {key}")
