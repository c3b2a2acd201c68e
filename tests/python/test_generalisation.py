"""The benchmark set beyond the paper's four paths (config/benchmark/) and the
generalisation study over it (python -m backstep generalisation)."""

from __future__ import annotations

import filecmp
import subprocess
import sys

from backstep import generalisation


def test_benchmark_files_are_what_the_generator_writes(repo, tmp_path):
    subprocess.run([sys.executable, str(repo / "tools" / "make-benchmark-paths.py"), str(tmp_path)], check=True)
    written = sorted(p.name for p in tmp_path.iterdir())
    committed = sorted(p.name for p in (repo / "config" / "benchmark").iterdir())
    assert written == committed
    for name in written:
        assert filecmp.cmp(tmp_path / name, repo / "config" / "benchmark" / name, shallow=False), name


def test_every_family_has_a_design_or_held_out_set(repo):
    scenarios = generalisation.benchmark_scenarios(str(repo / "config"))
    families = {s["family"]: s["held_out"] for s in scenarios if s["family"] != "paper"}
    assert set(families) == {"figure-eight", "circle", "s-curve", "stop", "random"}
    assert any(families.values()) and not all(families.values())


def test_paper_gains_stay_within_five_percent_of_fixed_everywhere(repo, tmp_path):
    rows = generalisation.run_study(str(repo / "config"))
    assert all(r["finite"] and r["faults"] == 0 for r in rows)
    cuts = generalisation.cuts(rows)
    for (scenario, gains, controller), cut in cuts.items():
        if gains == "paper":
            assert cut >= -0.05, (scenario, controller, cut)
        else:
            # From detuned gains adaptation never makes tracking worse than no adaptation by more than 5 %.
            assert cut >= -0.05, (scenario, controller, cut)
    path = generalisation.write_report(rows, str(tmp_path))
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert path == str(tmp_path / "report.md")
    for label in ("design set", "held-out set", "whole benchmark set", "the paper's four"):
        assert label in text
