"""The sweep report's figures: success against perturbation size, where from the start fails, the grid maps."""

from __future__ import annotations

import math
from typing import Dict

import numpy as np
from matplotlib.figure import Figure

from ..figures import DPI, STYLE, controller_color
from .analysis import Analysis, magnitude_curve, wrap_angle
from .spec import Category, SweepSpec

__all__ = ["success_vs_magnitude_figure", "start_pose_map_figure", "grid_success_figure", "DPI"]

_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
_DASHES = ["-", "--", ":", "-", "-.", "--", ":", "-"]  # curves that coincide stay visible


def _colors(spec: SweepSpec) -> Dict[str, str]:
    from .. import _core

    types = list(_core.controller_types())
    return {c.label: controller_color(c.type, types) if [x.type for x in spec.controllers].count(c.type) == 1
            else controller_color(c.label, [x.label for x in spec.controllers]) for c in spec.controllers}


def _grid(n: int, ncols: int) -> tuple:
    ncols = min(ncols, n)
    return int(math.ceil(n / ncols)), ncols


def success_vs_magnitude_figure(an: Analysis, spec: SweepSpec) -> Figure:
    """One panel per category: each controller's success rate against the category's magnitude."""
    import matplotlib

    cats = spec.categories
    rows, cols = _grid(len(cats), 3)
    colors = _colors(spec)
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(4.2 * cols, 3.2 * rows + 0.6), dpi=DPI, layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        col = an.col
        for ax, cat in zip(axes, cats):
            in_cat = (col["category"] == cat.name) & np.asarray([e is None for e in col["error"]], dtype=bool)
            for i, c in enumerate(an.controllers):
                m = in_cat & (col["controller"] == c)
                x, rate, _ = magnitude_curve(col["magnitude"][m], col["success"][m])
                if x.size:
                    ax.plot(x, 100 * rate, marker=_MARKERS[i % len(_MARKERS)], markersize=5 - 0.5 * (i % 3),
                            color=colors[c], linestyle=_DASHES[i % len(_DASHES)], label=c, linewidth=1.4, alpha=0.85)
            ax.set_title(cat.name)
            ax.set_xlabel(cat.label)
            ax.set_ylim(-5, 105)
            ax.set_ylabel("success [%]")
        for ax in axes[len(cats):]:
            ax.set_visible(False)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside upper center", ncols=min(len(labels), 5), frameon=False)
    return fig


def start_pose_map_figure(an: Analysis, spec: SweepSpec, category: Category) -> Figure:
    """Per controller, the start poses of one category relative to the reference's start point (in its
    frame: ahead / to the left), an arrow for the start heading; failures red, successes grey."""
    import matplotlib

    col = an.col
    in_cat = (col["category"] == category.name) & np.asarray([e is None for e in col["error"]], dtype=bool)
    rows, cols = _grid(len(an.controllers), 3 if len(an.controllers) > 4 else len(an.controllers))
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(4.2 * cols, 4.0 * rows + 0.5), dpi=DPI, layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True)).ravel()
        dx = col["start_x"] - col["ref_x"]
        dy = col["start_y"] - col["ref_y"]
        c_r, s_r = np.cos(col["ref_theta"]), np.sin(col["ref_theta"])
        ahead, left = c_r * dx + s_r * dy, -s_r * dx + c_r * dy
        heading = wrap_angle(col["start_theta"] - col["ref_theta"])
        extent = float(np.nanmax(np.hypot(ahead[in_cat], left[in_cat]))) if in_cat.any() else 1.0
        arrow = 0.06 * max(extent, 0.5)
        reach = np.asarray(col["reach_time_s"], dtype=np.float64)
        finite = reach[in_cat & col["success"] & np.isfinite(reach)]
        vmax = float(np.percentile(finite, 98)) if finite.size else 1.0
        image = None
        for ax, c in zip(axes, an.controllers):
            m = in_cat & (col["controller"] == c)
            ok, bad = m & col["success"], m & ~col["success"]
            if m.any():
                ax.quiver(ahead[m], left[m], arrow * np.cos(heading[m]), arrow * np.sin(heading[m]), color="#555555",
                          angles="xy", scale_units="xy", scale=1, width=0.003, zorder=1)
            if ok.any():  # successes coloured by how long they took to come within the reach threshold
                image = ax.scatter(ahead[ok], left[ok], s=14, c=reach[ok], cmap="viridis", vmin=0, vmax=vmax,
                                   zorder=2)
            if bad.any():
                ax.scatter(ahead[bad], left[bad], s=40, marker="X", color="#d62728", zorder=3, label="failed")
            ax.plot([0], [0], marker="*", markersize=12, color="black", zorder=3)
            ax.annotate("", xy=(0.35 * max(extent, 0.5), 0), xytext=(0, 0),
                        arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5}, zorder=3)
            ax.set_title(f"{c}: {int(bad.sum())} of {int(m.sum())} fail")
            ax.set_aspect("equal")
            ax.set_xlabel("ahead of the reference [m]")
            ax.set_ylabel("left of the reference [m]")
        for ax in axes[len(an.controllers):]:
            ax.set_visible(False)
        if image is not None:
            fig.colorbar(image, ax=list(axes[:len(an.controllers)]), label="reach time [s] (successful runs)",
                         shrink=0.8)
        fig.suptitle(f"{category.name}: start poses relative to the reference's start (star; black arrow: its "
                     f"heading)\ngrey arrows: start headings; red X: failed")
    return fig


def grid_success_figure(an: Analysis, spec: SweepSpec, category: Category, x: str, y: str) -> Figure:
    """Per controller, the success rate over two grid parameters of a category (a heat map)."""
    import matplotlib

    col = an.col
    in_cat = (col["category"] == category.name) & np.asarray([e is None for e in col["error"]], dtype=bool)
    xs = next(p for p in category.parameters if p.name == x).args
    ys = next(p for p in category.parameters if p.name == y).args
    rows, cols = _grid(len(an.controllers), 3 if len(an.controllers) > 4 else len(an.controllers))
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(4.2 * cols, 3.4 * rows + 0.5), dpi=DPI, layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        image = None
        for ax, c in zip(axes, an.controllers):
            m = in_cat & (col["controller"] == c)
            rate = np.full((len(ys), len(xs)), np.nan)
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    sel = m & (col[f"p.{x}"] == xv) & (col[f"p.{y}"] == yv)
                    if sel.any():
                        rate[j, i] = 100 * col["success"][sel].mean()
            image = ax.imshow(rate, origin="lower", cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
            for j in range(len(ys)):
                for i in range(len(xs)):
                    if np.isfinite(rate[j, i]):
                        dark = rate[j, i] > 75 or rate[j, i] < 20  # the colour map's dark ends
                        ax.text(i, j, f"{rate[j, i]:.0f}", ha="center", va="center", fontsize=8,
                                color="white" if dark else "black")
            ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
            ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys])
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            ax.set_title(c)
            ax.grid(False)
        for ax in axes[len(an.controllers):]:
            ax.set_visible(False)
        if image is not None:
            fig.colorbar(image, ax=list(axes[:len(an.controllers)]), label="success [%]", shrink=0.8)
        fig.suptitle(f"{category.name}: success [%] over {x} and {y}")
    return fig


def save(fig: Figure, path: str) -> str:
    fig.savefig(path, dpi=DPI)
    return path
