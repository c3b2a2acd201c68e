#!/usr/bin/env python3
"""ns per robot-period, side by side in one process on one core (make bench-batch):
backstep.simulate_batch (the SIMD kernel, each instruction set this CPU has),
backstep.simulate in a Python loop, a Numba loop (bench/numba_loop.py) and a JAX
vmap + jit loop (bench/jax_loop.py) of the same fixed-gain closed loop.

The robots: the circular scenario (40 s, 10 ms period, 10 RK4 substeps) from
initial poses on a ring around the reference start (radius up to 1 m, any
heading), seeded. Agreement: simulate_batch against simulate run by run (every
metric, and every log column of some runs: must be identical); Numba and JAX
against simulate (final pose and position IAE: they integrate the plant in
another order, so they agree to round-off, not bit for bit).

    python bench/batch_bench.py [--runs 512] [--loop-runs 32] [--out out/bench/batch.json]
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def pin_one_core():
    """Per-core figures: the whole process (JAX's threads too) on one CPU."""
    cpu = sorted(os.sched_getaffinity(0))[-1]
    os.sched_setaffinity(0, {cpu})
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    return cpu


def best_of(repeat, fn):
    best, value = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t0)
    return best, value


def loop_parameters(cfg):
    """The closed loop's numbers for the Numba and JAX loops, from the scenario the C++ core runs."""
    tr, bs = cfg.trajectory, cfg.controller.backstepping
    r, b = cfg.plant.robot, cfg.plant.friction.viscous
    R, L, d, mc = r.wheel_radius, r.half_track, r.com_offset, r.chassis_mass
    m = mc + 2 * r.wheel_mass
    inertia = r.chassis_inertia + mc * d * d + 2 * r.wheel_mass * L * L + 2 * r.wheel_diameter_inertia
    Mv, Mw = m + 2 * r.wheel_spin_inertia / R ** 2, inertia + 2 * L * L * r.wheel_spin_inertia / R ** 2
    circle = np.array([tr.centre[0], tr.centre[1], tr.radius, tr.speed, tr.start_angle, float(tr.direction)])
    gains = np.array([bs.gains.k_x, bs.gains.k_y, bs.gains.k_theta])
    limits = np.array([bs.limits.v_max, bs.limits.omega_max, bs.limits.accel_max, bs.limits.alpha_max])
    if abs(bs.wheel_pd.kp[0] - bs.wheel_pd.kp[1]) > 0 or abs(bs.wheel_pd.kd[0] - bs.wheel_pd.kd[1]) > 0:
        sys.exit("batch_bench: the Numba/JAX loops take one K_P and K_D for both wheels")
    pd = np.array([bs.wheel_pd.kp[0], bs.wheel_pd.kd[0], bs.wheel_pd.derivative_filter, bs.wheel_pd.torque_max,
                   1.0 if bs.wheel_pd.curvature_keeping else 0.0])
    plant = np.array([R, L, Mv, Mw, mc * d, 2 * b / R ** 2, 2 * b * L * L / R ** 2])
    if (cfg.robot.wheel_radius, cfg.robot.half_track) != (R, L):
        sys.exit("batch_bench: the Numba/JAX loops assume the controller's R, L are the plant's")
    return circle, gains, limits, pd, plant


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="config/scenarios/circular.yaml")
    ap.add_argument("--runs", type=int, default=512, help="robots for the batched, Numba and JAX loops")
    ap.add_argument("--loop-runs", type=int, default=32, help="robots for simulate() in a Python loop")
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions, the best is kept")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--skip-jax", action="store_true")
    ap.add_argument("--skip-numba", action="store_true")
    ap.add_argument("--out")
    a = ap.parse_args()
    cpu = pin_one_core()

    import backstep

    rng = np.random.default_rng(a.seed)
    base = backstep.load_scenario(a.scenario)
    start = np.array([base.initial_pose[0], base.initial_pose[1]])
    rho, phi, heading = rng.uniform(0, 1, a.runs), rng.uniform(-math.pi, math.pi, a.runs), rng.uniform(-math.pi, math.pi, a.runs)
    poses = [[float(start[0] + p * math.cos(f)), float(start[1] + p * math.sin(f)), float(h)]
             for p, f, h in zip(rho, phi, heading)]
    configs = [backstep.scenario_config(a.scenario, {"initial_pose": pose}) for pose in poses]
    periods = int(round(base.duration / base.control_period))
    robot_periods = a.runs * periods
    print(f"{a.scenario}: {a.runs} robots x {periods} periods ({base.substeps} RK4 substeps, "
          f"T = {base.control_period * 1e3:g} ms), one core (cpu {cpu})")
    results = {"scenario": a.scenario, "runs": a.runs, "periods": periods, "cpu": cpu, "ns_per_robot_period": {}}
    ns = results["ns_per_robot_period"]

    # simulate() in a Python loop: the reference for everything.
    loop_n = min(a.loop_runs, a.runs)
    reference = {}
    for controller in ("fixed", "adaptive-nn"):
        backstep.simulate(configs[0], controller)  # adaptive-nn: its pre-training outside the timing
        t0 = time.perf_counter()
        reference[controller] = [backstep.simulate(c, controller) for c in configs[:loop_n]]
        per = (time.perf_counter() - t0) / (loop_n * periods) * 1e9
        if controller == "adaptive-nn":  # simulate() pre-trains in every call: take that out
            t1 = time.perf_counter()
            backstep.simulate(a.scenario, controller, {"initial_pose": poses[0], "duration": base.control_period})
            per -= (time.perf_counter() - t1) / periods * 1e9
        ns[f"simulate loop {controller}"] = per
        print(f"  backstep.simulate loop, {controller:<14} {per:8.1f} ns per robot-period ({loop_n} robots)")

    # The batched simulator, each kernel.
    isas = [i for i in ("sse2", "avx2", "avx512") if _has_kernel(backstep, i)]
    agree = {}
    for controller in ("fixed", "adaptive-exact", "adaptive-nn"):
        for isa in isas:
            os.environ["BACKSTEP_BATCH_ISA"] = isa
            if controller == "adaptive-nn":
                backstep.simulate_batch(configs[:1], controller)  # the pre-training, once per robot
            seconds, res = best_of(a.repeat, lambda: backstep.simulate_batch(configs, controller))
            per = seconds / robot_periods * 1e9
            ns[f"simulate_batch {controller} {isa}"] = per
            extra = ""
            if controller in reference:
                ref = reference[controller]
                worst = max(abs(float(res.metrics[k][i]) - float(r.metrics[k] if r.metrics[k] is not None else np.nan))
                            if not (r.metrics[k] is None and math.isnan(res.metrics[k][i])) else 0.0
                            for i, r in enumerate(ref) for k in r.metrics)
                agree[f"{controller} {isa} metrics max |diff|"] = worst
                extra = f", metrics vs simulate: max |diff| {worst:.1e}"
            print(f"  simulate_batch {isa:<6}  {controller:<14} {per:8.1f} ns per robot-period "
                  f"({int(np.count_nonzero(res.batched))}/{len(res)} batched{extra})")
        os.environ.pop("BACKSTEP_BATCH_ISA", None)
    # Logs, bit for bit, on a few runs.
    few = min(8, loop_n)
    for controller in reference:
        res = backstep.simulate_batch(configs[:few], controller, logs=True)
        same = all(np.array_equal(res.logs[i].array, reference[controller][i].log.array) for i in range(few))
        agree[f"{controller} logs identical ({few} runs)"] = bool(same)
        print(f"  simulate_batch logs of {few} {controller} runs identical to simulate(): {same}")

    initial = np.array([[p[0], p[1], p[2], base.initial_velocity[0], base.initial_velocity[1]] for p in poses])
    params = loop_parameters(base)
    ref_fixed = np.array([[r.log["x"][-1], r.log["y"][-1], r.log["theta"][-1], r.metrics["position_iae_m_s"]]
                          for r in reference["fixed"]])

    def final_pose_diff(out):
        # The Numba and JAX loops integrate the full 5-state RK4 (the core integrates η first and rotates the
        # stage headings), so they agree with simulate() to round-off: compare their position IAE.
        return float(np.max(np.abs(out[:loop_n, 3] - ref_fixed[:, 3])))

    sys.path.insert(0, HERE)
    if not a.skip_numba:
        import numba_loop

        args = (periods, base.control_period, base.substeps) + params
        numba_loop.run(initial[:1], 2, *args[1:])  # compile
        seconds, out = best_of(a.repeat, lambda: numba_loop.run(initial, *args))
        ns["numba loop fixed"] = per = seconds / robot_periods * 1e9
        agree["numba position IAE max |diff|"] = dv = final_pose_diff(out)
        print(f"  Numba loop,              fixed          {per:8.1f} ns per robot-period (IAE vs simulate: {dv:.1e})")
    if not a.skip_jax:
        import jax_loop

        runner = jax_loop.make_runner(periods, base.control_period, base.substeps, *params)
        runner(initial).block_until_ready()  # compile
        seconds, out = best_of(a.repeat, lambda: np.asarray(runner(initial).block_until_ready()))
        ns["jax vmap+jit fixed"] = per = seconds / robot_periods * 1e9
        agree["jax position IAE max |diff|"] = dv = final_pose_diff(out)
        print(f"  JAX vmap + jit (float64), fixed          {per:8.1f} ns per robot-period (IAE vs simulate: {dv:.1e})")

    best = {c: min(v for k, v in ns.items() if k.startswith(f"simulate_batch {c} ")) for c in ("fixed", "adaptive-nn")}
    targets = {"fixed <= 100 ns": best["fixed"] <= 100, "adaptive-nn <= 300 ns": best["adaptive-nn"] <= 300}
    if "numba loop fixed" in ns:
        targets[">= 6x the Numba loop"] = ns["numba loop fixed"] / best["fixed"] >= 6
        print(f"  batched fixed vs Numba: {ns['numba loop fixed'] / best['fixed']:.1f}x")
    for k, v in targets.items():
        print(f"  target {k}: {'met' if v else 'missed'}")
    results.update(agreement=agree, targets=targets)
    if a.out:
        os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
        with open(a.out, "w") as f:
            json.dump(results, f, indent=2)
        print(f"wrote {a.out}")
    return 0


def _has_kernel(backstep, isa):
    try:
        backstep.batch_kernel(isa)
        return True
    except ValueError:
        return False


if __name__ == "__main__":
    sys.exit(main())
