"""The report's section on the peers (backstep.report_peers): its tables and findings
say what the numbers say, and `compare` writes it when a peer ran."""

from __future__ import annotations

import json

import pytest

from backstep.cli import main
from backstep.report_peers import peer_section

SCENARIOS = ["linear", "circular"]


def summary(iae):
    """A comparison summary: iae[(gain_set, scenario, controller)] -> position IAE."""
    runs = []
    for (gs, sc, c), v in iae.items():
        m = {"position_iae_m_s": v, "position_steady_state_rms_m": v / 100,
             "angular_acceleration_integral_rad2_s3": 10 * v, "torque_max_n_m": 8.0}
        run = {"gain_set": gs, "scenario": sc, "controller": c, "metrics": m}
        if c == "nmpc":
            run["solver"] = {"solves": 400, "failures": 1, "held_periods": 5, "iterations_median": 3,
                             "iterations_max": 40, "solve_time_median_s": 0.0025, "solve_time_worst_s": 0.02}
        runs.append(run)
    return {"controllers": sorted({c for _, _, c in iae}, key=["fixed", "adaptive-exact", "pure-pursuit",
                                                                "nmpc"].index),
            "gain_sets": ["paper", "detuned"], "scenarios": [{"name": s} for s in SCENARIOS], "runs": runs}


def numbers():
    # Paper gains: fixed 1.0, adaptive 1.02, pure pursuit 2.0 (worse), nmpc 0.5 (better).
    # Detuned: fixed 3.0, adaptive 1.1 (beats pure pursuit, trails nmpc).
    iae = {}
    for sc in SCENARIOS:
        for gs, fixed, adaptive in (("paper", 1.0, 1.02), ("detuned", 3.0, 1.1)):
            iae[(gs, sc, "fixed")] = fixed
            iae[(gs, sc, "adaptive-exact")] = adaptive
            iae[(gs, sc, "pure-pursuit")] = 2.0
            iae[(gs, sc, "nmpc")] = 0.5
    return iae


def test_no_peer_no_section():
    iae = {k: v for k, v in numbers().items() if k[2] in ("fixed", "adaptive-exact")}
    assert peer_section(summary(iae)) == []


def test_tables_and_findings_follow_the_numbers():
    text = "\n".join(peer_section(summary(numbers())))
    # The IAE table: fixed, the best back-stepping per gain set, then the peers.
    assert "| linear | 1 | 1 (`fixed`) | 3 | 1.1 (`adaptive-exact`) | 2 | 0.5 |" in text
    # nmpc has the lowest IAE everywhere, whatever the gain set.
    for gs in ("paper", "detuned"):
        assert f"**Lowest position IAE, back-stepping with gain set `{gs}`:** `nmpc` in linear (0.5 m s), " \
               "circular (0.5 m s)." in text
    # Pure pursuit against fixed: worse by 100 % with paper gains, better by a third detuned.
    assert "`pure-pursuit` against back-stepping with gain set `paper`, position IAE over the 2 paper " \
           "scenarios: `fixed`: pure-pursuit lower in 0 of 2 (IAE +100 % to +100 %)" in text
    assert "`fixed`: pure-pursuit lower in 2 of 2 (IAE -33 % to -33 %)" in text
    # What adaptation buys from detuned gains: beats pure pursuit, trails the NMPC.
    assert "linear: `fixed` 3 → `adaptive-exact` 1.1 m s, which beats `pure-pursuit` (2)" in text
    assert "linear: `fixed` 3 → `adaptive-exact` 1.1 m s, which trails `nmpc` (0.5)" in text
    # Every controller in each metric's table, a row per scenario and gain set.
    assert "| linear | detuned | 0.03 | 0.011 | 0.02 | 0.005 |" in text  # steady-state RMS
    assert "| circular | paper | 10 | 10.2 | 20 | 5 |" in text  # ∫ω̇² dt
    # The solver table reports failures and held periods as given.
    assert "| linear | 400 | 1 | 5 | 3 | 40 | 2.50 | 20.00 |" in text


def test_a_peer_that_matches_is_said_to_match():
    iae = numbers()
    for sc in SCENARIOS:
        iae[("paper", sc, "pure-pursuit")] = iae[("detuned", sc, "pure-pursuit")] = 1.1
    text = "\n".join(peer_section(summary(iae)))
    assert "which matches `pure-pursuit` (1.1)" in text


@pytest.mark.filterwarnings("error")
def test_compare_writes_the_peer_section(tmp_path, scenarios):
    cfg = tmp_path / "peers.yaml"
    cfg.write_text(f"scenarios: [{scenarios / 'linear.yaml'}]\n"
                   "controllers: [fixed, pure-pursuit, nmpc]\n"
                   "gain_sets: {paper: {}}\n"
                   "overrides: {duration: 1.0}\n")
    out = tmp_path / "out"
    assert main(["compare", str(cfg), "--out", str(out), "--no-figures", "--jobs", "1"]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Back-stepping against the controllers users pick instead" in report
    runs = json.loads((out / "summary.json").read_text())["runs"]
    nmpc = [r for r in runs if r["controller"] == "nmpc"][0]
    assert nmpc["solver"]["solves"] == 20 and nmpc["gains"] == {}
    assert "| linear | 20 | 0 | 0 |" in report
