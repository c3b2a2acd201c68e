"""The motions' figures, recomputed (issue 33): docs/results/motions.md's table (every controller on every
scenario of config/motions/, as tools/motions-table.py makes it) and the watchdog's figures in
docs/guide/motions.md. Each test reads the table or the sentence from the doc, recomputes it with
backstep.simulate and fails when a printed digit differs (compared at the printed precision)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import backstep

ROOT = Path(__file__).resolve().parents[2]
MOTIONS = ROOT / "config" / "motions"
CONTROLLERS = ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque", "pure-pursuit")
BACKSTEPPING = ("fixed", "adaptive-exact", "adaptive-nn")
BRAKING, HOLDING = 1 << 4, 1 << 8  # Status::watchdog_braking, Status::watchdog_holding (types.hpp)


def _flat(path: Path) -> str:
    return " ".join(path.read_text(encoding="utf-8").split())


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _table_rows() -> list[list[str]]:
    text = (ROOT / "docs" / "results" / "motions.md").read_text(encoding="utf-8")
    header = "| scenario | controller | converged | final position error [mm] | final heading error [deg] | position IAE [m s] |"
    assert header in text, "docs/results/motions.md: the motions table's header changed"
    lines = text[text.index(header):].splitlines()[2:]
    rows = []
    for line in lines:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def _row(scenario: str, controller: str) -> list[str]:
    """One row as tools/motions-table.py prints it (converged: final true pose error within 1 cm and 1 deg)."""
    r = backstep.simulate(MOTIONS / f"{scenario}.yaml", controller)
    log = r.log
    pos = math.hypot(log["x_r"][-1] - log["x"][-1], log["y_r"][-1] - log["y"][-1])
    head = abs(_wrap(log["theta_r"][-1] - log["theta"][-1]))
    ok = "yes" if pos < 0.01 and head < math.radians(1) else "no"
    return [scenario, controller, ok, f"{pos * 1e3:.2f}", f"{math.degrees(head):.2f}",
            f"{r.metrics['position_iae_m_s']:.3f}"]


def test_the_motions_table_is_every_controller_on_every_motion_recomputed():
    rows = _table_rows()
    scenarios = sorted(p.stem for p in MOTIONS.glob("*.yaml"))
    assert [(r[0], r[1]) for r in rows] == [(s, c) for s in scenarios for c in CONTROLLERS], \
        "docs/results/motions.md: the table is not every controller on every scenario of config/motions/"
    wrong = []
    for printed in rows:
        computed = _row(printed[0], printed[1])
        if computed != printed:
            wrong.append(f"printed {printed}, computed {computed}")
    assert not wrong, "docs/results/motions.md (tools/motions-table.py regenerates it):\n" + "\n".join(wrong)


def test_the_watchdog_brakes_stops_and_holds_where_the_motions_guide_says():
    text = _flat(ROOT / "docs" / "guide" / "motions.md")
    m = re.search(r"On config/motions/blackout.yaml \(([\d.]+) s at ([\d.]+) m/s, timeout ([\d.]+) s\) every "
                  r"back-stepping controller starts braking at t = ([\d.]+) s, stops in ([\d.]+) m "
                  r"\(v²/2a = ([\d.]+) m at ([\d.]+) m/s²\), holds from ([\d.]+) s and ends ([\d.]+) mm off the path",
                  text)
    assert m, "docs/guide/motions.md: the sentence on the watchdog's stop on blackout.yaml is gone"
    gap, speed, timeout, brake_at, stop, v2_2a, decel, hold_at, final_mm = m.groups()
    scenario = backstep.load_scenario(MOTIONS / "blackout.yaml")
    blackout = (5.0, 5.5)  # config/motions/blackout.yaml's sensors.blackout
    assert (float(gap), float(speed), float(timeout)) == pytest.approx(
        (blackout[1] - blackout[0], scenario.trajectory.speed, scenario.controller.watchdog_timeout))
    a = scenario.controller.backstepping.limits.accel_max
    assert float(decel) == a
    for controller in BACKSTEPPING:
        log = backstep.simulate(MOTIONS / "blackout.yaml", controller).log
        status = log["status"].astype(int)
        braking, holding = np.flatnonzero(status & BRAKING), np.flatnonzero(status & HOLDING)
        assert len(braking) and len(holding), controller
        k0, k1 = braking[0], holding[0]
        # the brake is one contiguous stretch ending where the hold starts
        assert list(braking) == list(range(k0, k1)), controller
        # the brake starts once the timeout has passed since the last valid measurement (the log's t is
        # the period's start: the period ending past blackout start + timeout)
        T = scenario.control_period
        assert blackout[0] + float(timeout) - T <= log["t"][k0] < blackout[0] + float(timeout) + T, controller
        travelled = math.hypot(log["x"][k1] - log["x"][k0], log["y"][k1] - log["y"][k0])
        v_b = log["v"][k0]
        # the claim's bound, not today's output: the stop is v_b^2/(2a) within one period's travel at v_b
        assert abs(travelled - v_b**2 / (2 * a)) <= v_b * T, (controller, travelled, v_b**2 / (2 * a))
        final = math.hypot(log["x_r"][-1] - log["x"][-1], log["y_r"][-1] - log["y"][-1])
        assert [f"{log['t'][k0]:.2f}", f"{travelled:.4f}", f"{v_b**2 / (2 * a):.4f}", f"{log['t'][k1]:.1f}",
                f"{final * 1e3:.1f}"] == [brake_at, stop, v2_2a, hold_at, final_mm], controller
        # at rest while holding
        assert np.all(np.abs(log["v"][k1:k1 + 10]) < 1e-4), controller


def test_the_adaptive_tuners_freeze_their_gains_while_the_posture_law_holds_the_stop():
    assert "The adaptive tuners freeze their gains meanwhile" in _flat(ROOT / "docs" / "guide" / "motions.md")
    posture = int(backstep.Status.posture)
    for controller in ("adaptive-exact", "adaptive-nn"):
        # the three-point turn drives (the tuner moves the gains), then rests at its last waypoint
        log = backstep.simulate(MOTIONS / "three_point_turn.yaml", controller).log
        resting = (log["status"].astype(int) & posture) != 0
        first = int(np.argmax(resting))
        assert 0 < first and resting[first:].all(), controller
        for gain in ("k_y", "k_theta"):
            assert np.ptp(log[gain][:first]) > 0, (controller, gain)  # tuned while driving
            assert np.all(log[gain][first:] == log[gain][first]), (controller, gain)  # frozen at rest
        # stopping at a pose rests from the start, a large error included: the gains never leave the initial ones
        for scenario in ("stop_at_pose", "stop_at_pose_reverse"):
            log = backstep.simulate(MOTIONS / f"{scenario}.yaml", controller).log
            assert ((log["status"].astype(int) & posture) != 0).all(), (scenario, controller)
            for gain in ("k_x", "k_y", "k_theta"):
                assert np.all(log[gain] == log[gain][0]), (scenario, controller, gain)


def test_the_motions_are_inert_on_the_paper_paths():
    """'All of it is off or inert on the paper's paths': no posture law, no watchdog and no reversing on the
    paper's four scenarios and circular_mismatch, every core controller (the 36 byte-identical logs were a
    comparison with the code before the motions, which this test cannot rerun; this is what made them so)."""
    assert "All of it is off or inert on the paper's paths" in _flat(ROOT / "docs" / "guide" / "motions.md")
    inert = int(backstep.Status.posture) | BRAKING | HOLDING
    for name in ("linear", "sinusoidal", "rectangular", "circular", "circular_mismatch"):
        for controller in CONTROLLERS:
            log = backstep.simulate(ROOT / "config" / "scenarios" / f"{name}.yaml", controller).log
            assert not np.any(log["status"].astype(int) & inert), (name, controller)
            assert np.all(log["v_r"] >= 0), (name, controller)
