"""Claims in the guides' prose, recomputed: each test reads the sentence from the doc and fails
when the code and the text disagree (the tables of docs/results/ are held by ctest's ReadmeFigures)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import backstep

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "config" / "scenarios"
PAPER = ("linear", "sinusoidal", "rectangular", "circular", "circular_mismatch")


def _percent(text: str) -> float:
    return float(text.replace("−", "-").replace("+", ""))


def test_what_the_physical_limits_cost_is_what_the_real_loop_guide_says():
    text = " ".join((ROOT / "docs" / "guide" / "real-loop.md").read_text(encoding="utf-8").split())
    m = re.search(r"against off\): ([+−-][\d.]+) to ([+−-][\d.]+) % for the back-stepping controllers .*?"
                  r"up to ([+−-][\d.]+) % for computed-torque and ([+−-][\d.]+) % for nn-computed-torque, "
                  r"([+−-][\d.]+) to ([+−-][\d.]+) % for pure pursuit", text)
    assert m, "docs/guide/real-loop.md: the sentence on what controller.limits.physical costs is gone"
    said = [_percent(g) for g in m.groups()]
    cost = {}
    for name in PAPER:
        for c in ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque", "pure-pursuit"):
            free = backstep.simulate(SCENARIOS / f"{name}.yaml", c).metrics["position_iae_m_s"]
            held = backstep.simulate(SCENARIOS / f"{name}.yaml", c, {"controller.limits.physical": True})
            cost.setdefault(c, []).append(100 * (held.metrics["position_iae_m_s"] / free - 1))
    backstepping = cost["fixed"] + cost["adaptive-exact"] + cost["adaptive-nn"]
    measured = [min(backstepping), max(backstepping), max(cost["computed-torque"]),
                max(cost["nn-computed-torque"]), min(cost["pure-pursuit"]), max(cost["pure-pursuit"])]
    assert measured == pytest.approx(said, abs=0.051), (said, [round(x, 2) for x in measured])


def test_the_lateral_force_the_limits_leave_unbounded_is_what_the_guide_says():
    text = " ".join((ROOT / "docs" / "guide" / "real-loop.md").read_text(encoding="utf-8").split())
    m = re.search(r"m v ω alone reaches ([\d.]+) μ N_w with fixed gains and ([\d.]+) μ N_w with computed-torque", text)
    assert m, "docs/guide/real-loop.md: the sentence on the unbounded lateral force is gone"
    over = {"trajectory.speed": 1.4, "controller.limits.physical": True, "duration": 12}
    path = SCENARIOS / "rectangular.yaml"
    robot = backstep.load_scenario(path, over).plant.robot
    limits = backstep.TractionLimits(robot)
    measured = []
    for controller in ("fixed", "computed-torque"):
        log = backstep.simulate(path, controller, over).log
        v_dot = np.gradient(log["v"], log["t"])
        lateral = [abs(robot.total_mass() * log["v"][k] * log["omega"][k]) / (robot.friction_coefficient * limits.forces(
            log["tau_r_applied"][k] + log["tau_l_applied"][k], log["omega"][k], v_dot[k])["wheel_normal"])
            for k in range(log.rows)]
        measured.append(max(lateral))
    assert measured == pytest.approx([float(g) for g in m.groups()], abs=0.006), measured
