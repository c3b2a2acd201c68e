#!/usr/bin/env python3
"""The real bases of config/robots/ on the paper's scenarios (issue 29).

    .venv/bin/python tools/robots-table.py generate          # config/robots/<robot>/<scenario>.yaml
    .venv/bin/python tools/robots-table.py check             # exit 1 if those files are not what generate writes
    .venv/bin/python tools/robots-table.py table [--jobs 2]  # every controller, plant, MuJoCo: docs/results/robots.md

generate: each robot file config/robots/<robot>.yaml (the cited numbers: robot, limits, wheel loop,
motors, and the paper's circle scaled to the robot) and each of the paper's four scenarios
(config/scenarios/) make config/robots/<robot>/<scenario>.yaml: the paper's path scaled by
s = the robot's reference speed / 0.5 m/s in length at the same time scale (so the same turn
rates and durations), the robot's sections, and each controller's length- and speed-dependent
parameters scaled by the same rule (RULES below: lengths x s, speeds x s, weights on squared
lengths / s^2, the adaptive bounds with the gains, the torque-valued parameters of the neural
computed torque with the torque limit; the adaptive learning rates stay the paper's: scaled by
f^2 / s^2, as a gain f times the paper's on a path s times its size would want, the TurtleBots'
adaptive runs stalled on the line). table: every controller of backstep.controller_types() on each of them, on the
core's plant and on MuJoCo (backstep.mujoco.simulate, its MJCF generated from the same file),
plus the fixed controller with the paper's gains unscaled where the robot's gains differ, with
the gains scaled (k_y / s^2, k_theta / s) where the robot keeps the paper's, and with the
paper's wheel loop (kp 5, kd 0.02, torque_max 10): what retuning each robot needed.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
ROBOTS = ("turtlebot3_burger", "turtlebot3_waffle_pi", "clearpath_jackal", "clearpath_husky")
SCENARIOS = ("linear", "sinusoidal", "rectangular", "circular")
PAPER_SPEED = 0.5  # [m/s], every paper scenario's reference speed
PAPER_CIRCLE_GAINS = {"k_x": 1.0, "k_y": 55.0, "k_theta": 15.0}
OUT = REPO / "docs" / "results" / "robots.md"
CACHE = REPO / "out" / "robots" / "results.json"

# trajectory keys that are lengths or speeds (x s), by type
LENGTHS = {"linear": ("start", "speed"), "sinusoidal": ("start", "forward_speed", "amplitude"),
           "rectangular": ("corners", "speed"), "circular": ("centre", "radius", "speed")}


def _scale(value, s):
    if isinstance(value, list):
        return [_scale(v, s) for v in value]
    return float(value) * s


def robot_scenario(robot: str, scenario: str) -> dict:
    """The paper's `scenario` on `robot`, as a scenario dict (what generate writes)."""
    spec = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
    paper = yaml.safe_load((REPO / "config" / "scenarios" / f"{scenario}.yaml").read_text())
    s = spec["trajectory"]["speed"] / PAPER_SPEED
    traj = dict(paper["trajectory"])
    for key in LENGTHS[traj["type"]]:
        traj[key] = _scale(traj[key], s)
    pose = list(paper.get("initial_pose", [0.0, 0.0, 0.0]))
    pose = [pose[0] * s, pose[1] * s, pose[2]]
    ctrl = json.loads(json.dumps(spec["controller"]))
    # the robot's gains, times the paper scenario's over the paper circle's (the rectangle's k_y is 65)
    gains = {k: ctrl["gains"][k] * paper["controller"]["gains"][k] / PAPER_CIRCLE_GAINS[k] for k in PAPER_CIRCLE_GAINS}
    ctrl["gains"] = gains
    lim, pd = ctrl["limits"], ctrl["wheel_pd"]
    f = {k: gains[k] / paper["controller"]["gains"][k] for k in ("k_y", "k_theta")}  # the robot's gain factors
    ctrl["adaptive"] = {"k_min": {"k_y": 1.0 * f["k_y"], "k_theta": 0.5 * f["k_theta"]},
                        "k_max": {"k_y": 400.0 * f["k_y"], "k_theta": 80.0 * f["k_theta"]}}
    ctrl["direct_model"] = {"speed_scale": lim["v_max"], "turn_scale": lim["omega_max"]}
    tau = pd["torque_max"] / 10.0  # the robot's torque limit over the paper's
    ctrl["nn_computed_torque"] = {"k4": pd["kp"], "k_z": 0.02 * pd["kp"] / 5.0, "w_max": 50.0 * tau,
                                  "learning_rate_w": 10.0 * tau, "learning_rate_v": 1.0 * tau,
                                  "speed_scale": lim["v_max"], "turn_scale": lim["omega_max"],
                                  "accel_scale": lim["accel_max"] / 2, "alpha_scale": lim["alpha_max"] / 3}
    ctrl["pure_pursuit"] = {"min_lookahead_distance": 0.1 * s, "max_lookahead_distance": 0.5 * s,
                            "regulation_min_radius": 0.9 * s, "regulation_min_speed": 0.25 * s,
                            "approach_distance": 0.6 * s, "approach_min_speed": 0.05 * s,
                            "goal_tolerance": 0.05 * s, "rotate_speed": min(1.8, 0.8 * lim["omega_max"])}
    ctrl["nmpc"] = {"weights": {"position": 10.0 / s ** 2, "speed": 0.1 / s ** 2, "acceleration": 0.01 / s ** 2}}
    out = {"name": f"{robot}_{scenario}", "duration": paper["duration"], "initial_pose": pose,
           "initial_velocity": [0.0, 0.0], "trajectory": traj, "robot": spec["robot"],
           "simulation": spec["simulation"], "controller": ctrl}
    for key in ("plant", "mujoco"):
        if key in spec:
            out[key] = spec[key]
    return out


