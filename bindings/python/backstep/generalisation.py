"""Do the adaptive controllers generalise beyond the paper's four paths?

``python -m backstep generalisation --out out/generalisation``
(``make generalisation``) runs fixed, adaptive-exact and adaptive-nn on
every scenario of ``config/benchmark/`` (written by
``tools/make-benchmark-paths.py``: figure-eights, circles, S-curves and
lane changes, stop-and-go lines, random splines) and on the paper's four,
from the paper's gains and from detuned ones (K_y 5, K_theta 2), and writes
``report.md`` and ``summary.json``. The cut is 1 - IAE_adaptive / IAE_fixed
(position IAE from the same gains). Families are split into a design set
and a held-out set (each benchmark file's ``# held_out:`` line): a change
made while looking at the design set must hold on the held-out one.
Every run is ``backstep.simulate`` with overrides; nothing is computed here
but the ratios.
"""

from __future__ import annotations

import glob
import json
import os
import re
from typing import Any, Dict, List, Optional, Sequence

__all__ = ["CONTROLLERS", "GAIN_SETS", "PAPER_SCENARIOS", "benchmark_scenarios", "run_study", "write_report"]

CONTROLLERS = ("fixed", "adaptive-exact", "adaptive-nn")
GAIN_SETS = {"paper": {}, "detuned": {"controller.gains.k_y": 5.0, "controller.gains.k_theta": 2.0}}
PAPER_SCENARIOS = ("linear", "sinusoidal", "rectangular", "circular")


def _family(path: str) -> Dict[str, Any]:
    """The family and held-out flag from a benchmark file's comment lines."""
    family, held_out = None, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"#\s*family:\s*(\S+)", line)
            if m:
                family = m.group(1)
            m = re.match(r"#\s*held_out:\s*(true|false)", line)
            if m:
                held_out = m.group(1) == "true"
    if family is None or held_out is None:
        raise ValueError(f"{path}: expected '# family: NAME' and '# held_out: true|false' comment lines")
    return {"family": family, "held_out": held_out}


def benchmark_scenarios(config_dir: str = "config") -> List[Dict[str, Any]]:
    """Every benchmark scenario (path, name, family, held_out), then the paper's four (family 'paper')."""
    out = []
    for path in sorted(glob.glob(os.path.join(config_dir, "benchmark", "*.yaml"))):
        out.append({"path": path, "name": os.path.splitext(os.path.basename(path))[0], **_family(path)})
    for name in PAPER_SCENARIOS:
        out.append({"path": os.path.join(config_dir, "scenarios", name + ".yaml"), "name": name,
                    "family": "paper", "held_out": False})
    return out


def run_study(config_dir: str = "config", scenarios: Optional[Sequence[Dict[str, Any]]] = None,
              overrides: Optional[Dict[str, Any]] = None, echo=None) -> List[Dict[str, Any]]:
    """One dict per scenario x gain set x controller: IAE, the final gains, faults."""
    import numpy as np

    from .simulate import simulate

    rows = []
    for sc in scenarios if scenarios is not None else benchmark_scenarios(config_dir):
        for gains, gain_overrides in GAIN_SETS.items():
            for controller in CONTROLLERS:
                r = simulate(sc["path"], controller, {**gain_overrides, **(overrides or {})})
                log = r.log
                rows.append({"scenario": sc["name"], "family": sc["family"], "held_out": sc["held_out"],
                             "gains": gains, "controller": controller,
                             "iae": r.metrics["position_iae_m_s"], "faults": r.faults,
                             "finite": bool(np.isfinite(log["tau_r"]).all() and np.isfinite(log["tau_l"]).all()),
                             "final_gains": [float(log["k_x"][-1]), float(log["k_y"][-1]),
                                             float(log["k_theta"][-1])]})
        if echo:
            echo(f"generalisation: {sc['name']} done")
    return rows


