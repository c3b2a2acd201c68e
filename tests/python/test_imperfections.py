"""The imperfections study (python -m backstep imperfections) on a subset: it runs,
its report holds what it says, and the claims of issue 12 it reports hold."""

from __future__ import annotations

import json

from backstep import imperfections


def test_study_reports_each_condition_and_the_claims_hold(repo, tmp_path):
    rows = imperfections.run_study(str(repo / "config"), controllers=["fixed", "adaptive-exact"],
                                   scenarios=("circular", "circular_mismatch"))
    assert len(rows) == 2 * 2 * len(imperfections.CONDITIONS)
    path = imperfections.write_report(rows, str(tmp_path))
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert path == str(tmp_path / "report.md")
    for _, desc, _ in imperfections.CONDITIONS:
        assert desc in text
    assert json.loads((tmp_path / "summary.json").read_text(encoding="utf-8")) == rows
    by = {(r["condition"], r["controller"], r["scenario"]): r for r in rows}
    for controller in ("fixed", "adaptive-exact"):
        for scenario in ("circular", "circular_mismatch"):
            # No imperfection makes a NaN or a fault the controller cannot ride through.
            assert all(by[(c, controller, scenario)]["finite"] for c, _, _ in imperfections.CONDITIONS)
            # Compensation recovers at least half of what a 50 ms delay costs.
            ideal, late, comp = (by[(c, controller, scenario)]["iae"] for c in ("ideal", "delay50", "delay50_comp"))
            assert late > ideal
            assert late - comp >= 0.5 * (late - ideal)
    # With the noise-robust settings the adapted gains settle within 10 % of the noiseless ones.
    for scenario in ("circular", "circular_mismatch"):
        quiet, noisy = by[("ideal", "adaptive-exact", scenario)], by[("noise_robust", "adaptive-exact", scenario)]
        for gain in ("k_y", "k_theta"):
            assert abs(noisy[gain][2] - quiet[gain][2]) <= 0.1 * quiet[gain][2]
