"""The report's section on the motions a robot really makes (issue 13).

Every core controller on each scenario of the comparison config's
``motions:`` list (config/motions/: reversing on a line and a circle, a
three-point turn with two cusps, a stop at a pose forwards and backed in, a
sensor blackout with the watchdog), with the final true pose error, the
position IAE and the x-y path figure. Converged: the final pose within
1 cm and 1 degree of the reference (docs/theory.md section 6).
"""
from __future__ import annotations

import math
import os
import time
from typing import Any, Dict, List, Sequence

__all__ = ["POSITION_TOLERANCE_M", "HEADING_TOLERANCE_DEG", "final_pose_error", "motion_runs", "motions_section"]

#: The issue's target at rest: within 1 cm and 1 degree of the goal.
POSITION_TOLERANCE_M = 0.01
HEADING_TOLERANCE_DEG = 1.0


def final_pose_error(log: Any) -> Dict[str, float]:
    """The true position [m] and heading [deg] error of the last row of a run's log."""
    dx = float(log["x_r"][-1]) - float(log["x"][-1])
    dy = float(log["y_r"][-1]) - float(log["y"][-1])
    dth = float(log["theta_r"][-1]) - float(log["theta"][-1])
    return {"position_m": math.hypot(dx, dy),
            "heading_deg": abs(math.degrees(math.atan2(math.sin(dth), math.cos(dth))))}


def motion_runs(paths: Sequence[str], controllers: Sequence[str], overrides: Sequence[str], out_dir: str,
                figures: bool, echo: Any = print) -> List[Dict[str, Any]]:
    """Run every controller the C++ core steps (the NMPC plans in Python and is left out) on
    each scenario file; the path figure of each goes to DIR/motions/<scenario>/."""
    from . import _core
    from .simulate import load_scenario, simulate

    core = set(_core.controller_types())
    chosen = [c for c in controllers if c in core]
    out: List[Dict[str, Any]] = []
    for path in paths:
        t0 = time.perf_counter()
        cfg = load_scenario(path, list(overrides), overrides_name="overrides")
        results = [simulate(cfg, c) for c in chosen]
        runs = []
        for r in results:
            err = final_pose_error(r.log)
            runs.append({"controller": r.controller, "faults": r.faults,
                         "position_iae_m_s": r.metrics.get("position_iae_m_s"),
                         "final_position_m": err["position_m"], "final_heading_deg": err["heading_deg"],
                         "converged": err["position_m"] < POSITION_TOLERANCE_M
                         and err["heading_deg"] < HEADING_TOLERANCE_DEG})
        entry: Dict[str, Any] = {"scenario": cfg.name, "file": os.path.relpath(path), "runs": runs}
        if figures:
            from .figures import DPI, path_figure

            rel = os.path.join("motions", cfg.name, "fig1_path.png")
            os.makedirs(os.path.join(out_dir, os.path.dirname(rel)), exist_ok=True)
            path_figure(results, subtitle="motions", order=chosen).savefig(os.path.join(out_dir, rel), dpi=DPI)
            entry["figure"] = rel
        out.append(entry)
        echo(f"  {cfg.name:<18} motions    {len(runs)} controllers  {time.perf_counter() - t0:5.1f} s")
    return out


def motions_section(summary: Dict[str, Any]) -> List[str]:
    """The section as Markdown lines (empty when the comparison ran no motions)."""
    motions = summary.get("motions") or []
    if not motions:
        return []
    lines = ["## The motions a robot really makes", "",
             "Reversing, cusps, stopping at a pose and a sensor blackout (docs/theory.md section 6), every "
             "controller the C++ core steps, each scenario's own gains. Converged: the final true pose within "
             f"{POSITION_TOLERANCE_M * 100:g} cm and {HEADING_TOLERANCE_DEG:g}° of the reference. Pure pursuit "
             "keeps its published goal behaviour (it stops within its 5 cm goal tolerance and does not turn to "
             "the goal heading).", ""]
    lines.append("| scenario | controller | converged | final position error [mm] | final heading error [°] "
                 "| position IAE [m s] | faults |")
    lines.append("|---|---|---|---|---|---|---|")
    for m in motions:
        for r in m["runs"]:
            iae = r.get("position_iae_m_s")
            lines.append(f"| `{m['scenario']}` | {r['controller']} | {'yes' if r['converged'] else 'no'} "
                         f"| {r['final_position_m'] * 1e3:.2f} | {r['final_heading_deg']:.2f} "
                         f"| {'–' if iae is None else f'{iae:.3f}'} | {r['faults']} |")
    lines.append("")
    for m in motions:
        if m.get("figure"):
            lines.append(f"![x–y path, {m['scenario']}]({m['figure']})")
            lines.append("")
    return lines