def cuts(rows: List[Dict[str, Any]]) -> Dict[tuple, float]:
    """(scenario, gains, controller) -> 1 - IAE / IAE_fixed."""
    by = {(r["scenario"], r["gains"], r["controller"]): r for r in rows}
    out = {}
    for (scenario, gains, controller), r in by.items():
        if controller != "fixed":
            out[(scenario, gains, controller)] = 1 - r["iae"] / by[(scenario, gains, "fixed")]["iae"]
    return out


def write_report(rows: List[Dict[str, Any]], out_dir: str) -> str:
    """report.md and summary.json in out_dir; returns the report's path."""
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=1)
    c = cuts(rows)
    adaptive = [x for x in CONTROLLERS if x != "fixed"]
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    info = {r["scenario"]: r for r in rows}
    families = list(dict.fromkeys(r["family"] for r in rows))

    def mean(values: List[float]) -> float:
        return sum(values) / len(values) if values else float("nan")

    lines = ["# Beyond the paper's four paths: do the adaptive controllers generalise?", "",
             "Position IAE cut against the fixed controller from the same gains, 1 - IAE / IAE_fixed "
             "(positive: adaptation helps).",
             "Generated by `python -m backstep generalisation` (`make generalisation`).", "",
             "## By family", "",
             "| family | set | runs | detuned: " + " | detuned: ".join(adaptive) + " | paper gains: " +
             " | paper gains: ".join(adaptive) + " |",
             "|---|---|---|" + "---|" * (2 * len(adaptive))]
    for fam in families:
        members = [s for s in scenarios if info[s]["family"] == fam]
        held = "held out" if info[members[0]]["held_out"] else ("paper" if fam == "paper" else "design")
        cells = [f"{100 * mean([c[(s, g, a)] for s in members]):.1f} %" for g in ("detuned", "paper") for a in adaptive]
        lines.append(f"| {fam} | {held} | {len(members)} | " + " | ".join(cells) + " |")
    groups = [("design set", lambda s: info[s]["family"] not in ("paper",) and not info[s]["held_out"]),
              ("held-out set", lambda s: info[s]["held_out"]),
              ("whole benchmark set", lambda s: info[s]["family"] != "paper"),
              ("the paper's four", lambda s: info[s]["family"] == "paper")]
    for label, keep in groups:
        members = [s for s in scenarios if keep(s)]
        if not members:
            continue
        cells = [f"{100 * mean([c[(s, g, a)] for s in members]):.1f} %" for g in ("detuned", "paper") for a in adaptive]
        lines.append(f"| **{label}** | | {len(members)} | " + " | ".join(cells) + " |")
    lines += ["", "## Every scenario", "",
              "| scenario | family | fixed IAE detuned / paper [m s] | " +
              " | ".join(f"{a} cut detuned / paper" for a in adaptive) + " |",
              "|---|---|---|" + "---|" * len(adaptive)]
    by = {(r["scenario"], r["gains"], r["controller"]): r for r in rows}
    for s in scenarios:
        fixed = f"{by[(s, 'detuned', 'fixed')]['iae']:.3f} / {by[(s, 'paper', 'fixed')]['iae']:.3f}"
        cells = [f"{100 * c[(s, 'detuned', a)]:.1f} % / {100 * c[(s, 'paper', a)]:.1f} %" for a in adaptive]
        lines.append(f"| {s} | {info[s]['family']} | {fixed} | " + " | ".join(cells) + " |")
    bad = [r for r in rows if not r["finite"] or r["faults"]]
    lines += ["", f"Runs with a fault or a non-finite torque: {len(bad)} of {len(rows)}.", ""]
    path = os.path.join(out_dir, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))
    return path


def main(out_dir: str, config_dir: str = "config") -> int:
    rows = run_study(config_dir, echo=lambda s: print(s, flush=True))
    path = write_report(rows, out_dir)
    print(f"generalisation: {len(rows)} runs -> {path}")
    return 0 if all(r["finite"] and not r["faults"] for r in rows) else 1
