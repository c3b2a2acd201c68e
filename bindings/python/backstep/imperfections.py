"""What each imperfection of a real robot's loop costs, and what the library does about it.

``python -m backstep imperfections --out out/imperfections`` (``make imperfections``)
runs every controller on the paper's four scenarios and circular_mismatch
under each condition below and writes ``report.md`` (tables of position IAE
and the TRUE steady-state error, the adaptive gains' range) and
``summary.json``. Every run is ``backstep.simulate`` with scenario
overrides: the study computes nothing itself.

Conditions (the keys are the scenario's, see config/README.md):

- ideal: the paper's loop (the controller sees the true state);
- (a) odometry from 1024-tick encoders;
- (b) pose noise 5 mm / 5 mm / 0.01 rad and velocity noise 0.02 m/s, rad/s,
  with and without the noise-robust settings of the adaptive controllers;
- (c) a 20 ms and a 50 ms measurement delay, without and with latency compensation;
- (d) a 20 ms actuator lag;
- (e) a DC-motor torque-speed limit that binds (stall 6 N m, no load 15 rad/s);
- (f) 5 % measurement dropout.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ._study import write_study

__all__ = ["CONDITIONS", "NOISE_ROBUST", "SCENARIOS", "run_study", "write_report"]

SCENARIOS = ("linear", "sinusoidal", "rectangular", "circular", "circular_mismatch")

_NOISE = {"sensors.pose_noise": [0.005, 0.005, 0.01], "sensors.velocity_noise": [0.02, 0.02]}

#: The settings against measurement noise: the pose filter (50 ms) for
#: every controller, and the network's learning dead zone (5 sqrt(2) sigma of
#: a one-period increment; only adaptive-nn reads it).
NOISE_ROBUST = {"controller.pose_filter.time_constant": 0.05,
                "controller.direct_model.dead_zone": [0.035, 0.035, 0.07]}

#: (name, description, overrides), in report order.
CONDITIONS: Tuple[Tuple[str, str, Dict[str, Any]], ...] = (
    ("ideal", "the true state, ideal motors", {}),
    ("odometry", "(a) odometry from 1024-tick encoders",
     {"sensors.feedback": "odometry", "sensors.encoder_ticks_per_rev": 1024}),
    ("noise", "(b) pose noise 5 mm, 0.01 rad; velocity noise 0.02", dict(_NOISE)),
    ("noise_robust", "(b) the same with the noise-robust settings", {**_NOISE, **NOISE_ROBUST}),
    ("delay20", "(c) 20 ms delay", {"sensors.delay": 0.02}),
    ("delay20_comp", "(c) 20 ms delay, compensated", {"sensors.delay": 0.02,
                                                      "controller.latency_compensation.delay": 0.02}),
    ("delay50", "(c) 50 ms delay", {"sensors.delay": 0.05}),
    ("delay50_comp", "(c) 50 ms delay, compensated", {"sensors.delay": 0.05,
                                                      "controller.latency_compensation.delay": 0.05}),
    ("lag20", "(d) 20 ms actuator lag", {"plant.actuator.time_constant": 0.02}),
    ("torque_speed", "(e) torque-speed limit (6 N m stall, 15 rad/s no load)",
     {"plant.actuator.stall_torque": 6, "plant.actuator.no_load_speed": 15}),
    ("dropout", "(f) 5 % dropout", {"sensors.dropout": 0.05}),
)


def _one(config_dir: str, scenario: str, controller: str, overrides: Dict[str, Any]) -> Dict[str, Any]:
    import numpy as np

    from . import _core
    from .simulate import simulate

    r = simulate(os.path.join(config_dir, "scenarios", scenario + ".yaml"), controller, overrides)
    log = r.log
    rows = log.rows
    # A faulted period (a dropout) logs no gains: the gains' statistics are
    # over the periods the controller ran.
    fault_bits = int(_core.Status.fault_invalid_input) | int(_core.Status.fault_invalid_dt)
    ran = (log["status"].astype(np.int64) & fault_bits) == 0
    tail = ran & (np.arange(rows) >= int(0.8 * rows))
    finite = all(bool(np.isfinite(log[c]).all()) for c in ("x", "y", "theta", "v", "omega", "tau_r", "tau_l"))
    out = {"scenario": scenario, "controller": controller,
           "iae": r.metrics["position_iae_m_s"],
           "steady": r.metrics["position_steady_state_rms_m"],
           "faults": r.faults, "finite": finite,
           "k_y": [float(np.min(log["k_y"][ran])), float(np.max(log["k_y"][ran])), float(np.mean(log["k_y"][tail]))],
           "k_theta": [float(np.min(log["k_theta"][ran])), float(np.max(log["k_theta"][ran])),
                       float(np.mean(log["k_theta"][tail]))],
           "saturated_fraction": r.metrics["saturated_fraction"]}
    return out


def run_study(config_dir: str = "config", controllers: Optional[Sequence[str]] = None,
              scenarios: Sequence[str] = SCENARIOS, echo=None) -> List[Dict[str, Any]]:
    """Every controller x scenario x condition; one dict of results per run."""
    from . import _core

    controllers = list(controllers or _core.controller_types())
    rows = []
    for cond, _, overrides in CONDITIONS:
        for controller in controllers:
            for scenario in scenarios:
                r = _one(config_dir, scenario, controller, overrides)
                r["condition"] = cond
                rows.append(r)
        if echo:
            echo(f"imperfections: {cond} done")
    return rows


def _cell(r: Dict[str, Any]) -> str:
    if not r["finite"]:
        return "NaN"
    return f"{r['iae']:.3f} / {1000 * r['steady']:.1f}"


def write_report(rows: List[Dict[str, Any]], out_dir: str) -> str:
    """report.md and summary.json in out_dir; returns the report's path."""
    by = {(r["condition"], r["controller"], r["scenario"]): r for r in rows}
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    lines = ["# The real loop: what each imperfection costs", "",
             "Position IAE [m s] / TRUE steady-state RMS error [mm] (last 20 % of the run, from the true pose,",
             "not the measured one). Generated by `python -m backstep imperfections` (`make imperfections`).", ""]
    # The summary: one row per condition, one cell per controller.
    lines += ["## Summary", "",
              "Position IAE relative to the ideal loop, mean over the scenarios (worst scenario), and the TRUE",
              "steady-state RMS error on the circle [mm] (the rectangle's corners dominate any worst case):", "",
              "| condition | " + " | ".join(controllers) + " |", "|---|" + "---|" * len(controllers)]
    for cond, desc, _ in CONDITIONS:
        cells = []
        for controller in controllers:
            ratios = [by[(cond, controller, s)]["iae"] / by[("ideal", controller, s)]["iae"] for s in scenarios]
            circle = by.get((cond, controller, "circular"))
            steady = f", {1000 * circle['steady']:.1f} mm" if circle else ""
            cells.append(f"{sum(ratios) / len(ratios):.2f} ({max(ratios):.2f}){steady}")
        lines.append(f"| {desc} | " + " | ".join(cells) + " |")
    lines.append("")
    for controller in controllers:
        lines += [f"## {controller}", "", "| condition | " + " | ".join(scenarios) + " |",
                  "|---|" + "---|" * len(scenarios)]
        for cond, desc, _ in CONDITIONS:
            cells = [_cell(by[(cond, controller, s)]) for s in scenarios if (cond, controller, s) in by]
            lines.append(f"| {desc} | " + " | ".join(cells) + " |")
        lines.append("")
    # Delay: how much of the cost compensation recovers.
    lines += ["## Latency compensation", "",
              "Share of the IAE a delay costs that compensation recovers, (IAE_delay - IAE_comp) / (IAE_delay - IAE_ideal):",
              "", "| controller | delay | " + " | ".join(scenarios) + " |", "|---|---|" + "---|" * len(scenarios)]
    for controller in controllers:
        for d in ("20", "50"):
            cells = []
            for s in scenarios:
                ideal, dl, cp = (by[(c, controller, s)]["iae"] for c in ("ideal", f"delay{d}", f"delay{d}_comp"))
                cells.append(f"{(dl - cp) / (dl - ideal):.0%}" if dl > ideal else "-")
            lines.append(f"| {controller} | {d} ms | " + " | ".join(cells) + " |")
    lines.append("")
    # The adaptive gains: where they settle.
    lines += ["## Where the adaptive gains settle", "",
              "K_y and K_theta, mean over the last 20 % of the run (range over the run):", "",
              "| controller | condition | " + " | ".join(scenarios) + " |", "|---|---|" + "---|" * len(scenarios)]
    for controller in [c for c in controllers if c.startswith("adaptive")]:
        for cond in ("ideal", "noise", "noise_robust", "delay50_comp", "dropout"):
            cells = []
            for s in scenarios:
                r = by[(cond, controller, s)]
                cells.append(f"{r['k_y'][2]:.0f} [{r['k_y'][0]:.0f}-{r['k_y'][1]:.0f}], "
                             f"{r['k_theta'][2]:.1f} [{r['k_theta'][0]:.1f}-{r['k_theta'][1]:.1f}]")
            lines.append(f"| {controller} | {cond} | " + " | ".join(cells) + " |")
    lines.append("")
    bad = [r for r in rows if not r["finite"]]
    lines += [f"Runs with a NaN in the state or the torque: {len(bad)} of {len(rows)}.", ""]
    return write_study(out_dir, rows, lines)


def main(out_dir: str, config_dir: str = "config") -> int:
    rows = run_study(config_dir, echo=lambda s: print(s, flush=True))
    path = write_report(rows, out_dir)
    print(f"imperfections: {len(rows)} runs -> {path}")
    return 0 if all(r["finite"] for r in rows) else 1
