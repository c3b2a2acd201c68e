"""nmpc: the CasADi/IPOPT MPC on the unicycle driving the C++ plant (backstep.nmpc).

Its solution satisfies its constraints; from an offset on a straight line
it converges; it converges on the paper's four scenarios; a solve that
fails is reported and the last command held; the CLI refuses it by name.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

import backstep
from backstep.nmpc import NmpcSolver


def rk4(q, u, h):
    def f(q_):
        return np.array([u[0] * math.cos(q_[2]), u[0] * math.sin(q_[2]), u[1]])

    k1 = f(q)
    k2 = f(q + h / 2 * k1)
    k3 = f(q + h / 2 * k2)
    k4 = f(q + h * k3)
    return q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def line_reference(t0, n, h, speed=0.5, heading=math.pi / 4):
    ts = t0 + h * np.arange(1, n + 1)
    poses = np.column_stack([speed * ts * math.cos(heading), speed * ts * math.sin(heading), np.full(n, heading)])
    inputs = np.column_stack([np.full(n, speed), np.zeros(n)])
    return poses, inputs


def test_solution_satisfies_its_constraints():
    settings = backstep.NmpcSettings()
    # Tight limits, so they bind: a reference 2 m away that runs at 1 m/s.
    limits = backstep.VelocityLimits(v_max=0.6, omega_max=1.0, accel_max=2.0, alpha_max=4.0)
    solver = NmpcSolver(settings, limits)
    n, h = solver.horizon, solver.step
    poses, inputs = line_reference(0.0, n, h, speed=1.0, heading=0.0)
    poses[:, 1] += 2.0
    last = np.array([0.1, -0.2])
    plan = solver.solve([0.0, 0.0, -0.5], poses, inputs, last)
    assert plan.success, plan.status
    u = plan.inputs
    tol = 1e-6
    assert np.all(np.abs(u[:, 0]) <= limits.v_max + tol)
    assert np.all(np.abs(u[:, 1]) <= limits.omega_max + tol)
    du = np.diff(np.vstack([last, u]), axis=0)
    assert np.all(np.abs(du[:, 0]) <= limits.accel_max * h + tol)
    assert np.all(np.abs(du[:, 1]) <= limits.alpha_max * h + tol)
    # The limits are active (the test would pass trivially otherwise).
    assert np.max(np.abs(u[:, 0])) > limits.v_max - 1e-3
    assert np.max(np.abs(du[:, 0])) > limits.accel_max * h - 1e-3
    # The predicted states are the unicycle's under the planned inputs.
    q = np.array([0.0, 0.0, -0.5])
    for k in range(n):
        q = rk4(q, u[k], h)
        assert np.allclose(q, plan.states[k], atol=1e-6), k
    np.testing.assert_array_equal(plan.command, u[0])


def test_warm_started_solves_converge_on_a_line_from_an_offset():
    solver = NmpcSolver(backstep.NmpcSettings(), backstep.VelocityLimits())
    n, h = solver.horizon, solver.step
    q = np.array([0.0, 1.0, 0.0])  # the linear scenario's start: 1 m off the line's start
    last = np.zeros(2)
    iterations = []
    for k in range(200):  # 10 s at 20 Hz
        poses, inputs = line_reference(k * h, n, h)
        plan = solver.solve(q, poses, inputs, last)
        assert plan.success, (k, plan.status)
        iterations.append(plan.iterations)
        last = plan.command
        q = rk4(q, last, h)
    target = 0.5 * 200 * h * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])
    assert np.hypot(*(q[:2] - target)) < 1e-4
    assert abs(backstep.wrap_angle(q[2] - math.pi / 4)) < 1e-3
    # Warm started, a solve once on track takes a few iterations.
    assert np.median(iterations[100:]) <= 5


# Where the error is checked [s]: the end, except on the rectangle, which the
# reference finishes at its last corner as the run ends: the horizon (1 s)
# sees the turn and cuts it (2.4 cm at the last row), so it is checked 4.5 s
# after the corner before, as pure pursuit's test does.
CHECK_TIME = {"linear": None, "sinusoidal": None, "rectangular": 26.5, "circular": None}


@pytest.mark.parametrize("name", ["linear", "sinusoidal", "rectangular", "circular"])
def test_converges_on_the_paper_scenarios(scenarios, name):
    r = backstep.simulate(scenarios / f"{name}.yaml", "nmpc")
    assert r.controller == "nmpc"
    assert r.faults == 0
    assert r.solver["failures"] == 0 and r.solver["held_periods"] == 0
    assert r.solver["solves"] == math.ceil(r.log.rows / 5)
    err = np.hypot(r.log["e_x"], r.log["e_y"])
    start = err[0]
    row = -1 if CHECK_TIME[name] is None else round(CHECK_TIME[name] / r.config.control_period)
    # Converged: there the error is a small fraction of the start's (1 m
    # on linear and rectangular) and of the path's size; the plant's wheel
    # loop, not the planner, sets the floor.
    assert err[row] < 0.02, err[row]
    assert err[row] < 0.05 * max(start, 0.2)
    assert abs(r.log["e_theta"][row]) < 0.05
    assert r.metrics["torque_max_n_m"] <= r.config.controller.backstepping.wheel_pd.torque_max + 1e-9
    # Its command went through the limits (the C++ wheel loop's rate limiter).
    v_c = r.log["v_c"]
    assert np.all(np.abs(np.diff(v_c)) <= r.config.controller.backstepping.limits.accel_max * 0.01 + 1e-9)


def test_a_failed_solve_is_reported_and_the_last_command_held(scenarios):
    # One IPOPT iteration cannot converge from the 1 m offset: the solves
    # stop at max_iterations, say so, and the command is held.
    r = backstep.simulate(scenarios / "linear.yaml", "nmpc",
                          {"duration": 1.0, "controller.nmpc.max_iterations": 1, "controller.nmpc.warm_start": False})
    s = r.solver
    assert s["failures"] > 0
    assert "Maximum_Iterations_Exceeded" in s["failure_statuses"]
    assert s["held_periods"] >= 5 * s["failures"] - 5
    held = np.array([bool(backstep.Status(int(x)) & backstep.Status.command_held) for x in r.log["status"]])
    assert held.sum() == s["held_periods"]
    # While held, v_c does not follow a new plan: the held command is the
    # initial one (zero), so the limited command stays at zero.
    if held[0]:
        first_release = np.argmin(held) if not held.all() else len(held)
        assert np.all(r.log["v_c"][:first_release] == 0.0)
    assert r.metrics_document["solver"] == s


def test_settings_come_from_the_scenario_and_are_validated(scenarios):
    cfg = backstep.load_scenario(scenarios / "circular.yaml", {"controller.nmpc.horizon": 12,
                                                                 "controller.nmpc.weights.position": 20})
    assert cfg.controller.nmpc.horizon == 12 and cfg.controller.nmpc.position_weight == 20
    with pytest.raises(backstep.ConfigError, match="controller.nmpc.horizon"):
        backstep.load_scenario(scenarios / "circular.yaml", {"controller.nmpc.horizon": 0})
    with pytest.raises(ValueError, match="controller.nmpc.step"):
        backstep.simulate(scenarios / "circular.yaml", "nmpc", {"controller.nmpc.step": 0.015, "duration": 0.1})
    with pytest.raises(ValueError, match="double only"):
        backstep.simulate(scenarios / "circular.yaml", "nmpc", {"duration": 0.1}, scalar="float")


def test_listed_in_python_refused_by_the_cli_with_a_pointer(cli, scenarios, tmp_path):
    assert "nmpc" in backstep.controller_types()
    assert "pure-pursuit" in backstep.controller_types()
    assert "nmpc" not in backstep._core.controller_types()
    proc = subprocess.run([str(cli), "run", str(scenarios / "linear.yaml"), "--controller", "nmpc", "--out",
                           str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "python -m backstep run" in proc.stderr
    with pytest.raises(ValueError, match="set_command"):
        run = backstep.ScenarioRun(backstep.load_scenario(scenarios / "linear.yaml"), "fixed")
        run.set_command([0.1, 0.0])
