"""The real loop's figures, recomputed (issue 33): docs/results/imperfections.md's table and its claims
(latency compensation, the gains under noise, NaNs, dropout) and the predictors' figures in
docs/guide/real-loop.md. The study is run once (backstep.imperfections.run_study: every controller on the
paper's four scenarios and circular_mismatch under every condition, a few seconds); each test reads its
table or sentence from the doc and fails when a printed digit differs or a stated bound does not hold."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import backstep
from backstep import imperfections

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "results" / "imperfections.md"
GUIDE = ROOT / "docs" / "guide" / "real-loop.md"
BACKSTEPPING = ("fixed", "adaptive-exact", "adaptive-nn")
COMPUTED_TORQUE = ("computed-torque", "nn-computed-torque")
PAPER = ("linear", "sinusoidal", "rectangular", "circular")


def _flat(path: Path) -> str:
    return " ".join(path.read_text(encoding="utf-8").split())


def _range(text: str) -> tuple[float, float]:
    lo, hi = re.split(r"[–-]", text)
    return float(lo), float(hi)


@pytest.fixture(scope="module")
def study():
    rows = imperfections.run_study(config_dir=str(ROOT / "config"))
    return rows, {(r["condition"], r["controller"], r["scenario"]): r for r in rows}


def _summary_table(markdown: str) -> list[str]:
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| condition | fixed |"))
    out = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        out.append(line.strip())
    return out


def test_the_imperfections_table_is_the_studys_summary(study, tmp_path):
    rows, _ = study
    report = Path(imperfections.write_report(rows, str(tmp_path))).read_text(encoding="utf-8")
    printed, computed = _summary_table(DOC.read_text(encoding="utf-8")), _summary_table(report)
    assert printed == computed, ("docs/results/imperfections.md's table differs from `python -m backstep "
                                 "imperfections`'s summary:\n" + "\n".join(
                                     f"printed  {p}\ncomputed {c}" for p, c in zip(printed, computed) if p != c))


def test_the_run_count_and_no_nan(study):
    rows, _ = study
    text = _flat(DOC)
    m = re.search(r"`make imperfections`, (\d+) runs", text)
    n = re.search(r"No run under \(a\)–\(f\) produces a NaN or diverges \((\d+) of (\d+);", text)
    assert m and n, "docs/results/imperfections.md: the run count or the NaN sentence is gone"
    assert int(m.group(1)) == int(n.group(2)) == len(rows)
    assert int(n.group(1)) == sum(not r["finite"] for r in rows) == 0


def _share(by, controller, scenario, comp="delay50_comp"):
    ideal, delay, comp = (by[(c, controller, scenario)]["iae"] for c in ("ideal", "delay50", comp))
    return (delay - comp) / (delay - ideal)


def test_latency_compensation_recovers_what_the_doc_says(study):
    _, by = study
    text = _flat(DOC)
    m = re.search(r"Compensation recovers (\d+)–(\d+) % of what a 50 ms delay costs, every back-stepping and "
                  r"computed-torque controller, every scenario \((\d+) % on the paper's four, where the nominal "
                  r"model is the plant; (\d+)–(\d+) % on circular_mismatch, where it is not; pure pursuit "
                  r"(\d+) % there\)", text)
    assert m, "docs/results/imperfections.md: the sentence on what compensation recovers is gone"
    lo, hi, paper, mis_lo, mis_hi, pp = (float(g) / 100 for g in m.groups())
    core = BACKSTEPPING + COMPUTED_TORQUE
    every = [_share(by, c, s) for c in core for s in imperfections.SCENARIOS]
    assert lo - 0.005 <= min(every) and max(every) <= hi + 0.005, (min(every), max(every))
    assert all(round(_share(by, c, s), 2) == paper for c in core for s in PAPER)
    mismatch = [_share(by, c, "circular_mismatch") for c in core]
    assert (round(min(mismatch), 2), round(max(mismatch), 2)) == (mis_lo, mis_hi), mismatch
    assert round(_share(by, "pure-pursuit", "circular_mismatch"), 2) == pp


def test_the_predictors_recover_what_the_real_loop_guide_says(study):
    _, by = study
    text = _flat(GUIDE)
    m = re.search(r"`predictor: commands` is the simpler exact-arc prediction from the commanded velocities "
                  r"\(it recovers (\d+–\d+) % of a 50 ms delay's cost for the back-stepping controllers; the "
                  r"model predictor ≥ (\d+) % for them and the computed-torque ones\)", text)
    assert m, "docs/guide/real-loop.md: the sentence on the two predictors is gone"
    lo, hi = _range(m.group(1))
    commands = []
    for c in BACKSTEPPING:
        for s in imperfections.SCENARIOS:
            comp = backstep.simulate(ROOT / "config" / "scenarios" / f"{s}.yaml", c, {
                "sensors.delay": 0.05, "controller.latency_compensation.delay": 0.05,
                "controller.latency_compensation.predictor": "commands"}).metrics["position_iae_m_s"]
            ideal, delay = (by[(k, c, s)]["iae"] for k in ("ideal", "delay50"))
            commands.append((delay - comp) / (delay - ideal))
    assert (round(100 * min(commands)), round(100 * max(commands))) == (lo, hi), commands
    model = [_share(by, c, s) for c in BACKSTEPPING + COMPUTED_TORQUE for s in imperfections.SCENARIOS]
    assert min(model) >= float(m.group(2)) / 100, min(model)


def _settled(by, cond, controller, scenario, gain):
    return by[(cond, controller, scenario)][gain][2]


def test_the_gains_under_noise_settle_where_the_doc_says(study):
    _, by = study
    text = _flat(DOC)
    m = re.search(r"every adapted gain settles within ([\d.]+) % of where it settles without noise, both adaptive "
                  r"controllers, all five scenarios .*? without them adaptive-nn's K_y moves by up to (\d+) %", text)
    assert m, "docs/results/imperfections.md: the sentence on the gains under noise is gone"
    robust = max(abs(_settled(by, "noise_robust", c, s, g) / _settled(by, "ideal", c, s, g) - 1)
                 for c in ("adaptive-exact", "adaptive-nn") for s in imperfections.SCENARIOS for g in ("k_y", "k_theta"))
    assert robust <= float(m.group(1)) / 100 and f"{100 * robust:.1f}" == m.group(1), robust
    nn = max(abs(_settled(by, "noise", "adaptive-nn", s, "k_y") / _settled(by, "ideal", "adaptive-nn", s, "k_y") - 1)
             for s in imperfections.SCENARIOS)
    assert f"{100 * nn:.0f}" == m.group(2), nn
    g = re.search(r"K_y on the circle: (\d+) instead of (\d+) for adaptive-exact, (\d+) instead of (\d+) for "
                  r"adaptive-nn", _flat(GUIDE))
    assert g, "docs/guide/real-loop.md: the sentence on K_y under noise is gone"
    assert [f"{_settled(by, cond, c, 'circular', 'k_y'):.0f}" for c in ("adaptive-exact", "adaptive-nn")
            for cond in ("noise", "ideal")] == list(g.groups())


def test_dropout_runs_track_as_the_ideal_ones(study):
    rows, by = study
    m = re.search(r"dropout runs track as the ideal ones to (\d+) %", _flat(DOC))
    assert m, "docs/results/imperfections.md: the dropout sentence is gone"
    worst = max(abs(by[("dropout", r["controller"], r["scenario"])]["iae"] / r["iae"] - 1)
                for r in rows if r["condition"] == "ideal")
    assert worst <= float(m.group(1)) / 100, worst
