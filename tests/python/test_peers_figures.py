"""docs/results/comparison.md's peers section, recomputed (issue 33): the four tables of "Against the peers"
(position IAE, steady-state RMS, the integral of the squared angular acceleration, max |torque|) for every
controller of the C++ core on the five scenarios and both gain sets of config/paper.yaml, to the printed 4
digits; and "What the numbers say", whose figures are read from those tables (the NMPC's column is the
one column not rerun here: its planner solves IPOPT in Python every period, minutes for the ten cells)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import backstep
from backstep.compare import load_comparison

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "results" / "comparison.md"
COLUMNS = ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque", "pure-pursuit", "nmpc")
TABLES = {"Position IAE [m s]:": "position_iae_m_s",
          "Steady-state position RMS (last 20 % of the run) [m]:": "position_steady_state_rms_m",
          "∫ω̇² dt [rad²/s³]:": "angular_acceleration_integral_rad2_s3",
          "Max \\|τ\\| [N m]:": "torque_max_n_m"}
BACKSTEPPING = ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque")


def _peers_section() -> str:
    text = DOC.read_text(encoding="utf-8")
    return text[text.index("## Against the peers"):]


def _table(caption: str) -> dict:
    """{(scenario, gain set): {controller: printed value}}"""
    section = _peers_section()
    lines = section[section.index(caption):].splitlines()[1:]
    lines = [line for line in lines if line.strip()]
    header = [c.strip().strip("`") for c in lines[0].strip("|").split("|")]
    assert header[2:] == ["fixed", "adapt.-exact", "adaptive-nn", "ct", "nn-ct", "pure-pursuit", "nmpc"], header
    out = {}
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        out[(cells[0].replace(" (extra)", ""), cells[1])] = dict(zip(COLUMNS, cells[2:]))
    return out


@pytest.fixture(scope="module")
def metrics():
    cfg = load_comparison(str(ROOT / "config" / "paper.yaml"), [])
    out = {}
    for sc in cfg.scenarios:
        for gain_set, overrides in cfg.gain_sets.items():
            for c in COLUMNS[:-1]:
                r = backstep.simulate(sc.path, c, cfg.overrides + overrides)
                out[(Path(sc.path).stem, gain_set, c)] = r.metrics
    return out


@pytest.mark.parametrize("caption", list(TABLES))
def test_the_peers_tables_are_the_core_controllers_runs(metrics, caption):
    printed = _table(caption)
    assert len(printed) == 10, caption
    wrong = []
    for (scenario, gain_set), row in printed.items():
        for c in COLUMNS[:-1]:
            value = metrics[(scenario, gain_set, c)][TABLES[caption]]
            if f"{value:.4g}" != row[c]:
                wrong.append(f"{scenario} {gain_set} {c}: printed {row[c]}, computed {value:.4g}")
    assert not wrong, f"docs/results/comparison.md, {caption}\n" + "\n".join(wrong)


def _num(s: str) -> float:
    return float(s.replace("−", "-"))


def test_what_the_numbers_say_is_what_the_tables_say():
    iae, smooth, torque = (_table(c) for c in ("Position IAE [m s]:", "∫ω̇² dt [rad²/s³]:", "Max \\|τ\\| [N m]:"))
    steady = _table("Steady-state position RMS (last 20 % of the run) [m]:")
    text = " ".join(_peers_section().split())
    paper4 = ("linear", "sinusoidal", "rectangular", "circular")

    def v(table, scenario, gains, c):
        return float(table[(scenario, gains)][c])

    # The NMPC: the lowest IAE in every cell but one, 3-51 % below fixed with the paper's gains.
    m = re.search(r"The NMPC has the lowest position IAE in every cell but one\*\*: (\d+)–(\d+) % below fixed "
                  r"back-stepping with the paper's gains \(linear ([\d.]+) vs ([\d.]+), sinusoid ([\d.]+) vs ([\d.]+), "
                  r"rectangle ([\d.]+) vs ([\d.]+), circle ([\d.]+) vs ([\d.]+)\)", text)
    assert m, "the NMPC's claim is gone"
    cuts = [100 * (1 - v(iae, s, "paper", "nmpc") / v(iae, s, "paper", "fixed")) for s in paper4]
    assert (round(min(cuts)), round(max(cuts))) == (int(m.group(1)), int(m.group(2))), cuts
    for i, s in enumerate(paper4):
        assert float(m.group(3 + 2 * i)) == pytest.approx(v(iae, s, "paper", "nmpc"), abs=6e-4)
        assert float(m.group(4 + 2 * i)) == pytest.approx(v(iae, s, "paper", "fixed"), abs=6e-4)
    beaten = [(s, g, c) for (s, g), row in iae.items() for c in COLUMNS[:-1] if float(row[c]) < float(row["nmpc"])]
    assert {s for s, _, _ in beaten} == {"sinusoidal"} and {g for _, g, _ in beaten} == {"paper"}
    assert {c for _, _, c in beaten} == {"computed-torque", "nn-computed-torque"}, beaten
    assert f"{v(steady, 'rectangular', 'paper', 'nmpc'):.3f} m vs {v(steady, 'rectangular', 'paper', 'fixed'):.3f}" \
        in text
    # Pure pursuit: 1-185 % above fixed with the paper's gains; smoother; its peak torque; beats detuned fixed.
    m = re.search(r"position IAE (\d+)–(\d+) % higher than fixed back-stepping with the paper's gains", text)
    assert m
    worse = [100 * (v(iae, s, "paper", "pure-pursuit") / v(iae, s, "paper", "fixed") - 1) for s in paper4]
    assert (round(min(worse)), round(max(worse))) == (int(m.group(1)), int(m.group(2))), worse
    m = re.search(r"It is smoother \(∫ω̇² (\d+)–(\d+) % lower except linear, \+(\d+) %\), its peak torque is "
                  r"([\d.]+)–([\d.]+) N m \(back-stepping ([\d.]+)–(\d+)\)", text)
    assert m
    # (over the five scenarios: circular_mismatch's 51 % is the largest)
    lower = [100 * (1 - v(smooth, s, "paper", "pure-pursuit") / v(smooth, s, "paper", "fixed"))
             for s in paper4[1:] + ("circular_mismatch",)]
    assert (round(min(lower)), round(max(lower))) == (int(m.group(1)), int(m.group(2))), lower
    assert round(100 * (v(smooth, "linear", "paper", "pure-pursuit") / v(smooth, "linear", "paper", "fixed") - 1)) \
        == int(m.group(3))
    peaks = [float(row["pure-pursuit"]) for row in torque.values()]
    assert (f"{min(peaks):.1f}", f"{max(peaks):.1f}") == (m.group(4), m.group(5)), peaks
    bs = [float(row[c]) for row in torque.values() for c in BACKSTEPPING]
    assert (f"{min(bs):.1f}", f"{max(bs):.0f}") == (m.group(6), m.group(7)), (min(bs), max(bs))
    m = re.search(r"Against back-stepping with bad gains \(`detuned`\) it wins: (\d+)–(\d+) % below fixed", text)
    assert m
    wins = [100 * (1 - v(iae, s, "detuned", "pure-pursuit") / v(iae, s, "detuned", "fixed")) for s in paper4]
    assert (round(min(wins)), round(max(wins))) == (int(m.group(1)), int(m.group(2))), wins
    # Adaptation from the detuned gains against pure pursuit and the NMPC.
    m = re.search(r"recover to within (\d+) % of pure pursuit on the line and below it on the other three paper "
                  r"scenarios", text)
    assert m
    for c in ("adaptive-exact", "adaptive-nn"):
        assert v(iae, "linear", "detuned", c) <= v(iae, "linear", "detuned", "pure-pursuit") * (1 + int(m.group(1)) / 100)
        assert all(v(iae, s, "detuned", c) < v(iae, s, "detuned", "pure-pursuit") for s in paper4[1:]), c
    m = re.search(r"from detuned gains the NMPC's IAE is (\d+)–(\d+) % below the adaptive controllers'", text)
    assert m
    gap = [100 * (1 - v(iae, s, "detuned", "nmpc") / v(iae, s, "detuned", c))
           for s in paper4 for c in ("adaptive-exact", "adaptive-nn")]
    assert (round(min(gap)), round(max(gap))) == (int(m.group(1)), int(m.group(2))), gap
    m = re.search(r"On the mismatched plant, too, the NMPC's ([\d.]+) is below adaptive-nn's ([\d.]+) and "
                  r"nn-computed-torque's (\d+\.\d+)", text)
    assert m
    assert [float(g) for g in m.groups()] == [v(iae, "circular_mismatch", "paper", c)
                                             for c in ("nmpc", "adaptive-nn", "nn-computed-torque")]
