"""The report's findings are generated from the numbers: a synthetic summary in, the sentences out.

Each case is built so that its verdict can be worked out by hand from the
IAE values below (percentages relative to `fixed`, "same" within 1 %).
"""

from __future__ import annotations

from backstep.report import findings, render_report

PAPER = ["linear", "circular"]
EXTRA = "circular_mismatch"

# Position IAE [m s] by gain set, scenario, controller.
IAE = {
    "paper": {
        # adaptive-exact: -10 %, +5 %, -10 %; adaptive-nn: all within 1 %;
        # computed-torque: +0.4 % (same), -25 %, +10 %.
        "linear": {"fixed": 1.0, "adaptive-exact": 0.9, "adaptive-nn": 1.005, "computed-torque": 1.004},
        "circular": {"fixed": 2.0, "adaptive-exact": 2.1, "adaptive-nn": 2.01, "computed-torque": 1.5},
        EXTRA: {"fixed": 3.0, "adaptive-exact": 2.7, "adaptive-nn": 2.99, "computed-torque": 3.3},
    },
    "detuned": {
        # adaptive-exact: -40 %, -25 %, -20 %; adaptive-nn: -50 %, 0 %, +10 %;
        # computed-torque: +20 %, +10 %, +20 %.
        "linear": {"fixed": 2.0, "adaptive-exact": 1.2, "adaptive-nn": 1.0, "computed-torque": 2.4},
        "circular": {"fixed": 4.0, "adaptive-exact": 3.0, "adaptive-nn": 4.0, "computed-torque": 4.4},
        EXTRA: {"fixed": 5.0, "adaptive-exact": 4.0, "adaptive-nn": 5.5, "computed-torque": 6.0},
    },
}


def metrics(gs, sc, c, **changes):
    m = {"position_iae_m_s": IAE[gs][sc][c], "position_steady_state_rms_m": 0.001, "reach_time_s": 2.0,
         "angular_acceleration_integral_rad2_s3": 10.0, "torque_max_n_m": 5.0, "saturated_fraction": 0.0}
    m.update(changes)
    return m


def gains(spread=0.0):
    return {"k_x": {"initial": 1.0, "final": 1.0, "min": 1.0, "max": 1.0, "late_spread": 0.0},
            "k_y": {"initial": 5.0, "final": 6.0, "min": 5.0, "max": 7.0, "late_spread": spread}}


def summary(iae=IAE, special=None):
    """special: (gain set, scenario, controller) -> metric changes, or 'gains' -> late spread."""
    special = special or {}
    controllers = list(next(iter(next(iter(iae.values())).values())))
    runs = []
    for gs, per in iae.items():
        for sc in per:
            for c in controllers:
                extra = dict(special.get((gs, sc, c), {}))
                spread = extra.pop("late_spread", 0.0)
                runs.append({"gain_set": gs, "scenario": sc, "controller": c, "faults": 0,
                             "metrics": metrics(gs, sc, c, **extra) if iae is IAE else
                             {"position_iae_m_s": per[sc][c], **extra},
                             "gains": gains(spread) if "adaptive" in c else {}})
    scenarios = [{"name": sc, "extra": sc == EXTRA} for sc in next(iter(iae.values()))]
    return {"title": "synthetic", "config": "synthetic.yaml", "controllers": controllers,
            "gain_sets": {gs: [] for gs in iae}, "scenarios": scenarios, "runs": runs, "settings": {}}


def line_with(lines, *parts):
    hits = [s for s in lines if all(p in s for p in parts)]
    assert len(hits) == 1, f"expected one line with {parts}, got {hits}"
    return hits[0]


def test_the_gist_ranks_by_mean_change_over_the_paper_scenarios():
    out = findings(summary())
    assert line_with(out, "In short, gain set `paper`") == (
        "- **In short, gain set `paper`:** mean change of position IAE vs `fixed` over the 2 paper scenarios: "
        "`computed-torque` -12.3 %, `adaptive-exact` -2.5 %, `adaptive-nn` +0.5 %. "
        "`computed-torque` is the best on average.")
    detuned = line_with(out, "In short, gain set `detuned`")
    assert "`adaptive-exact` -32.5 %, `adaptive-nn` -25.0 %, `computed-torque` +15.0 %." in detuned
    assert detuned.endswith("`adaptive-exact` is the best on average.")


def test_which_controller_helps_where():
    out = findings(summary())
    assert line_with(out, "`adaptive-exact` vs `fixed`, gain set `paper`") == (
        "- `adaptive-exact` vs `fixed`, gain set `paper`: position IAE lower in linear (-10.0 %), "
        "circular_mismatch (-10.0 %); higher in circular (+5.0 %) - adaptation helps in 2 of 3 scenarios.")
    assert line_with(out, "`adaptive-exact` vs `fixed`, gain set `detuned`").endswith(
        "- adaptation helps in every scenario.")
    assert line_with(out, "`adaptive-nn` vs `fixed`, gain set `paper`").endswith(
        "position IAE within 1 % in linear, circular, circular_mismatch - no difference that matters (all within 1 %).")
    assert line_with(out, "`adaptive-nn` vs `fixed`, gain set `detuned`").endswith(
        "lower in linear (-50.0 %); higher in circular_mismatch (+10.0 %); within 1 % in circular "
        "- adaptation helps in 1 of 3 scenarios.")
    # Not an adaptive controller: "it", not "adaptation".
    assert line_with(out, "`computed-torque` vs `fixed`, gain set `paper`").endswith(
        "lower in circular (-25.0 %); higher in circular_mismatch (+10.0 %); within 1 % in linear "
        "- it helps in 1 of 3 scenarios.")
    assert line_with(out, "`computed-torque` vs `fixed`, gain set `detuned`").endswith("- it helps in none.")