def _text(robot: str, scenario: str) -> str:
    spec = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
    s = spec["trajectory"]["speed"] / PAPER_SPEED
    head = (f"# Generated by tools/robots-table.py generate: do not edit. The paper's {scenario} "
            f"(config/scenarios/{scenario}.yaml)\n# on {robot}, scaled by s = {s:g} in length (same time scale); "
            f"the robot's numbers and their\n# sources: config/robots/{robot}.yaml; the scaling rules: the "
            f"tool's docstring.\n")
    return head + yaml.safe_dump(robot_scenario(robot, scenario), sort_keys=False, default_flow_style=None, width=110)


def generate(check: bool = False) -> int:
    stale = []
    for robot in ROBOTS:
        d = REPO / "config" / "robots" / robot
        d.mkdir(exist_ok=True)
        for scenario in SCENARIOS:
            p, text = d / f"{scenario}.yaml", _text(robot, scenario)
            if check:
                if not p.is_file() or p.read_text() != text:
                    stale.append(str(p.relative_to(REPO)))
            else:
                p.write_text(text)
    if stale:
        print("stale (run tools/robots-table.py generate): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


def _one(job):
    robot, scenario, controller, engine, variant = job
    import backstep

    path = REPO / "config" / "robots" / robot / f"{scenario}.yaml"
    overrides = {}
    paper = yaml.safe_load((REPO / "config" / "scenarios" / f"{scenario}.yaml").read_text())
    spec = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
    s = spec["trajectory"]["speed"] / PAPER_SPEED
    if variant == "paper gains":
        overrides = {f"controller.gains.{k}": v for k, v in paper["controller"]["gains"].items()}
    elif variant == "gains scaled":
        g = paper["controller"]["gains"]
        overrides = {"controller.gains.k_y": g["k_y"] / s ** 2, "controller.gains.k_theta": g["k_theta"] / s}
    elif variant == "paper wheel loop":
        overrides = {f"controller.wheel_pd.{k}": v for k, v in paper["controller"]["wheel_pd"].items()
                     if k in ("kp", "kd", "torque_max")}
        overrides["plant.actuator.stall_torque"] = max(spec["plant"]["actuator"]["stall_torque"], 10.0)
    t0 = time.perf_counter()
    try:
        if engine == "mujoco":
            import backstep.mujoco as bm

            r = bm.simulate(path, controller, overrides)
        else:
            r = backstep.simulate(path, controller, overrides)
    except Exception as e:  # an engine that tumbled, a solver that failed: the row says so
        return {"job": list(job), "error": f"{type(e).__name__}: {str(e).split(': ', 1)[-1][:120]}"}
    m = r.metrics
    tail = np.hypot(np.asarray(r.log["e_x"])[-200:], np.asarray(r.log["e_y"])[-200:])
    return {"job": list(job), "iae": m["position_iae_m_s"], "end": float(tail.max()),
            "ss_rms": m["position_steady_state_rms_m"],
            "reach": m["reach_time_s"], "tau": m["torque_max_n_m"], "sat": m["saturated_fraction"],
            "faults": r.faults, "seconds": time.perf_counter() - t0}


def jobs():
    import backstep

    out = []
    for robot in ROBOTS:
        spec = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
        differ = any(spec["controller"]["gains"][k] != PAPER_CIRCLE_GAINS[k] for k in PAPER_CIRCLE_GAINS)
        scaled = spec["trajectory"]["speed"] != PAPER_SPEED
        for scenario in SCENARIOS:
            for engine in ("plant", "mujoco"):
                for c in backstep.controller_types():
                    out.append((robot, scenario, c, engine, ""))
                if differ:
                    out.append((robot, scenario, "fixed", engine, "paper gains"))
                elif scaled:
                    out.append((robot, scenario, "fixed", engine, "gains scaled"))
                out.append((robot, scenario, "fixed", engine, "paper wheel loop"))
    return out


def converged(r: dict, s: float) -> bool:
    """The run ended on the path: its position error over the last 2 s under 5 cm x s (the path's scale)."""
    return "error" not in r and math.isfinite(r["end"]) and r["end"] < 0.05 * s


def _cell(r: dict, s: float) -> str:
    if "error" in r:
        return f"failed ({r['error']})"
    reach = "never" if r["reach"] is None else f"{r['reach']:.2f}"
    mark = "" if converged(r, s) else " (not converged)"
    return f"{r['iae']:.4g} / {r['end']:.2g} / {reach} / {r['tau']:.3g}{mark}"


def table(results: list) -> str:
    by = {tuple(r["job"]): r for r in results}
    lines = ["# Results: real robots", "",
             "Every controller on the paper's four scenarios scaled to four real bases (config/robots/, "
             "[the guide](../guide/robots.md)), on the core's plant and on MuJoCo (its model generated from the "
             "same file). Generated by `.venv/bin/python tools/robots-table.py table` (it writes this file; "
             "the scenario files come from `tools/robots-table.py generate`).", "",
             "Each cell: position IAE [m s] / largest position error over the last 2 s [m] / reach time [s] "
             "(error below 5 cm for good) / max |torque| [N m]; *not converged* where that end error is above "
             "5 cm x s (s: the path's scale). The IAE scales with the path (a TurtleBot's paths are a "
             "quarter of the paper's): compare within a robot. \"fixed (paper gains)\" is the fixed "
             "controller with the paper's gains unscaled, where the robot's own differ; \"fixed (gains scaled)\" "
             "with the paper's gains scaled with the path (k_y / s^2, k_theta / s), where the robot keeps the "
             "paper's; \"fixed (paper wheel loop)\" with the paper's kp 5, kd 0.02, torque_max 10 (and a motor "
             "of at least 10 N m).", ""]
    for robot in ROBOTS:
        spec = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
        s = spec["trajectory"]["speed"] / PAPER_SPEED
        g, lim = spec["controller"]["gains"], spec["controller"]["limits"]
        lines += [f"## {robot}", "",
                  f"`config/robots/{robot}.yaml`: reference speed {spec['trajectory']['speed']:g} m/s (scale "
                  f"s = {s:g}), limits v {lim['v_max']:g} m/s, omega {lim['omega_max']:g} rad/s, accel "
                  f"{lim['accel_max']:g} m/s^2, alpha {lim['alpha_max']:g} rad/s^2; circle gains k_x "
                  f"{g['k_x']:g}, k_y {g['k_y']:g}, k_theta {g['k_theta']:g}; wheel loop kp "
                  f"{spec['controller']['wheel_pd']['kp']:g}, torque_max "
                  f"{spec['controller']['wheel_pd']['torque_max']:g} N m.", "",
                  "| scenario | controller | plant | MuJoCo |", "|---|---|---|---|"]
        ok = total = 0
        for scenario in SCENARIOS:
            for key in sorted({(j[2], j[4]) for j in by if j[0] == robot and j[1] == scenario},
                              key=lambda k: (k[1], _order(k[0]))):
                c, paper = key
                cells = []
                for engine in ("plant", "mujoco"):
                    r = by.get((robot, scenario, c, engine, paper))
                    cells.append("not run" if r is None else _cell(r, s))
                    if r is not None and not paper:
                        total += 1
                        ok += converged(r, s)
                name = f"{c} ({paper})" if paper else c
                lines.append(f"| {scenario} | {name} | {cells[0]} | {cells[1]} |")
        lines += ["", f"{ok} of {total} runs with the robot's defaults converged.", ""]
    return "\n".join(lines) + "\n"


def _order(c: str) -> int:
    import backstep

    names = backstep.controller_types()
    return names.index(c) if c in names else len(names)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("command", choices=("generate", "check", "table"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="table: only write docs from out/robots/results.json")
    a = ap.parse_args()
    if a.command in ("generate", "check"):
        return generate(check=a.command == "check")
    if generate(check=True):
        return 1
    if a.reuse:
        results = json.loads(CACHE.read_text())
    else:
        todo = jobs()
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            results = []
            for i, r in enumerate(pool.map(_one, todo, chunksize=1)):
                results.append(r)
                if (i + 1) % 20 == 0:
                    print(f"{i + 1}/{len(todo)} runs, {time.perf_counter() - t0:.0f} s", flush=True)
        CACHE.parent.mkdir(parents=True, exist_ok=True)
        CACHE.write_text(json.dumps(results, indent=1))
    OUT.write_text(table(results))
    print(f"wrote {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
