"""Figures of engine runs: the engine beside the plant, and what only the engine has."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..figures import DPI, STYLE

__all__ = ["overlay_figure", "engine_figure", "convergence_figure", "DPI"]


def _figure(rows: int, cols: int = 1, size=(8.0, 6.0)):
    import matplotlib

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=size, layout="constrained")
        axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def overlay_figure(engine: Any, plant: Any, title: Optional[str] = None) -> Figure:
    """The x-y path and the position error of one run on MuJoCo and on the planar plant."""
    fig, ax = _figure(1, 2, size=(11.0, 4.8))
    a, b = ax[0]
    le, lp = engine.log, plant.log
    a.plot(lp["x_r"], lp["y_r"], color="black", linestyle="--", linewidth=1.2, label="reference")
    a.plot(lp["x"], lp["y"], color="#1f77b4", label="planar plant")
    a.plot(le["x"], le["y"], color="#d62728", linestyle="-.", label="MuJoCo")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(loc="best")
    for log, colour, style, name in ((lp, "#1f77b4", "-", "planar plant"), (le, "#d62728", "-.", "MuJoCo")):
        b.plot(log["t"], np.hypot(log["e_x"], log["e_y"]), color=colour, linestyle=style, label=name)
    b.set_yscale("log")
    b.set_xlabel("t [s]")
    b.set_ylabel("position error [m]")
    b.legend(loc="best")
    fig.suptitle(title or f"{engine.scenario}, {engine.controller}: MuJoCo and the planar plant")
    return fig


def engine_figure(result: Any, title: Optional[str] = None) -> Figure:
    """Slip per wheel, pitch and roll, normal forces of an engine run."""
    fig, ax = _figure(3, 1, size=(8.0, 7.5))
    log, t = result.log, result.log["t"]
    ax[0, 0].plot(t, log["slip_r"], label="right")
    ax[0, 0].plot(t, log["slip_l"], label="left", linestyle="--")
    ax[0, 0].set_ylabel("slip [m/s]")
    ax[0, 0].legend(loc="best")
    ax[1, 0].plot(t, np.degrees(log["pitch"]), label="pitch (+ nose down)")
    ax[1, 0].plot(t, np.degrees(log["roll"]), label="roll (+ left up)", linestyle="--")
    ax[1, 0].set_ylabel("angle [deg]")
    ax[1, 0].legend(loc="best")
    for col, name, style in (("normal_r", "right wheel", "-"), ("normal_l", "left wheel", "--"),
                             ("normal_other", "caster and chassis", ":")):
        ax[2, 0].plot(t, log[col], label=name, linestyle=style)
    ax[2, 0].set_ylabel("normal force [N]")
    ax[2, 0].set_xlabel("t [s]")
    ax[2, 0].legend(loc="best")
    fig.suptitle(title or f"{result.scenario}, {result.controller}: contacts in MuJoCo")
    return fig


def convergence_figure(timesteps: Sequence[float], v_errors: Sequence[float], w_errors: Sequence[float]) -> Figure:
    """Open-loop relative difference of v and omega, engine against plant, by engine timestep."""
    fig, ax = _figure(1, 1, size=(6.5, 4.5))
    a = ax[0, 0]
    a.loglog(timesteps, v_errors, "o-", label="v")
    a.loglog(timesteps, w_errors, "s--", label="ω")
    a.axhline(1e-3, color="grey", linewidth=1, linestyle=":", label="1e-3")
    a.set_xlabel("engine timestep [s]")
    a.set_ylabel("max |engine − plant| / max |plant|")
    a.legend(loc="best")
    fig.suptitle("Open loop: MuJoCo against the planar plant")
    return fig
