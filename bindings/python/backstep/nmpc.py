"""nmpc: a nonlinear MPC on the unicycle, solved with CasADi/IPOPT, driving the C++ plant.

The reference the back-stepping controllers are compared against by teams
that can afford an optimiser: at every re-solve (every ``h`` seconds) it
plans N inputs ``u_k = [v_k, omega_k]`` over the horizon, minimising

    h sum_k=1..N l_q(k) + w_N l_q(N) + h sum_k=0..N-1 l_u(k)
    l_q = q_p |p_k - p_r(t_k)|^2 + q_theta 2 (1 - cos(theta_k - theta_r(t_k)))
    l_u = r_v (v_k - v_r)^2 + r_omega (omega_k - omega_r)^2
          + r_a ((v_k - v_k-1) / h)^2 + r_alpha ((omega_k - omega_k-1) / h)^2

subject to the unicycle (RK4 over h, multiple shooting), the scenario's
speed limits ``|v| <= v_max, |omega| <= omega_max`` and its acceleration
limits ``|v_k - v_k-1| <= a_max h, |omega_k - omega_k-1| <= alpha_max h``
from the last command on (include/backstep/nmpc_settings.hpp has the same
in C++, where the settings are validated). ``u_0`` is held until the next
solve and goes, like every other controller's command, through the C++
limits and PD wheel loop (``ExternalCommandController``) into the C++ plant:
the same plant, log and metrics as the other controllers.

Warm start: each solve starts from the previous solution shifted by one
step, primal and multipliers. A solve that fails or stops at
``max_iterations`` is reported (``Status.command_held`` in the log's status
column, counted in ``result.solver``) and the last command is held.

It is a reference, not firmware: the C++ loop runs the plant, the sensors
and the wheel loop, and asks this module for the command at every period
(``ScenarioRun.drive``) with what the controller measured, so the NMPC sees
the same sensors, delay and latency compensation as every other
controller; it runs in double only.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import _core

__all__ = ["NmpcDriver", "NmpcSolver", "NmpcPlan", "simulate_nmpc"]

_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _casadi():
    try:
        import casadi
    except ImportError as e:  # pragma: no cover - casadi is a declared dependency
        raise RuntimeError("the nmpc controller needs CasADi (pip install casadi; `make python` installs it)") from e
    return casadi


@dataclass
class NmpcPlan:
    """One solve: the command to apply, the plan and what IPOPT said."""

    command: np.ndarray  # u_0 = [v, omega]
    inputs: np.ndarray  # N x 2, u_0 ... u_N-1
    states: np.ndarray  # N x 3, q_1 ... q_N
    success: bool
    status: str  # IPOPT's return status
    iterations: int
    seconds: float  # wall time of the solver call (time.perf_counter)


class NmpcSolver:
    """The NLP of the module docstring, built once; ``solve`` is one warm-started IPOPT run."""

    def __init__(self, settings: _core.NmpcSettings, limits: _core.VelocityLimits):
        settings.validate()
        limits.validate()
        ca = _casadi()
        self.settings = settings
        self.limits = limits
        n, h = int(settings.horizon), float(settings.step)
        self.horizon, self.step = n, h

        q = ca.SX.sym("q", 3)
        u = ca.SX.sym("u", 2)

        def f(q_, u_):
            return ca.vertcat(u_[0] * ca.cos(q_[2]), u_[0] * ca.sin(q_[2]), u_[1])

        k1 = f(q, u)
        k2 = f(q + h / 2 * k1, u)
        k3 = f(q + h / 2 * k2, u)
        k4 = f(q + h * k3, u)
        rk4 = ca.Function("rk4", [q, u], [q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

        # Decision variables, stage by stage: [u_0, q_1, u_1, q_2, ...].
        U = ca.SX.sym("U", 2, n)
        X = ca.SX.sym("X", 3, n)
        # Parameters: q_0, the reference poses at t_1..t_N, the reference inputs at t_0..t_N-1, u_-1.
        P = ca.SX.sym("P", 3 + 3 * n + 2 * n + 2)
        q0 = P[0:3]
        ref_q = ca.reshape(P[3:3 + 3 * n], 3, n)
        ref_u = ca.reshape(P[3 + 3 * n:3 + 5 * n], 2, n)
        u_prev = P[3 + 5 * n:]
        s = settings
        cost = 0
        g = []
        q_k, u_km1 = q0, u_prev
        for k in range(n):
            g.append(X[:, k] - rk4(q_k, U[:, k]))
            du = U[:, k] - u_km1
            g.append(du)
            dp = X[0:2, k] - ref_q[0:2, k]
            l_q = s.position_weight * ca.dot(dp, dp) + s.heading_weight * 2 * (1 - ca.cos(X[2, k] - ref_q[2, k]))
            e_u = U[:, k] - ref_u[:, k]
            l_u = (s.speed_weight * e_u[0] ** 2 + s.turn_rate_weight * e_u[1] ** 2 +
                   s.acceleration_weight * (du[0] / h) ** 2 + s.angular_acceleration_weight * (du[1] / h) ** 2)
            cost += h * (l_q + l_u)
            if k == n - 1:
                cost += s.terminal_weight * l_q
            q_k, u_km1 = X[:, k], U[:, k]
        w = ca.vertcat(*[ca.vertcat(U[:, k], X[:, k]) for k in range(n)])
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.max_iter": int(s.max_iterations), "ipopt.tol": float(s.tolerance)}
        if s.warm_start:
            opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
                         "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-4})
        self._solver = ca.nlpsol("nmpc", "ipopt", {"x": w, "p": P, "f": cost, "g": ca.vertcat(*g)}, opts)

        inf = np.inf
        vmax, wmax = float(limits.v_max), float(limits.omega_max)
        dv, dw = float(limits.accel_max) * h, float(limits.alpha_max) * h
        self._lbw = np.tile([-vmax, -wmax, -inf, -inf, -inf], n)
        self._ubw = -self._lbw
        self._lbg = np.tile([0.0, 0.0, 0.0, -dv, -dw], n)
        self._ubg = np.tile([0.0, 0.0, 0.0, dv, dw], n)
        self._w0: Optional[np.ndarray] = None
        self._lam_x: Optional[np.ndarray] = None
        self._lam_g: Optional[np.ndarray] = None

    def reset(self) -> None:
        """Forget the warm start (the next solve starts from the reference)."""
        self._w0 = self._lam_x = self._lam_g = None

    def solve(self, pose: Sequence[float], ref_poses: np.ndarray, ref_inputs: np.ndarray,
              last_command: Sequence[float]) -> NmpcPlan:
        """Plan from ``pose`` = [x, y, theta] for the reference poses at t_1..t_N (N x 3) and
        inputs at t_0..t_N-1 (N x 2), starting from the last command [v, omega]."""
        n = self.horizon
        ref_poses = np.asarray(ref_poses, dtype=float).reshape(n, 3)
        ref_inputs = np.asarray(ref_inputs, dtype=float).reshape(n, 2)
        pose = np.asarray(pose, dtype=float).reshape(3)
        last = np.asarray(last_command, dtype=float).reshape(2)
        # The reference headings unwrapped next to the robot's (the cost is periodic, the guess is not).
        headings = np.unwrap(np.concatenate([[pose[2]], ref_poses[:, 2]]))[1:]
        refs = np.column_stack([ref_poses[:, :2], headings])
        p = np.concatenate([pose, refs.ravel(), ref_inputs.ravel(), last])
        args: Dict[str, Any] = {"p": p, "lbx": self._lbw, "ubx": self._ubw, "lbg": self._lbg, "ubg": self._ubg}
        if self._w0 is not None and self.settings.warm_start:
            args.update(x0=self._w0, lam_x0=self._lam_x, lam_g0=self._lam_g)
        else:
            args["x0"] = np.column_stack([np.clip(ref_inputs, self._lbw[:2], self._ubw[:2]), refs]).ravel()
        t0 = time.perf_counter()
        sol = self._solver(**args)
        seconds = time.perf_counter() - t0
        stats = self._solver.stats()
        status = str(stats.get("return_status", "unknown"))
        w = np.asarray(sol["x"]).ravel()
        success = bool(stats.get("success", False)) and status in _SUCCESS and bool(np.all(np.isfinite(w)))
        stages = w.reshape(n, 5)
        if success:
            # Shift by one step for the next solve (the last stage repeated).
            self._w0 = np.concatenate([w[5:], w[-5:]])
            lam_x = np.asarray(sol["lam_x"]).ravel()
            lam_g = np.asarray(sol["lam_g"]).ravel()
            self._lam_x = np.concatenate([lam_x[5:], lam_x[-5:]])
            self._lam_g = np.concatenate([lam_g[5:], lam_g[-5:]])
        else:
            self.reset()
        return NmpcPlan(stages[0, :2].copy(), stages[:, :2].copy(), stages[:, 2:].copy(), success, status,
                        int(stats.get("iter_count", -1)), seconds)


class NmpcDriver:
    """plan(ref, measured) for ScenarioRun.drive (and the MuJoCo loop's planner): a solve every h from what
    the controller measured. ``run`` needs ``reference(t)`` and ``time``, as ScenarioRun has."""

    def __init__(self, run: Any, solver: NmpcSolver):
        self.run = run
        self.solver = solver
        self.plans: List[NmpcPlan] = []
        self.held_periods = 0
        self.last: Optional[np.ndarray] = None
        self.held = False
        self.next_solve = 0.0

    def reference_window(self, t: float):
        """The horizon's reference from t: the poses at the ends of its steps and the (v_r, w_r) of each."""
        n, h = self.solver.horizon, self.solver.step
        poses = np.empty((n, 3))
        inputs = np.empty((n, 2))
        for k in range(n):
            r_in = self.run.reference(t + k * h)
            inputs[k] = (r_in.v, r_in.omega)
            poses[k] = self.run.reference(t + (k + 1) * h).pose
        return poses, inputs

    def plan(self, ref: Any, measured: np.ndarray):
        """The command for this period: a new solve every h (its first input), the same command between
        solves; None after a failed solve (the caller holds its last command)."""
        t = self.run.time
        if self.last is None:
            self.last = np.array(measured[3:5], dtype=float)  # the wheel loop starts from the measured velocity
        if t >= self.next_solve - 1e-9 * self.solver.step:
            self.next_solve = t + self.solver.step
            poses, inputs = self.reference_window(t)
            plan = self.solver.solve(measured[:3], poses, inputs, self.last)
            self.plans.append(plan)
            self.held = not plan.success
            if not self.held:
                self.last = plan.command
        self.held_periods += int(self.held)
        return None if self.held else self.last


def _summary(plans: List[NmpcPlan], held_periods: int) -> Dict[str, Any]:
    secs = np.array([p.seconds for p in plans]) if plans else np.zeros(0)
    iters = np.array([p.iterations for p in plans]) if plans else np.zeros(0, dtype=int)
    failures = [p for p in plans if not p.success]
    return {
        "solves": len(plans),
        "failures": len(failures),
        "failure_statuses": dict(Counter(p.status for p in failures)),
        "held_periods": held_periods,
        "iterations_median": float(np.median(iters)) if len(iters) else None,
        "iterations_max": int(iters.max()) if len(iters) else None,
        "solve_time_median_s": float(np.median(secs)) if len(secs) else None,
        "solve_time_worst_s": float(secs.max()) if len(secs) else None,
        "solve_time_p99_s": float(np.percentile(secs, 99)) if len(secs) else None,
    }


def simulate_nmpc(cfg: _core.ScenarioConfig, *, scalar: str = "double"):
    """Run a scenario with the NMPC driving the C++ plant; returns a SimulationResult with
    ``solver`` (the solves' summary) and ``solve_seconds`` (each solve's wall time)."""
    from .simulate import SimulationResult

    if scalar != "double":
        raise ValueError(f"scalar = {scalar!r}: nmpc runs in double only (it is a Python reference controller)")
    settings = cfg.controller.nmpc
    if settings.periods_per_solve(cfg.control_period) == 0:
        raise ValueError(f"controller.nmpc.step = {settings.step:g}: expected a whole multiple of "
                         f"simulation.control_period = {cfg.control_period:g}")
    run = _core.ScenarioRun(cfg, "nmpc")
    driver = NmpcDriver(run, NmpcSolver(settings, cfg.controller.backstepping.limits))
    run.drive(driver.plan)
    result = SimulationResult(run)
    result.solver = _summary(driver.plans, driver.held_periods)
    result.solve_seconds = np.array([p.seconds for p in driver.plans])
    result.metrics_document["solver"] = result.solver
    return result
