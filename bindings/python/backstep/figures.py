"""The paper's figures (Section VI, Figures 5-31), one run per controller.

Each function takes the results of one scenario (one per controller, as
simulate() returns them) and returns a matplotlib Figure; :func:`save_all`
writes the seven of a scenario as PNG. Only presentation happens here: every
number plotted is a column of the C++ log.

    (1) x-y path and reference          (5) velocity errors e_v, e_omega
    (2) x, y, theta vs reference         (6) wheel torques tau_R, tau_L
    (3) errors e_x, e_y, e_theta         (7) gains K_x, K_y, K_theta
    (4) v and omega with v_r, omega_r
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "FIGURES", "path_figure", "states_figure", "errors_figure", "velocities_figure", "velocity_errors_figure",
    "torques_figure", "gains_figure", "summary_bar_figure", "save_all", "controller_color", "STYLE",
    "FIGURE_NAMES", "plot_results",
]

FIGSIZE = (8.0, 6.0)
DPI = 110
STYLE = {
    "font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 10,
    "xtick.labelsize": 10, "ytick.labelsize": 10, "axes.grid": True, "grid.alpha": 0.35,
    "lines.linewidth": 1.6,
}
_REFERENCE = {"color": "black", "linestyle": "--", "linewidth": 1.3, "label": "reference"}
_PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
_DASHES = ["-", "-", "-", "-.", "-", "--", "-", ":"]


def controller_color(name: str, order: Optional[Sequence[str]] = None) -> str:
    """One colour per controller, stable across all figures (by its place in controller_types())."""
    if order is None:
        from . import controller_types

        order = controller_types()
    order = list(order)
    i = order.index(name) if name in order else len(order) + (sum(map(ord, name)) % 4)
    return _PALETTE[i % len(_PALETTE)]


def _style(name: str, order: Optional[Sequence[str]]) -> Dict[str, Any]:
    if order is None:
        from . import controller_types

        order = controller_types()
    i = list(order).index(name) if name in order else 0
    return {"color": controller_color(name, order), "linestyle": _DASHES[i % len(_DASHES)], "label": name}


def _figure(rows: int = 1, sharex: bool = True) -> Tuple[Figure, List[Any]]:
    import matplotlib

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        axes = fig.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, list(axes)


def _label(name: str, symbol: str, units: Mapping) -> str:
    unit = units.get(name, "")
    return f"{symbol} [{unit}]" if unit else symbol


def _title(results: Sequence[Any], what: str, subtitle: Optional[str]) -> str:
    scenario = results[0].scenario if results else ""
    return f"{what} - {scenario}" + (f" ({subtitle})" if subtitle else "")


def _log(r: Any) -> Mapping:
    return r.log


def _units(results: Sequence[Any]) -> Mapping:
    return results[0].units if results else {}


def _zoom_end(results: Sequence[Any]) -> Optional[float]:
    """End of the transient panel: 1.5 x the latest reach time, within [2 s, a third of the run]."""
    if not results:
        return None
    t = _log(results[0])["t"]
    duration = float(t[-1]) if len(t) else 0.0
    if duration < 6.0:
        return None
    reach = [r.metrics.get("reach_time_s") for r in results if getattr(r, "metrics", None)]
    reach = [float(x) for x in reach if isinstance(x, (int, float))]
    end = 1.5 * max(reach) if reach else duration / 5
    return float(min(max(end, 2.0), duration / 3))


def _time_series(results: Sequence[Any], columns: Sequence[Tuple[str, str]], what: str, subtitle: Optional[str],
                 reference: Optional[Sequence[Optional[str]]] = None, order: Optional[Sequence[str]] = None,
                 transform: Optional[Callable[[str, np.ndarray], np.ndarray]] = None,
                 hlines: Optional[Sequence[Sequence[float]]] = None) -> Figure:
    """Stacked panels, one per column: the whole run on the left, the first seconds
    (the transient, where the controllers differ) on the right."""
    import matplotlib

    units = _units(results)
    zoom = _zoom_end(results)
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        grid = fig.subplots(len(columns), 2 if zoom else 1, sharex="col", squeeze=False,
                            gridspec_kw={"width_ratios": [2.3, 1]} if zoom else None)
        for k, (column, symbol) in enumerate(columns):
            ref_col = reference[k] if reference else None
            for j, ax in enumerate(grid[k]):
                if ref_col and results:
                    log0 = _log(results[0])
                    y = np.asarray(log0[ref_col])
                    ax.plot(log0["t"], transform(ref_col, y) if transform else y, **_REFERENCE)
                for i, r in enumerate(results):
                    log = _log(r)
                    y = np.asarray(log[column])
                    st = _style(r.controller, order)
                    # Wider lines underneath: overlapping runs stay visible.
                    st["linewidth"] = max(1.0, 2.8 - 0.45 * i)
                    ax.plot(log["t"], transform(column, y) if transform else y, **st)
                if hlines:
                    for h in hlines[k]:
                        ax.axhline(h, color="grey", linestyle=":", linewidth=1.2)
                if j == 1 and zoom:
                    ax.set_xlim(0.0, zoom)
                    _fit_y(ax, results, column, ref_col, zoom, transform)
            grid[k][0].set_ylabel(_label(column, symbol, units))
        grid[-1][0].set_xlabel(_label("t", "time t", units))
        if zoom:
            grid[0][1].set_title(f"first {zoom:.3g} s", fontsize=10)
            grid[-1][1].set_xlabel(_label("t", "t", units))
        handles, labels = grid[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(labels)), frameon=False)
        fig.suptitle(_title(results, what, subtitle))
    return fig


def _fit_y(ax: Any, results: Sequence[Any], column: str, ref_col: Optional[str], t_end: float,
           transform: Optional[Callable[[str, np.ndarray], np.ndarray]]) -> None:
    lo, hi = np.inf, -np.inf
    for r in results:
        log = _log(r)
        mask = np.asarray(log["t"]) <= t_end
        for c in [column] + ([ref_col] if ref_col else []):
            y = np.asarray(log[c])
            y = transform(c, y) if transform else y
            y = y[mask]
            if y.size:
                lo, hi = min(lo, float(np.nanmin(y))), max(hi, float(np.nanmax(y)))
    if np.isfinite(lo) and np.isfinite(hi):
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
        ax.set_ylim(lo - pad, hi + pad)


def _unwrap(column: str, y: np.ndarray) -> np.ndarray:
    return np.unwrap(y) if column in ("theta", "theta_r") else y


def path_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                order: Optional[Sequence[str]] = None) -> Figure:
    """(1) The robot's path in the x-y plane against the reference (paper Figs. 5, 11, 18, 25);
    on the right the approach during the first seconds."""
    import matplotlib

    units = _units(results)
    zoom = _zoom_end(results)
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        axes = fig.subplots(1, 2 if zoom else 1, squeeze=False,
                            gridspec_kw={"width_ratios": [1.7, 1]} if zoom else None)[0]
        for j, ax in enumerate(axes):
            t_end = zoom if j == 1 else None
            for i, r in enumerate([None] + list(results)):
                log = _log(results[0] if r is None else r)
                mask = slice(None) if t_end is None else np.asarray(log["t"]) <= t_end
                if r is None:
                    ax.plot(np.asarray(log["x_r"])[mask], np.asarray(log["y_r"])[mask], **_REFERENCE)
                    ax.plot(log["x_r"][0], log["y_r"][0], marker="s", color="black", linestyle="none",
                            label="reference start")
                    continue
                st = _style(r.controller, order)
                st["linewidth"] = max(1.0, 2.8 - 0.45 * (i - 1))
                ax.plot(np.asarray(log["x"])[mask], np.asarray(log["y"])[mask], **st)
                ax.plot(log["x"][0], log["y"][0], marker="o", color=st["color"], linestyle="none")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(_label("x", "x", units))
            if j == 1:
                ax.set_title(f"first {zoom:.3g} s", fontsize=10)
        axes[0].plot([], [], marker="o", color="grey", linestyle="none", label="robot start")
        axes[0].set_ylabel(_label("y", "y", units))
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=4, frameon=False)
        fig.suptitle(_title(results, "x-y path", subtitle))
    return fig


def states_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                  order: Optional[Sequence[str]] = None) -> Figure:
    """(2) x(t), y(t), theta(t) against the reference (Figs. 6, 12, 19, 26); theta unwrapped."""
    return _time_series(results, [("x", "x"), ("y", "y"), ("theta", "heading θ (unwrapped)")],
                        "states vs reference", subtitle, reference=["x_r", "y_r", "theta_r"], order=order,
                        transform=_unwrap)


def errors_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                  order: Optional[Sequence[str]] = None) -> Figure:
    """(3) Tracking errors in the robot frame e_x, e_y, e_theta (Figs. 7, 13, 20, 27)."""
    return _time_series(results, [("e_x", "e_x"), ("e_y", "e_y"), ("e_theta", "e_θ")], "tracking errors",
                        subtitle, order=order)


def velocities_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                      order: Optional[Sequence[str]] = None) -> Figure:
    """(4) v(t) and omega(t) with the reference v_r, omega_r (Figs. 8, 14, 21, 28)."""
    return _time_series(results, [("v", "v"), ("omega", "ω")], "velocities", subtitle,
                        reference=["v_r", "omega_r"], order=order)


def velocity_errors_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                           order: Optional[Sequence[str]] = None) -> Figure:
    """(5) Velocity tracking errors e_v = v_c - v, e_omega = omega_c - omega (Figs. 9, 15, 22, 29)."""
    return _time_series(results, [("e_v", "e_v = v_c − v"), ("e_omega", "e_ω = ω_c − ω")], "velocity errors",
                        subtitle, order=order)


def torques_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                   order: Optional[Sequence[str]] = None) -> Figure:
    """(6) Wheel torques tau_R, tau_L, with the actuator limit dotted (Figs. 10, 16, 23, 30)."""
    limits: List[float] = []
    for r in results:
        try:
            limits.append(float(r.config.controller.backstepping.wheel_pd.torque_max))
        except AttributeError:
            pass
    lines = [[lim, -lim] for lim in sorted(set(limits))]
    flat = [v for pair in lines for v in pair]
    return _time_series(results, [("tau_r", "τ_R (right)"), ("tau_l", "τ_L (left)")], "wheel torques (limit dotted)",
                        subtitle, order=order, hlines=[flat, flat] if flat else None)


def gains_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                 order: Optional[Sequence[str]] = None) -> Figure:
    """(7) The gains K_x, K_y, K_theta over time (Figs. 17, 24, 31); constant for "fixed". Controllers
    without gains (pure-pursuit, nmpc: zero columns) are left out."""
    results = [r for r in results if r.log.rows == 0 or bool(np.any(r.log["k_y"]))]
    return _time_series(results, [("k_x", "K_x"), ("k_y", "K_y"), ("k_theta", "K_θ")], "controller gains",
                        subtitle, order=order)


#: (file stem, function) of the seven per-scenario figures, in the paper's order.
FIGURES: List[Tuple[str, Callable[..., Figure]]] = [
    ("fig1_path", path_figure),
    ("fig2_states", states_figure),
    ("fig3_errors", errors_figure),
    ("fig4_velocities", velocities_figure),
    ("fig5_velocity_errors", velocity_errors_figure),
    ("fig6_torques", torques_figure),
    ("fig7_gains", gains_figure),
]


def save_all(results: Sequence[Any], directory: str, subtitle: Optional[str] = None,
             order: Optional[Sequence[str]] = None) -> Dict[str, str]:
    """Write the seven figures of one scenario as DIR/fig{1..7}_<what>.png; returns stem -> path."""
    os.makedirs(directory, exist_ok=True)
    written = {}
    for stem, make in FIGURES:
        fig = make(results, subtitle=subtitle, order=order)
        path = os.path.join(directory, stem + ".png")
        fig.savefig(path, dpi=DPI)
        written[stem] = path
    return written


#: The figures by short name ("path", "states", ...), in the paper's order.
FIGURE_NAMES: List[str] = [stem.split("_", 1)[1] for stem, _ in FIGURES]


def plot_results(results: Sequence[Any], which: Optional[str] = None, directory: Optional[str] = None,
                 subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None) -> Any:
    """One figure by name (``which`` in FIGURE_NAMES, or its file stem "fig1_path") or, with
    ``which=None``, all seven as a dict name -> Figure; written as PNG into ``directory`` if given.
    What ``SimulationResult.plot()`` calls."""
    chosen = FIGURES
    if which is not None:
        chosen = [(stem, make) for stem, make in FIGURES if which in (stem, stem.split("_", 1)[1])]
        if not chosen:
            raise ValueError(f"which = {which!r}: expected one of {', '.join(FIGURE_NAMES)} (or None for all)")
    if directory is not None:
        os.makedirs(directory, exist_ok=True)
    figures: Dict[str, Figure] = {}
    for stem, make in chosen:
        fig = make(results, subtitle=subtitle, order=order)
        if directory is not None:
            fig.savefig(os.path.join(os.fspath(directory), stem + ".png"), dpi=DPI)
        figures[stem.split("_", 1)[1]] = fig
    return next(iter(figures.values())) if which is not None else figures


def summary_bar_figure(values: Mapping[str, Mapping[str, Mapping[str, Optional[float]]]],
                       controllers: Sequence[str], ylabel: str = "position IAE [m s]",
                       title: str = "position IAE per scenario and controller") -> Figure:
    """Grouped bars: values[gain_set][scenario][controller], one panel per gain set."""
    import matplotlib

    gain_sets = list(values)
    fig, axes = _figure(max(1, len(gain_sets)), sharex=False)
    with matplotlib.rc_context(STYLE):
        for ax, gs in zip(axes, gain_sets):
            scenarios = list(values[gs])
            n = max(1, len(controllers))
            width = 0.8 / n
            x = np.arange(len(scenarios))
            for i, c in enumerate(controllers):
                ys = [values[gs][s].get(c) for s in scenarios]
                ys = [np.nan if y is None else float(y) for y in ys]
                ax.bar(x + (i - (n - 1) / 2) * width, ys, width, label=c, color=controller_color(c, controllers))
            ax.set_xticks(x)
            ax.set_xticklabels(scenarios)
            ax.set_ylabel(ylabel)
            ax.set_title(f"gain set: {gs}")
            ax.grid(axis="x", visible=False)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(labels)), frameon=False)
        fig.suptitle(title)
    return fig
