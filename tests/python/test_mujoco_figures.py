"""docs/results/mujoco.md's figures, recomputed (issue 33) by backstep.mujoco.report's own functions.

Under `make test`: the open-loop table (every digit, both scenarios, the five timesteps: 6 s), the sentence
around it (it halves with the timestep, 1-2e-4 at 0.1 ms, |v| and |omega| of the torques) and the closed
loop's representative part, the rectangle with the physical limits (the six core controllers, the paper's
gains: 12 s). The closed loop's counts over all 120 engine runs (41 of 50, 60 of 60, ...) take about
4 minutes on 2 cores: that test runs with BACKSTEP_SLOW_TESTS=1 (`BACKSTEP_SLOW_TESTS=1 .venv/bin/python -m
pytest tests/python/test_mujoco_figures.py`) and is skipped otherwise."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from conftest import optional

mujoco = optional("mujoco", "mujoco")

from backstep.mujoco import report  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "results" / "mujoco.md"
SCENARIOS = ROOT / "config" / "scenarios"
CORE_FIVE = ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque")


def _flat() -> str:
    return " ".join(DOC.read_text(encoding="utf-8").split())


def _open_loop_rows() -> list[list[str]]:
    text = DOC.read_text(encoding="utf-8")
    header = "| engine timestep | v, circular | ω, circular |"
    assert header in text, "docs/results/mujoco.md: the open-loop table's header changed"
    rows = []
    for line in text[text.index(header):].splitlines()[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def _timestep(label: str) -> float:
    value, unit = label.split()
    assert unit == "ms", label
    return float(value) * 1e-3


@pytest.fixture(scope="module")
def open_loop():
    return {s: report.open_loop_study(str(SCENARIOS / f"{s}.yaml")) for s in ("circular", "circular_mismatch")}


def test_the_open_loop_table_is_the_studys(open_loop):
    rows = _open_loop_rows()
    assert [_timestep(r[0]) for r in rows] == pytest.approx(list(report.OPEN_LOOP_TIMESTEPS))
    computed = []
    for i, row in enumerate(rows):
        c, m = open_loop["circular"][i], open_loop["circular_mismatch"][i]
        computed.append([row[0]] + [f"{x:.1e}".replace("e-0", "e-") for x in
                                    (c["v_error"], c["omega_error"], m["v_error"], m["omega_error"])])
    assert rows == computed, "docs/results/mujoco.md's open-loop table:\n" + "\n".join(
        f"printed {p}\ncomputed {c}" for p, c in zip(rows, computed) if p != c)


def test_the_open_loop_difference_halves_with_the_timestep_to_1e4(open_loop):
    text = _flat()
    m = re.search(r"\|v\| to ([\d.]+) m/s, \|ω\| to ([\d.]+) rad/s, ([\d.]+) s\).*?it halves with the timestep, "
                  r"to ([\d.]+)–([\d.]+)e-4 at 0.1 ms", text)
    assert m, "docs/results/mujoco.md: the open-loop sentence is gone"
    circle = open_loop["circular"]
    assert [f"{circle[0]['v_max']:.1f}", f"{circle[0]['omega_max']:.1f}"] == [m.group(1), m.group(2)]
    lo, hi = float(m.group(4)) * 1e-4, float(m.group(5)) * 1e-4
    for rows in open_loop.values():
        for key in ("v_error", "omega_error"):
            errors = [r[key] for r in rows]
            # first order: the difference in proportion to the timestep, within 5 % at every step of the table
            for (dt0, e0), (dt1, e1) in zip(zip(report.OPEN_LOOP_TIMESTEPS, errors),
                                            zip(report.OPEN_LOOP_TIMESTEPS[1:], errors[1:])):
                assert e1 / e0 == pytest.approx(dt1 / dt0, rel=0.05), (key, dt1, e0, e1)
            # at 0.1 ms: within the printed range, to its one digit
            assert lo - 0.5e-4 <= errors[-1] < hi + 0.5e-4, (key, errors[-1])


def test_the_rectangle_with_the_physical_limits_is_the_plants():
    """The representative part of the closed loop: 'the rectangle's 12 included (within 0.3 %; the five
    back-stepping and computed-torque controllers within 0.08 %)', here its six runs with the paper's gains."""
    m = re.search(r"the rectangle's 12 included \(within ([\d.]+) %; the five back-stepping and computed-torque "
                  r"controllers within ([\d.]+) %\)", _flat())
    assert m, "docs/results/mujoco.md: the sentence on the rectangle with the physical limits is gone"
    # "within 0.3 %" to its printed digit: below 0.35 %; "within 0.08 %": below 0.085 %
    every, five = (float(m.group(1)) + 0.05) / 100, (float(m.group(2)) + 0.005) / 100
    path = str(SCENARIOS / "rectangular.yaml")
    for c in CORE_FIVE + ("pure-pursuit",):
        r = report.engine_run((path, c, report.physical_limits(1.0), {}))
        assert r["status"] == "ok", (c, r.get("detail"))
        assert abs(r["relative"]) <= (five if c in CORE_FIVE else every), (c, r["relative"])


def _counts(runs):
    ok = [r for r in runs if r["status"] == "ok"]
    return ok, [r for r in ok if abs(r["relative"]) <= 0.02], [r for r in ok if abs(r["relative"]) <= 0.005]


@pytest.mark.skipif(os.environ.get("BACKSTEP_SLOW_TESTS") != "1",
                    reason="the 120 engine runs take ~4 min: BACKSTEP_SLOW_TESTS=1 runs them")
def test_the_closed_loop_counts_over_every_run():
    text = _flat()
    free = re.search(r"the comparison's (\d+) runs \(5 scenarios × 5 controllers × 2 gain sets\) on MuJoCo at 1 ms: "
                     r"(\d+) are within 2 % of the plant's position IAE \(the largest difference ([\d.]+) %, "
                     r"computed-torque on the sinusoid; (\d+) within 0.5 %\). The other (\d+) are the rectangle.*?"
                     r"the tenth rectangle run, computed-torque with the detuned gains, finishes at \+([\d.]+) %",
                     text)
    held = re.search(r"with them \*\*all (\d+) runs of the six core controllers are within 2 % of the plant.*?"
                     r"the largest difference ([\d.]+) % \((\d+) within 0.5 %\)", text)
    assert free and held, "docs/results/mujoco.md: the closed loop's counts are gone"
    runs = report.closed_loop_runs(str(ROOT / "config" / "paper.yaml"), 2)
    five = [r for r in runs if r["controller"] in CORE_FIVE]  # the figures predate pure pursuit and the NMPC
    ok, within, close = _counts(five)
    largest = max(ok, key=lambda r: abs(r["relative"]))
    others = [r for r in five if r not in within]
    tenth = [r for r in five if r["scenario"] == "rectangular" and r in ok]
    assert [len(five), len(within), len(close), len(others)] == [int(free.group(i)) for i in (1, 2, 4, 5)]
    assert (f"{100 * abs(largest['relative']):.2f}", largest["controller"], largest["scenario"]) == (
        free.group(3), "computed-torque", "sinusoidal")
    assert all(r["scenario"] == "rectangular" and r["status"] != "ok" for r in others)
    assert [(r["controller"], r["gain_set"], f"{100 * r['relative']:.1f}") for r in tenth] == [
        ("computed-torque", "detuned", free.group(6))]
    pursuit = {r["scenario"] for r in runs if r["controller"] == "pure-pursuit" and r["status"] != "ok"}
    assert {"linear", "circular", "rectangular"} <= pursuit, pursuit
    nmpc = {r["scenario"]: r for r in runs if r["controller"] == "nmpc" and r["gain_set"] == "paper"}
    line = re.search(r"on the sinusoid, the rectangle and both circles it is within ([\d.]+) % of the plant with and "
                     r"without the physical limits \(the rectangle \+([\d.]+) %\); on the line it diverges without them "
                     r"\(at ([\d.]+) s, the cause not traced\) and is \+([\d.]+) % with them", text)
    assert line, "docs/results/mujoco.md: the NMPC's sentence is gone"
    assert nmpc["linear"]["status"] != "ok" and f"{nmpc['linear']['diverged_at']:.2f}" == line.group(3)
    assert f"{100 * nmpc['rectangular']['relative']:.1f}" == line.group(2)
    limited_all = report.closed_loop_runs(str(ROOT / "config" / "paper.yaml"), 2, report.physical_limits(1.0))
    nmpc_held = {r["scenario"]: r for r in limited_all if r["controller"] == "nmpc" and r["gain_set"] == "paper"}
    assert f"{100 * nmpc_held['linear']['relative']:.1f}" == line.group(4)
    for s in ("sinusoidal", "rectangular", "circular", "circular_mismatch"):
        for r in (nmpc[s], nmpc_held[s]):
            assert r["status"] == "ok" and abs(r["relative"]) <= (float(line.group(1)) + 0.05) / 100, (s, r)
    limited = [r for r in limited_all if r["controller"] != "nmpc"]  # the six core controllers
    ok, within, close = _counts(limited)
    assert [len(limited), len(within), len(close)] == [int(held.group(1)), int(held.group(1)), int(held.group(3))]
    assert f"{100 * max(abs(r['relative']) for r in ok):.2f}" == held.group(2)
    assert all(abs(r["relative"]) < 0.0035 for r in limited if r["controller"] == "pure-pursuit")  # "within 0.3 %"
