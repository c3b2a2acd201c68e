"""The sensitivity the adaptive tuner uses against the plant's own.

The tuner descends the cost along G = T_e dDq/d[v_c, w_c], the pose
increment's response over one period to the command. adaptive-exact takes
the kinematic model's G (the robot moves at the command at once); adaptive-nn
the direct model's Jacobian. ``backstep._core.sensitivity_trace`` records, period
by period, the G a run's tuner used and the plant's true one at the same
state and command, G_cl (central differences of one period through the wheel
loop and the dynamics; closed_loop_sensitivity.hpp).

"Before" is the G as the paper's step uses it; "after" is the G the
normalised step (``controller.adaptive.normalisation: cost``) uses, scaled to
the kinematic G's size sqrt(2) T, so only its direction counts: what the
figure's last panel measures, the cosine between the used G and G_cl.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Optional, Sequence

import numpy as np

from . import _core
from ._yaml import override_strings
from .simulate import scenario_config

__all__ = ["cosine", "sensitivity_figure", "study", "summarise", "trace", "used"]


def trace(scenario: Any, controller: str = "adaptive-nn", overrides: Any = None, h: float = 1e-3) -> Dict[str, Any]:
    """``_core.sensitivity_trace`` of a scenario (path, dict or ScenarioConfig) with overrides.

    The period T is added to the dict (``T``). ValueError for a loop that is not ideal."""
    cfg = scenario_config(scenario, overrides)
    out = dict(_core.sensitivity_trace(cfg, controller, h))
    out["T"] = float(cfg.control_period)
    return out


def used(tr: Mapping[str, Any], normalised: bool) -> np.ndarray:
    """The G the tuner's step used: as learnt, or scaled to the kinematic size (normalised step)."""
    G = np.asarray(tr["learned"])
    if not normalised:
        return G
    reference = np.sqrt(2.0) * tr["T"]
    size = np.maximum(np.linalg.norm(G, axis=(1, 2)), 0.01 * reference)  # gain_tuner.hpp's floor
    return G * (reference / size)[:, None, None]


def cosine(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Per period, the cosine between two (n, 3, 2) stacks of G (Frobenius); NaN where either is zero."""
    num = np.sum(A * B, axis=(1, 2))
    den = np.linalg.norm(A, axis=(1, 2)) * np.linalg.norm(B, axis=(1, 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def summarise(tr: Mapping[str, Any], normalised: bool, skip: float = 2.0) -> Dict[str, float]:
    """Medians after ``skip`` s (and outside the warm-up, where G is zero): the used G's
    dDx/dv_c and dDtheta/dw_c over the plant's, and the cosine to the plant's G."""
    t = np.asarray(tr["t"])
    G, Gc = used(tr, normalised), np.asarray(tr["closed_loop"])
    keep = (t >= skip) & (np.linalg.norm(np.asarray(tr["learned"]), axis=(1, 2)) > 0)
    if not keep.any():
        return {"ratio_x_v": float("nan"), "ratio_theta_omega": float("nan"), "cosine": float("nan")}
    return {"ratio_x_v": float(np.median(G[keep, 0, 0] / Gc[keep, 0, 0])),
            "ratio_theta_omega": float(np.median(G[keep, 2, 1] / Gc[keep, 2, 1])),
            "cosine": float(np.nanmedian(cosine(G[keep], Gc[keep])))}


def sensitivity_figure(traces: Mapping[str, Mapping[str, Any]], title: str, path: Optional[str] = None) -> Any:
    """dDx/dv_c, dDtheta/dw_c and the cosine to G_cl over time for each labelled trace
    ({label: (trace, normalised)} as {label: {"trace": ..., "normalised": bool}}), the plant's G_cl
    (of the first trace) and the kinematic G for reference. Saved to ``path`` when given."""
    from matplotlib.figure import Figure

    from .figures import DPI

    fig = Figure(figsize=(8.0, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    first = next(iter(traces.values()))["trace"]
    t, Gc, T = np.asarray(first["t"]), np.asarray(first["closed_loop"]), first["T"]
    K = np.asarray(first["kinematic"])
    for ax, (i, j, name) in zip(axes[:2], ((0, 0, "∂Δx/∂v_c [s]"), (2, 1, "∂Δθ/∂ω_c [s]"))):
        ax.plot(t, Gc[:, i, j], color="black", lw=2.0, label="plant, through the wheel loop (G_cl)")
        ax.axhline(K[i, j], color="grey", ls="--", lw=1.2, label=f"kinematic model ({K[i, j]:.3g} s)")
        for label, entry in traces.items():
            G = used(entry["trace"], entry["normalised"])
            ax.plot(np.asarray(entry["trace"]["t"]), G[:, i, j], lw=1.2, label=label)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    lowest = 1.0
    for label, entry in traces.items():
        tr = entry["trace"]
        c = cosine(used(tr, entry["normalised"]), np.asarray(tr["closed_loop"]))
        axes[2].plot(np.asarray(tr["t"]), c, lw=1.0, label=label)
        lowest = min(lowest, float(np.nanmin(c)) if np.isfinite(c).any() else 1.0)
    c = cosine(np.broadcast_to(K, Gc.shape), Gc)
    axes[2].plot(t, c, color="grey", ls="--", lw=1.2, label="kinematic model")
    lowest = min(lowest, float(np.nanmin(c)) if np.isfinite(c).any() else 1.0)
    axes[2].set_ylabel("cos ∠(G, G_cl)")
    axes[2].set_ylim(max(-1.05, min(0.9, lowest - 0.02)), 1.005)
    axes[2].set_xlabel("t [s]")
    axes[2].grid(True, alpha=0.3)
    axes[2].legend(fontsize=7, loc="lower right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if path:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        fig.savefig(path, dpi=DPI)
    return fig


def study(scenario: Any, gain_overrides: Mapping[str, Any], normalised_overrides: Mapping[str, Any],
          base_overrides: Sequence[str] = ()) -> Dict[str, Any]:
    """adaptive-nn before (the paper's step) and after (the normalised step) and adaptive-exact on one
    scenario: the traces and their summaries."""
    def run(controller: str, extra: Mapping[str, Any]) -> Dict[str, Any]:
        ov = list(base_overrides) + override_strings({**gain_overrides, **extra})
        return trace(scenario, controller, ov)

    runs = {"adaptive-nn, paper's step (before)": {"trace": run("adaptive-nn", {}), "normalised": False},
            "adaptive-nn, normalised step (after)": {"trace": run("adaptive-nn", normalised_overrides),
                                                      "normalised": True}}
    return {"runs": runs, "summary": {k: summarise(v["trace"], v["normalised"]) for k, v in runs.items()}}
