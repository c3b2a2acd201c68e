"""backstep.sensitivity: the G an adaptive tuner used against the plant's, period by period."""

from __future__ import annotations

import numpy as np
import pytest

import backstep
from backstep import sensitivity


@pytest.fixture(scope="module")
def circle(repo):
    return str(repo / "config" / "benchmark" / "circle_r0_5_ccw.yaml")


def test_trace_shapes_warm_up_and_the_kinematic_g(circle):
    tr = sensitivity.trace(circle, "adaptive-nn", {"duration": 3})
    n = len(tr["t"])
    assert n == 299 and tr["learned"].shape == (n, 3, 2) and tr["closed_loop"].shape == (n, 3, 2)
    assert tr["faults"] == 0
    np.testing.assert_allclose(tr["t"][:3], [0.0, 0.01, 0.02])
    # The direct model is identified before the run (no warm-up): a finite G from the first period.
    assert np.all(np.isfinite(tr["learned"])) and np.all(np.linalg.norm(tr["learned"], axis=(1, 2)) > 0)
    np.testing.assert_allclose(tr["kinematic"], backstep.kinematic_sensitivity(0.01))
    # The plant responds forward to v_c and turns with w_c: positive diagonal, below the kinematic T.
    assert np.all(tr["closed_loop"][:, 0, 0] > 0) and np.all(tr["closed_loop"][:, 2, 1] > 0)
    assert np.all(tr["closed_loop"][:, 0, 0] < 0.01) and np.all(tr["closed_loop"][:, 2, 1] < 0.01)


def test_adaptive_exact_uses_the_arc_of_the_last_command(circle):
    tr = sensitivity.trace(circle, "adaptive-exact", {"duration": 2})
    # The exact source's G is the arc's: T on the diagonal to first order.
    assert np.allclose(tr["learned"][5:, 0, 0], 0.01, rtol=0.05)
    assert np.allclose(tr["learned"][5:, 2, 1], 0.01, rtol=1e-9)


def test_the_normalised_g_has_the_kinematic_size(circle):
    tr = sensitivity.trace(circle, "adaptive-nn", {"duration": 3})
    G = sensitivity.used(tr, normalised=True)
    np.testing.assert_allclose(np.linalg.norm(G, axis=(1, 2)), np.sqrt(2) * 0.01, rtol=1e-12)
    assert np.allclose(sensitivity.cosine(G, tr["learned"]), 1.0)


def test_only_the_ideal_loop_and_the_adaptive_controllers(circle):
    with pytest.raises(ValueError, match="sensors: expected the ideal loop"):
        sensitivity.trace(circle, "adaptive-nn", {"duration": 1, "sensors.delay": 0.02})
    with pytest.raises(ValueError, match="controller 'fixed': expected adaptive-nn or adaptive-exact"):
        sensitivity.trace(circle, "fixed", {"duration": 1})


def test_the_study_writes_its_figure_and_medians(repo, tmp_path):
    from backstep.generalisation import sensitivity_lines, sensitivity_study

    res = sensitivity_study(str(repo / "config" / "benchmark"), str(tmp_path), ["duration=6"])
    assert (tmp_path / "sensitivity.png").stat().st_size > 10_000
    s = res["summary"]
    assert set(s) == {"adaptive-nn, paper's step (before)", "adaptive-nn, normalised step (after)",
                      "adaptive-exact, kinematic G"}
    # The kinematic G points where the plant's does (its size is the wheel loop's lag apart).
    assert s["adaptive-exact, kinematic G"]["cosine"] > 0.9
    text = "\n".join(sensitivity_lines(res))
    assert "![learnt against true sensitivity](sensitivity.png)" in text and "| adaptive-exact, kinematic G |" in text