def test_best_per_scenario():
    out = findings(summary())
    assert "  - linear: `adaptive-exact` (0.9 m s), 10.0 % lower than `fixed` (1 m s)." in out
    assert "  - circular_mismatch: `adaptive-exact` (4 m s), 20.0 % lower than `fixed` (5 m s)." in out


def test_how_much_of_the_detuning_loss_adaptation_recovers():
    out = findings(summary())
    # linear: fixed 1.0 -> 2.0 (+100 %); adaptive-exact 1.2 recovers (2.0-1.2)/(2.0-1.0) = 80 %,
    # adaptive-nn 1.0 all of it, computed-torque 2.4 does not help.
    line = line_with(out, "- linear: starting from gain set `detuned`")
    assert "changes `fixed`'s position IAE by +100.0 %" in line
    assert "`adaptive-exact` gets 80 % of that back (40.0 % lower)" in line
    assert "`adaptive-nn` gets 100 % of that back (50.0 % lower)" in line
    assert "`computed-torque` does not help (20.0 % higher than `fixed`)" in line


def test_the_papers_claims_hold_partly_or_not():
    out = findings(summary())
    # adaptive-exact: lower by > 1 % in linear only of the 2 paper scenarios (paper gains).
    assert line_with(out, "\"Better tracking than fixed-gain back-stepping\"", "`adaptive-exact`") == (
        "  - \"Better tracking than fixed-gain back-stepping\" (Figs. 5-31) for `adaptive-exact`: holds only partly "
        "with the paper's gains - lower position IAE (by more than 1 %) in 1 of 2 paper scenarios (linear); "
        "with gain set `detuned` in 2 of 2.")
    assert "`adaptive-nn`: does not hold with the paper's gains - lower position IAE (by more than 1 %) in 0 of 2" in \
        line_with(out, "\"Better tracking than fixed-gain back-stepping\"", "`adaptive-nn`")
    # computed-torque is not adaptive: the claims are checked for the adaptive controllers only.
    assert not [s for s in out if "\"Better tracking" in s and "computed-torque" in s]


def test_the_claim_holds_when_every_paper_scenario_is_better():
    iae = {"paper": {"linear": {"fixed": 1.0, "adaptive-exact": 0.5}, "circular": {"fixed": 1.0, "adaptive-exact": 0.9},
                     EXTRA: {"fixed": 1.0, "adaptive-exact": 1.5}}}
    out = findings(summary(iae))
    assert ("for `adaptive-exact`: holds with the paper's gains - lower position IAE (by more than 1 %) in 2 of 2 "
            "paper scenarios (linear, circular).") in line_with(out, "\"Better tracking")


def test_zero_error_reach_time_torque_and_settling_sentences():
    special = {
        ("detuned", "circular", "adaptive-exact"): {"position_steady_state_rms_m": 0.02},
        ("paper", "linear", "adaptive-exact"): {"reach_time_s": 1.0, "saturated_fraction": 0.05},
        ("paper", "circular", "adaptive-exact"): {"reach_time_s": None, "late_spread": 0.5},
    }
    out = findings(summary(special=special))
    assert line_with(out, "\"Zero tracking error", "`adaptive-exact`") == (
        "  - \"Zero tracking error regardless of trajectory and initial position\" for `adaptive-exact`: does not hold "
        "everywhere - steady-state RMS ≥ 1 cm in circular/detuned (0.02 m; `fixed` 0.001 m).")
    assert line_with(out, "\"Zero tracking error", "`adaptive-nn`").endswith(
        "holds to within 1 cm steady-state RMS (last 20 %) in every run, but `fixed` does so too, so it is not an "
        "advantage of adaptation.")
    assert line_with(out, "\"Small reach time\"", "`adaptive-exact`") == (
        "  - \"Small reach time\" for `adaptive-exact`: reaches the 5 cm band sooner than `fixed` in 1 of 2 scenarios "
        "(linear), later in circular.")
    assert line_with(out, "\"Torques within", "`adaptive-exact`").endswith("saturates in linear/paper (5.0 % of the time).")
    assert line_with(out, "\"Torques within", "`adaptive-nn`").endswith("holds: no period saturated.")
    # k_y's range is 2 (5 to 7): a late spread of 0.5 is 25 % of it, more than 5 %.
    assert line_with(out, "\"The gains become constant", "`adaptive-exact`").endswith(
        "not everywhere - still moving over the last 20 % of the run: k_y in circular/paper.")
    assert line_with(out, "\"The gains become constant", "`adaptive-nn`").endswith(
        "holds: over the last 20 % of every run each gain moves by less than 5 % of its range.")


def test_render_report_carries_the_findings_and_tables():
    s = summary()
    text = render_report(s)
    for line in findings(s):
        assert line in text
    assert "| linear | 1 | 0.9 (-10.0 %) |" in text
