"""Hostile sweep files (issue 35): each is one error `FILE:LINE: KEY: ...` and exit code 2, in seconds and in
bounded memory, and the report names the part of the criterion that failed.

The hostile files are tools/hostile-sweeps.py's cases (the table of docs/reliability.md): each runs the CLI
in a child with a timeout and an address-space limit, so a regression fails here instead of taking the
machine down.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import backstep
from backstep.sweep import load_sweep
from backstep.sweep.expressions import Expression, ExpressionError

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("hostile_sweeps", REPO / "tools" / "hostile-sweeps.py")
hostile = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = hostile  # dataclasses look their module up
_spec.loader.exec_module(hostile)

SECONDS = 20.0  # a case's bound, Python's start and the imports included (each takes about 1 s alone)


@pytest.mark.parametrize("case", hostile.CASES, ids=[c.name for c in hostile.CASES])
def test_a_hostile_sweep_file_is_one_error_line_and_exit_2_in_seconds(tmp_path, case):
    path, line, r = hostile.run_case(case, tmp_path, timeout=SECONDS)
    assert r.code is not None, f"killed after {r.seconds:.0f} s: {r.stderr[-300:]}"
    assert r.code == 2, r.stderr[-2000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr[-2000:]
    assert lines[0].startswith(f"backstep: error: {case.where(path, line)}{case.message}"), lines[0]
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_max_runs_is_the_limit_and_says_how_many_runs_and_how_much_memory(tmp_path, scenarios):
    path = tmp_path / "sweep.yaml"
    path.write_text(hostile.BASE.format(scenarios=scenarios, extra="", category=(
        "  grid:\n    parameters: {a: [1.0, 2.0, 3.0], b: {uniform: [0.5, 2.0]}}\n    samples: 4\n"
        "    overrides: {plant.mass_scale: a * b}")))
    assert load_sweep(path, max_runs=12).planned_runs == 12  # 3 grid points x 4 samples x 1 scenario x 1 controller
    with pytest.raises(backstep.ConfigError) as e:
        load_sweep(path, max_runs=11)
    assert str(e.value) == (f"{path}:6: categories.grid: the sweep has 12 runs, more than --max-runs 11; this "
                            f"category has 12 (3 grid points x 4 samples x 1 scenario x 1 controller). Planning them "
                            f"would take about 13.2 kB of memory before the first run; raise --max-runs if that is meant")


@pytest.mark.parametrize("text, message", [
    ("'x' * 3", "\"'x'\" is not a number"),
    ("a * 'x'", "\"'x'\" is not a number"),
    ("[a] * 3", "'[a]' is not a number"),
    ("sin('x')", "\"'x'\" is not a number"),
    ("2 ** 64", "2 ** 64 is beyond ±2^63"),
    ("3 ** 40", "an integer result beyond ±2^63"),
    ("int(1e300)", "an integer result beyond ±2^63"),
    ("(-8) ** 0.5", "is not a real number"),
    ("exp(1000)", "beyond a float's range"),
    ("a" * 10001, "an expression is at most 10000 characters"),
])
def test_expressions_take_numbers_as_operands_and_bound_their_results(text, message):
    with pytest.raises(ExpressionError) as e:
        Expression(text)({"a": 2})
    assert message in str(e.value)
    assert "\n" not in str(e.value) and len(str(e.value)) < 300


def test_bounded_expressions_still_compute_what_a_sweep_file_writes():
    env = {"a": 2, "seed": 7}
    assert Expression("2 ** 62 + seed")(env) == 2 ** 62 + 7
    assert Expression("2 ** -10000")(env) == 0.0
    assert Expression("max([a, 3, -1]) + min(a, 1)")(env) == 4
    assert Expression("round(a / 3, 2)")(env) == 0.67
    assert Expression("['paper', -a ** 2]")(env) == ["paper", -4]
    assert math.isinf(Expression("1e308 * 10")(env))


# -- the report: which part of the criterion failed ---------------------------------------------------------

def _start_pose_table(saturated: np.ndarray):
    """Two controllers, 4 starts each: every run converged; `saturated` (per run) failed the saturation part."""
    import pyarrow as pa

    n = saturated.size
    return pa.table({
        "run": np.arange(n), "case": np.arange(n) // 2, "controller": ["fixed", "adaptive-nn"] * (n // 2),
        "category": ["start"] * n, "error": pa.array([None] * n, type=pa.string()),
        "pass_position": np.ones(n, dtype=bool), "pass_faults": np.ones(n, dtype=bool),
        "pass_saturation": ~saturated, "success": ~saturated,
        "position_iae_m_s": np.full(n, 0.5), "magnitude": np.repeat([0.5, 1.0, 2.0, 4.0], 2),
        "p.ring": np.repeat([0.5, 1.0, 2.0, 4.0], 2), "p.offset": np.zeros(n),
    })


def _start_category():
    from backstep.sweep.spec import Category, Criterion, Parameter

    return Category("start", "", "ring [m]", [Parameter("ring", "grid", (0.5, 1.0, 2.0, 4.0)),
                                               Parameter("offset", "uniform", (-1.0, 1.0))], 1, "ring",
                    {"initial_pose": [0, 0, 0]}, None, Criterion(max_saturated_fraction=0.2), 0)


def test_a_start_pose_finding_names_the_saturation_criterion_when_every_start_converged():
    pytest.importorskip("pyarrow")
    from backstep.sweep.analysis import analyse
    from backstep.sweep.report import _initial_pose_findings

    saturated = np.array([True, False, True, False, False, False, False, False])  # fixed's first two starts
    an = analyse(_start_pose_table(saturated), ["fixed", "adaptive-nn"], ["start"], saturated.size)
    findings = _initial_pose_findings(an, _start_category())
    assert "does not hold" not in findings[0]
    claim, other = findings
    assert claim == ("The paper's \"zero tracking error regardless of initial position\", over 8 runs of start: "
                     "**holds** for every controller: every start converged to within 0.05 m.")
    assert other == ("The sweep's criterion asks more than tracking in start: fixed: 2 of 4 starts failed the "
                     "saturation criterion (a wheel saturated in more than 20% of the periods); every one of them "
                     "converged to within 0.05 m.")
    assert "()" not in claim + other  # no parameter is named radius or heading


def test_a_start_pose_finding_that_does_not_hold_counts_the_starts_that_did_not_converge():
    pytest.importorskip("pyarrow")
    import pyarrow as pa

    from backstep.sweep.analysis import analyse
    from backstep.sweep.report import _initial_pose_findings

    saturated = np.zeros(8, dtype=bool)
    table = _start_pose_table(saturated)
    lost = np.array([False] * 6 + [True, False])  # fixed from the farthest start
    table = table.set_column(table.column_names.index("pass_position"), "pass_position", pa.array(~lost))
    table = table.set_column(table.column_names.index("success"), "success", pa.array(~lost))
    an = analyse(table, ["fixed", "adaptive-nn"], ["start"], 8)
    (claim,) = _initial_pose_findings(an, _start_category())
    assert claim.endswith("**does not hold** for fixed (the position error over the last 20 % of the run not "
                          "within 0.05 m): fixed from 1 of 4 starts. It holds for adaptive-nn (every start converged).")
    assert "()" not in claim
