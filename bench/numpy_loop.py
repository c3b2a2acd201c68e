#!/usr/bin/env python3
"""The fixed-gain closed loop written the way a Python user would: a Python
loop over control periods calling NumPy (make bench-numpy).

Kanayama's law with the speed and acceleration limits, the wheel PD with the
backward-Euler filtered derivative and curvature-keeping saturation, and the
plant integrated by RK4 with 10 substeps per period on the closed-form
reduced dynamics of the default robot:

    M_v v' = (tau_R + tau_L)/R + m_c d w^2
    M_w w' = L (tau_R - tau_L)/R - m_c d w v

The order of operations follows include/backstep/{kanayama,wheel_pd,plant,
rk4,simulation}.hpp, so the result agrees with backstep.simulate to round-off
(checked: max |difference| of x, y, theta, tau_R, tau_L <= 1e-6). Prints the
time per control period of both and their ratio.

    python bench/numpy_loop.py --scenario config/scenarios/circular.yaml [--out out/bench/numpy.json]

Supports the circular and sinusoidal scenarios. Without an importable
`backstep` package it compares against the C++ CLI's log instead
(build/src/backstep run SCENARIO --out DIR -> DIR/log.csv) and times the CLI.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

PI = math.pi


def wrap_angle(a):
    if -PI < a <= PI:
        return a
    a = math.fmod(a + PI, 2 * PI)
    if a <= 0:
        a += 2 * PI
    return a - PI


def load(path):
    with open(path) as f:
        s = yaml.safe_load(f)
    robot = dict(chassis_mass=17.0, chassis_inertia=0.537, wheel_mass=0.5, wheel_spin_inertia=0.0023,
                 wheel_diameter_inertia=0.0012, wheel_radius=0.095, half_track=0.24, com_offset=0.05)
    r = s.get("robot")
    if isinstance(r, str):
        with open(os.path.join(os.path.dirname(path), r)) as f:
            r = yaml.safe_load(f)["robot"]
    robot.update(r or {})
    if "plant" in s:
        sys.exit("numpy_loop: scenarios with a plant section (friction, disturbance, mismatch) are not modelled")
    return s, robot


def make_reference(traj):
    kind = traj["type"]
    if kind == "circular":
        cx, cy = traj.get("centre", [0.0, 0.0])
        r, speed = traj.get("radius", 1.5), traj.get("speed", 0.5)
        phi0, d = traj.get("start_angle", -PI / 2), (1 if traj.get("direction", 1) >= 0 else -1)

        def ref(t):
            rate = d * speed / r
            phi = phi0 + rate * t
            return np.array([cx + r * math.cos(phi), cy + r * math.sin(phi), wrap_angle(phi + d * (PI / 2))]), speed, rate
        return ref
    if kind == "sinusoidal":
        u, A, w = traj.get("forward_speed", 0.5), traj.get("amplitude", 1.0), traj.get("angular_frequency", 0.5)
        x0, y0 = traj.get("start", [0.0, 0.0])

        def ref(t):
            dx, dy = u, A * w * math.cos(w * t)
            ddx, ddy = 0.0, -A * w * w * math.sin(w * t)
            sp2 = dx * dx + dy * dy
            return (np.array([x0 + u * t, y0 + A * math.sin(w * t), math.atan2(dy, dx)]), math.sqrt(sp2),
                    (dx * ddy - dy * ddx) / sp2)
        return ref
    sys.exit(f"numpy_loop: trajectory type {kind} not supported (circular, sinusoidal)")


def simulate_numpy(path):
    s, rb = load(path)
    c = s.get("controller", {})
    gains = c.get("gains", {})
    kx, ky, kth = gains.get("k_x", 1.0), gains.get("k_y", 55.0), gains.get("k_theta", 15.0)
    lim = c.get("limits", {})
    max_speed = np.array([lim.get("v_max", 1.5), lim.get("omega_max", 4.0)])
    max_rate = np.array([lim.get("accel_max", 5.0), lim.get("alpha_max", 30.0)])
    pd = c.get("wheel_pd", {})
    kp = np.broadcast_to(np.asarray(pd.get("kp", 5.0), float), (2,)).copy()
    kd = np.broadcast_to(np.asarray(pd.get("kd", 0.02), float), (2,)).copy()
    tf, tau_max = pd.get("derivative_filter", 0.02), pd.get("torque_max", 10.0)
    keep = pd.get("curvature_keeping", True)
    sim = s.get("simulation", {})
    T, n_sub = sim.get("control_period", 0.01), sim.get("substeps", 10)
    periods = int(round(s.get("duration", 20.0) / T))

    R, L, d, mc = rb["wheel_radius"], rb["half_track"], rb["com_offset"], rb["chassis_mass"]
    m = mc + 2 * rb["wheel_mass"]
    I = rb["chassis_inertia"] + mc * d * d + 2 * rb["wheel_mass"] * L * L + 2 * rb["wheel_diameter_inertia"]
    Mv = m + 2 * rb["wheel_spin_inertia"] / R ** 2
    Mw = I + 2 * L * L * rb["wheel_spin_inertia"] / R ** 2
    reference = make_reference(s["trajectory"])

    def derivative(x, tau):
        v, w = x[3], x[4]
        return np.array([v * np.cos(x[2]), v * np.sin(x[2]), w,
                         ((tau[0] + tau[1]) / R + mc * d * w * w) / Mv,
                         (L * (tau[0] - tau[1]) / R - mc * d * w * v) / Mw])

    state = np.array(list(s.get("initial_pose", [0, 0, 0])) + list(s.get("initial_velocity", [0, 0])), float)
    last_cmd = state[3:5].copy()
    last_err, rate, has_last = np.zeros(2), np.zeros(2), False
    log = np.zeros((periods, 6))  # t, x, y, theta, tau_r, tau_l
    h = T / n_sub
    for k in range(periods):
        t = k * T
        pose_r, v_r, w_r = reference(t)
        # Kanayama: e_p = T_e(theta)(q_r - q), the law, the speed and rate limits.
        c_, s_ = np.cos(state[2]), np.sin(state[2])
        dx, dy = pose_r[0] - state[0], pose_r[1] - state[1]
        e = np.array([c_ * dx + s_ * dy, -s_ * dx + c_ * dy, wrap_angle(pose_r[2] - state[2])])
        cmd = np.array([v_r * np.cos(e[2]) + kx * e[0], w_r + v_r * (ky * e[1] + kth * np.sin(e[2]))])
        lo = np.maximum(-max_speed, last_cmd - max_rate * T)
        hi = np.minimum(max_speed, last_cmd + max_rate * T)
        cmd = np.minimum(np.maximum(cmd, lo), hi)
        last_cmd = cmd
        # Wheel PD on the wheel speeds of the command and of the measured velocity.
        wheel_cmd = np.array([(cmd[0] + L * cmd[1]) / R, (cmd[0] - L * cmd[1]) / R])
        wheel_meas = np.array([(state[3] + L * state[4]) / R, (state[3] - L * state[4]) / R])
        err = wheel_cmd - wheel_meas
        if has_last:
            rate = (tf * rate + (err - last_err)) / (tf + T)
        last_err, has_last = err, True
        tau = kp * err + kd * rate
        peak = np.max(np.abs(tau))
        if peak > tau_max:
            tau = tau * (tau_max / peak) if keep else np.clip(tau, -tau_max, tau_max)
        log[k] = (t, state[0], state[1], state[2], tau[0], tau[1])
        # Plant: RK4, torque held over the period, theta wrapped afterwards.
        x = state
        for _ in range(n_sub):
            k1 = derivative(x, tau)
            k2 = derivative(x + (h / 2) * k1, tau)
            k3 = derivative(x + (h / 2) * k2, tau)
            k4 = derivative(x + h * k3, tau)
            x = x + (h / 6) * (k1 + 2 * (k2 + k3) + k4)
        x[2] = wrap_angle(x[2])
        state = x
    return log


def reference_log(path, build_dir):
    """(log columns, seconds per run, source) from backstep.simulate, else the CLI."""
    try:
        import backstep
    except ImportError:
        backstep = None
    if backstep is not None:
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            res = backstep.simulate(path, controller="fixed")
            best = min(best, time.perf_counter() - t0)
        lg = res.log
        cols = {n: np.asarray(lg[n]) for n in ("t", "x", "y", "theta", "tau_r", "tau_l")}
        return cols, best, "backstep.simulate (Python package)"
    cli = os.path.join(build_dir, "src", "backstep")
    if not os.access(cli, os.X_OK):
        sys.exit(f"numpy_loop: neither the backstep package nor {cli} is available")
    with tempfile.TemporaryDirectory() as d:
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([cli, "run", path, "--out", d], check=True, capture_output=True)
            best = min(best, time.perf_counter() - t0)
        data = np.genfromtxt(os.path.join(d, "log.csv"), delimiter=",", names=True)
    cols = {n: np.asarray(data[n]) for n in ("t", "x", "y", "theta", "tau_r", "tau_l")}
    return cols, best, f"{cli} run (C++ CLI, process start and CSV writing included)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="config/scenarios/circular.yaml")
    ap.add_argument("--build-dir", default="build")
    ap.add_argument("--repeat", type=int, default=3, help="NumPy runs (best is kept)")
    ap.add_argument("--out")
    a = ap.parse_args()

    np_best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        log = simulate_numpy(a.scenario)
        np_best = min(np_best, time.perf_counter() - t0)
    ref, ref_s, source = reference_log(a.scenario, a.build_dir)
    n = len(log)
    if len(ref["x"]) != n:
        sys.exit(f"numpy_loop: {n} periods here, {len(ref['x'])} in the reference")
    names = ["x", "y", "theta", "tau_r", "tau_l"]
    diffs = {}
    for i, name in enumerate(names, start=1):
        dv = np.abs(log[:, i] - ref[name])
        if name == "theta":
            dv = np.minimum(dv, 2 * PI - dv)
        diffs[name] = float(dv.max())
    worst = max(diffs.values())
    ok = worst <= 1e-6
    per_np, per_ref = np_best / n, ref_s / n
    ratio = per_np / per_ref
    print(f"scenario {a.scenario}: {n} control periods, fixed controller")
    print(f"agreement with {source}: max |diff| " + ", ".join(f"{k} {v:.2e}" for k, v in diffs.items())
          + f" -> {'OK' if ok else 'FAIL'} (tolerance 1e-6)")
    print(f"NumPy loop          {per_np * 1e6:10.2f} us per control period ({np_best:.3f} s per run, best of {a.repeat})")
    print(f"reference           {per_ref * 1e6:10.3f} us per control period ({ref_s * 1e3:.2f} ms per run, best of runs)")
    print(f"ratio NumPy / backstep = {ratio:.0f}x (target >= 200x: {'met' if ratio >= 200 else 'missed'})")
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"scenario": a.scenario, "periods": n, "reference": source, "max_abs_diff": diffs,
                       "agree_1e-6": ok, "numpy_us_per_period": per_np * 1e6,
                       "reference_us_per_period": per_ref * 1e6, "ratio": ratio}, f, indent=2)
        print(f"wrote {a.out}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
