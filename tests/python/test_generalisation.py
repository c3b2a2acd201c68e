"""The benchmark set beyond the paper's four paths (config/benchmark/) and the
generalisation study over it (python -m backstep generalisation): the claims
of issue 17 for the normalised step, and that today's defaults keep the paper's."""

from __future__ import annotations

import filecmp
import subprocess
import sys

import numpy as np
import pytest

from backstep import generalisation, simulate


def test_benchmark_files_are_what_the_generator_writes(repo, tmp_path):
    subprocess.run([sys.executable, str(repo / "tools" / "make-benchmark-paths.py"), str(tmp_path)], check=True)
    written = sorted(p.name for p in tmp_path.iterdir())
    committed = sorted(p.name for p in (repo / "config" / "benchmark").iterdir())
    assert written == committed
    for name in written:
        assert filecmp.cmp(tmp_path / name, repo / "config" / "benchmark" / name, shallow=False), name


def test_every_family_is_in_the_design_or_the_held_out_set(repo):
    scenarios = generalisation.benchmark_scenarios(str(repo / "config"))
    families = {s["family"]: s["held_out"] for s in scenarios if s["family"] != "paper"}
    assert set(families) == {"figure-eight", "circle", "s-curve", "stop", "random"}
    assert any(families.values()) and not all(families.values())


@pytest.fixture(scope="module")
def study(repo):
    return generalisation.run_study(str(repo / "config"))


def _mean_cut(cuts, scenarios, gains, variant, controller):
    return np.mean([cuts[(s, gains, variant, controller)] for s in scenarios])


def test_the_normalised_network_generalises_as_well_as_the_exact_jacobian(study):
    assert all(r["finite"] and r["faults"] == 0 for r in study)
    cuts = generalisation.cuts(study)
    bench = sorted({r["scenario"] for r in study if r["family"] != "paper"})
    nn = _mean_cut(cuts, bench, "detuned", "normalised", "adaptive-nn")
    exact = _mean_cut(cuts, bench, "detuned", "normalised", "adaptive-exact")
    assert nn >= 0.30
    assert nn >= exact - 0.03
    for family in {r["family"] for r in study if r["family"] != "paper"}:
        members = sorted({r["scenario"] for r in study if r["family"] == family})
        assert _mean_cut(cuts, members, "detuned", "normalised", "adaptive-nn") >= \
            _mean_cut(cuts, members, "detuned", "normalised", "adaptive-exact") - 0.05, family


@pytest.mark.parametrize("variant", ["default", "normalised"])
def test_the_paper_claims_hold_for_either_variant(study, variant):
    cuts = generalisation.cuts(study)
    paper = generalisation.PAPER_SCENARIOS
    for controller in ("adaptive-exact", "adaptive-nn"):
        # From detuned gains: at least 20 % on each of the paper's four, 30 % on average.
        assert all(cuts[(s, "detuned", variant, controller)] >= 0.20 for s in paper), controller
        assert _mean_cut(cuts, paper, "detuned", variant, controller) >= 0.30
        # From the paper's gains, on every path: within 5 % of fixed.
        for r in study:
            if r["controller"] == controller and r["variant"] == variant and r["gains"] == "paper":
                assert cuts[(r["scenario"], "paper", variant, controller)] >= -0.05, (r["scenario"], controller)


@pytest.mark.parametrize("scale", [0.1, 10.0])
def test_no_divergence_over_a_hundredfold_range_of_rates(repo, scale):
    rates = {k: v * scale for k, v in generalisation.NORMALISED.items() if "learning_rate" in k}
    for sc in generalisation.benchmark_scenarios(str(repo / "config")):
        if sc["family"] == "paper":
            continue  # every benchmark path starts 0.3 m off: the bound below is relative to that
        for controller in ("adaptive-exact", "adaptive-nn"):
            r = simulate(sc["path"], controller, {**generalisation.NORMALISED, **rates,
                                                  **generalisation.GAIN_SETS["detuned"]})
            log = r.log
            assert r.faults == 0 and np.isfinite(log["tau_r"]).all() and np.isfinite(log["tau_l"]).all()
            error = np.hypot(log["e_x"], log["e_y"])
            # Bounded: the error never grows past twice the start offset, and it ends below it.
            assert error.max() < 2 * error[0] + 0.05, (sc["name"], controller, scale)
            assert error[-1] < error[0], (sc["name"], controller, scale)


def test_the_report_names_every_set(study, tmp_path):
    path = generalisation.write_report(study, str(tmp_path))
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert path == str(tmp_path / "report.md")
    for label in ("design set", "held-out set", "whole benchmark set", "the paper's four", "(normalised)"):
        assert label in text
