"""The posture law's claims of docs/guide/motions.md ("Stopping at a pose", issue 33), through the core's
KanayamaController (the C++ law, bound by backstep._core), each bound read from the guide's sentence:
the goal band (3 mm, 0.005 rad) within which the command is zero until the error leaves twice the band;
the direction with the smaller V chosen when the rest begins; flipped once, and only once, when an
overshoot leaves the goal behind at |alpha| > 2 pi / 3, after which the robot backs up."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import backstep
from backstep import _core

ROOT = Path(__file__).resolve().parents[2]
GAINS = _core.PostureGains()


def _claims():
    text = " ".join((ROOT / "docs" / "guide" / "motions.md").read_text(encoding="utf-8").split())
    m = re.search(r"k_ρ ([\d.]+), k_α ([\d.]+), h ([\d.]+), and a goal band \(([\d.]+) mm, ([\d.]+) rad\) within which "
                  r"the command is zero until the error leaves twice the band.*?the direction \(forwards or backed "
                  r"in\) with the smaller V is chosen at the switch, and flipped once if an overshoot leaves the goal "
                  r"well behind \(\|α\| > 2π/3", text)
    assert m, "docs/guide/motions.md: the posture law's sentence is gone"
    return [float(g) for g in m.groups()]


def test_the_documented_gains_and_band_are_the_defaults():
    k_rho, k_alpha, h, band_mm, band_rad = _claims()
    assert (GAINS.k_rho, GAINS.k_alpha, GAINS.k_psi) == (k_rho, k_alpha, h)
    assert (GAINS.position_tolerance, GAINS.heading_tolerance) == (band_mm / 1000, band_rad)


def _step(c, e):
    """One period at rest with the tracking error e (the robot at the origin, the goal at e)."""
    out = c.step(_core.ReferenceSample(pose=list(e), at_rest=True), [0.0, 0.0, 0.0], _core.KanayamaGains(), 0.01)
    assert int(out.status) & int(backstep.Status.posture)
    return np.asarray(out.unlimited).ravel()


def _law(e, d):
    return np.asarray(_core.posture_law(list(e), d, GAINS)).ravel()


def _v(e, d):
    rho = math.hypot(e[0], e[1])
    alpha = math.atan2(d * e[1], d * e[0]) if rho > 0 else 0.0
    psi = math.atan2(math.sin(alpha - e[2]), math.cos(alpha - e[2]))
    return 0.5 * (rho * rho + alpha * alpha + GAINS.k_psi * psi * psi)


@pytest.mark.parametrize("axis", [0, 2])  # the position leaves the band, the heading leaves it
def test_the_goal_band_holds_a_zero_command_until_twice_the_band(axis):
    band = GAINS.position_tolerance if axis == 0 else GAINS.heading_tolerance

    def e(fraction):
        out = [0.0, 0.0, 0.0]
        out[axis] = fraction * band
        return out

    c = _core.KanayamaController()
    assert np.linalg.norm(_step(c, e(1.5))) > 0  # not arrived yet: the law acts
    assert np.linalg.norm(_step(c, e(0.9))) == 0  # within the band: arrived, zero
    assert np.linalg.norm(_step(c, e(1.9))) == 0  # back out to 1.9 x: still zero (no chattering)
    assert np.linalg.norm(_step(c, e(2.1))) > 0  # beyond twice the band: acts again
    assert np.linalg.norm(_step(c, e(1.5))) > 0  # and keeps acting until the band is reached


def test_the_direction_with_the_smaller_lyapunov_function_is_chosen_when_the_rest_begins():
    rng = np.random.default_rng(33)
    chosen = {1: 0, -1: 0}
    for _ in range(2000):
        e = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3)]
        vf, vb = _v(e, 1), _v(e, -1)
        if abs(vf - vb) < 1e-3:
            continue  # a tie: either is right
        d = -1 if vb < vf else 1
        u = _step(_core.KanayamaController(), e)
        assert np.allclose(u, _law(e, d), rtol=0, atol=1e-12), (e, d, u)
        assert not np.allclose(u, _law(e, -d), rtol=0, atol=1e-9), e
        chosen[d] += 1
    assert min(chosen.values()) > 500, chosen


def test_one_flip_when_the_goal_lies_beyond_two_thirds_of_pi_behind():
    third, rho = 2 * math.pi / 3, 0.01

    def behind(a):
        return [rho * math.cos(a), rho * math.sin(a), 0.0]

    c = _core.KanayamaController()
    assert np.allclose(_step(c, [0.5, 0.0, 0.0]), _law([0.5, 0.0, 0.0], 1))  # the goal ahead: forwards
    for a in (third - 0.02, -(third - 0.02)):  # just inside 2 pi / 3: no flip, the robot turns
        for _ in range(5):
            assert np.allclose(_step(c, behind(a)), _law(behind(a), 1), rtol=0, atol=1e-12), a
    u = _step(c, behind(third + 0.02))  # just beyond: flipped, backing up
    assert np.allclose(u, _law(behind(third + 0.02), -1), rtol=0, atol=1e-12) and u[0] < 0
    for _ in range(50):  # the same error again: never flips back
        assert np.allclose(_step(c, behind(third + 0.02)), _law(behind(third + 0.02), -1), rtol=0, atol=1e-12)
    for a in np.arange(math.pi - (third - 0.02), math.pi + (third - 0.02), 0.05):  # anywhere within its own 2 pi / 3
        assert np.allclose(_step(c, behind(a)), _law(behind(a), -1), rtol=0, atol=1e-12), a
