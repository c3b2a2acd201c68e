"""The paper's seven figures as interactive plotly figures (zoom, hover, a legend per controller).

The same figures as :mod:`backstep.figures` (the same columns of the C++ log,
colours and order), for report.html: each function takes the results of one
scenario (one per controller) and returns a plotly Figure; :func:`job_figures`
returns the seven as JSON, ready for ``Plotly.newPlot``. Where matplotlib
draws the transient in a second panel, these figures have a "first N s"
button (and any zoom). Only presentation happens here.

Needs plotly and shapely (``pip install 'backstep[report]'``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from .figures import _DASHES, _unwrap, _zoom_end, controller_color

__all__ = ["INTERACTIVE_FIGURES", "job_figures", "summary_bar", "to_json", "time_series_figure", "path_figure",
           "states_figure", "errors_figure", "velocities_figure", "velocity_errors_figure", "torques_figure",
           "gains_figure", "PLOT_HEIGHT", "TOLERANCE"]

PLOT_HEIGHT = 560  # px of one figure
#: Lines are drawn through the samples they need (Douglas-Peucker): within this fraction of the axes' ranges
#: of the line through every sample. None: every sample.
TOLERANCE: Optional[float] = 1e-5
_DASH = {"-": "solid", "--": "dash", "-.": "dashdot", ":": "dot"}
_REFERENCE = {"color": "black", "dash": "dash", "width": 1.4}
_GRID = "#e3e6ea"
_FONT = "DejaVu Sans, Liberation Sans, Arial, sans-serif"


def _plotly() -> Any:
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError:
        raise ImportError("the interactive figures (report.html) need plotly, which is not installed: "
                          "pip install 'backstep[report]'", name="plotly") from None
    return go, make_subplots


def _order(results: Sequence[Any], order: Optional[Sequence[str]]) -> List[str]:
    return list(order) if order is not None else [r.controller for r in results]


def _line(name: str, i: int, order: Sequence[str]) -> Dict[str, Any]:
    j = list(order).index(name) if name in order else 0
    # Wider lines underneath (as in the PNGs): overlapping runs stay visible.
    return {"color": controller_color(name, order), "dash": _DASH.get(_DASHES[j % len(_DASHES)], "solid"),
            "width": max(1.2, 3.2 - 0.5 * i)}


def _layout(title: str, height: int = PLOT_HEIGHT) -> Dict[str, Any]:
    return {
        "title": {"text": title, "x": 0.5, "xanchor": "center", "font": {"size": 15}},
        "template": "none", "height": height, "font": {"family": _FONT, "size": 12, "color": "#222"},
        "paper_bgcolor": "white", "plot_bgcolor": "white", "margin": {"l": 70, "r": 20, "t": 84, "b": 50},
        # Above the plot on the right (the zoom buttons take the left), clear of the axis titles.
        "legend": {"orientation": "h", "x": 1.0, "xanchor": "right", "y": 1.0, "yanchor": "bottom",
                   "groupclick": "togglegroup"},
        "hoverlabel": {"namelength": -1},
    }


def _axis_style(fig: Any) -> None:
    fig.update_xaxes(showgrid=True, gridcolor=_GRID, zeroline=False, showline=True, linecolor="#888", ticks="outside")
    fig.update_yaxes(showgrid=True, gridcolor=_GRID, zeroline=False, showline=True, linecolor="#888", ticks="outside")


def _label(units: Mapping, column: str, symbol: str) -> str:
    unit = units.get(column, "")
    return f"{symbol} [{unit}]" if unit else symbol


def _title(results: Sequence[Any], what: str, subtitle: Optional[str]) -> str:
    scenario = results[0].scenario if results else ""
    return f"{what} - {scenario}" + (f" ({subtitle})" if subtitle else "")


def _kept(u: np.ndarray, v: np.ndarray, tolerance: Optional[float], same_scale: bool = False) -> np.ndarray:
    """Indices of the samples a line through (u, v) needs: Douglas-Peucker (shapely) with the
    tolerance a fraction of the plotted ranges, so the line drawn from the kept samples departs
    from the full one by less than that fraction of the axes (1e-5: not a pixel at 100x zoom).
    Every sample when tolerance is None or a value is not finite."""
    n = len(u)
    if not tolerance or n < 3 or not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
        return np.arange(n)
    import shapely

    su = float(u.max() - u.min()) or 1.0
    sv = float(v.max() - v.min()) or 1.0
    if same_scale:  # the x-y path: one scale for both axes (its aspect ratio is 1)
        su = sv = max(su, sv)
    coords = np.column_stack([(u - u.min()) / su, (v - v.min()) / sv, np.arange(n, dtype=np.float64)])
    line = shapely.simplify(shapely.linestrings(coords), tolerance, preserve_topology=False)
    return np.rint(shapely.get_coordinates(line, include_z=True)[:, 2]).astype(np.intp)


def _f32(values: Any, index: np.ndarray) -> np.ndarray:
    # float32 halves the file and is far below what a plot resolves; the tables carry the exact numbers.
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64)[index], dtype=np.float32)


def _y_range(results: Sequence[Any], columns: Sequence[str], t_end: float,
             transform: Optional[Callable[[str, np.ndarray], np.ndarray]]) -> Optional[List[float]]:
    """The y range of the columns over [0, t_end] with a 6 % margin (the "first N s" view)."""
    lo, hi = math.inf, -math.inf
    for r in results:
        mask = np.asarray(r.log["t"]) <= t_end
        for c in columns:
            y = np.asarray(r.log[c])
            y = (transform(c, y) if transform else y)[mask]
            y = y[np.isfinite(y)]
            if y.size:
                lo, hi = min(lo, float(y.min())), max(hi, float(y.max()))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return None
    pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
    return [lo - pad, hi + pad]


def time_series_figure(results: Sequence[Any], panels: Sequence[Tuple[str, str]], what: str,
                       subtitle: Optional[str] = None, reference: Optional[Sequence[Optional[str]]] = None,
                       order: Optional[Sequence[str]] = None,
                       transform: Optional[Callable[[str, np.ndarray], np.ndarray]] = None,
                       hlines: Optional[Sequence[float]] = None, tolerance: Optional[float] = TOLERANCE) -> Any:
    """Stacked panels sharing the time axis, one per (log column, symbol); the reference dashed black;
    one legend entry per controller toggles it in every panel."""
    go, make_subplots = _plotly()
    order = _order(results, order)
    units = results[0].units if results else {}
    fig = make_subplots(rows=len(panels), cols=1, shared_xaxes=True, vertical_spacing=0.035)

    def trace(log: Any, column: str, hover: str, **style: Any) -> Any:
        t = np.asarray(log["t"])
        y = np.asarray(log[column])
        y = transform(column, y) if transform else y
        keep = _kept(t, y, tolerance)
        return go.Scatter(x=_f32(t, keep), y=_f32(y, keep), mode="lines", hovertemplate=hover, **style)

    for k, (column, symbol) in enumerate(panels):
        row = k + 1
        hover = f"%{{y:.5g}} {units.get(column, '')}"
        ref_col = reference[k] if reference else None
        if ref_col and results:
            fig.add_trace(trace(results[0].log, ref_col, hover, name="reference", legendgroup="reference",
                                showlegend=row == 1, line=_REFERENCE), row=row, col=1)
        for i, r in enumerate(results):
            fig.add_trace(trace(r.log, column, hover, name=r.controller, legendgroup=r.controller, showlegend=row == 1,
                                line=_line(r.controller, i, order)), row=row, col=1)
        for h in hlines or ():
            fig.add_hline(y=h, line={"color": "grey", "dash": "dot", "width": 1.2}, row=row, col=1)
        fig.update_yaxes(title_text=_label(units, column, symbol), row=row, col=1)
    fig.update_xaxes(title_text=_label(units, "t", "time t"), row=len(panels), col=1)
    fig.update_xaxes(unifiedhovertitle={"text": f"t = %{{x:.3f}} {units.get('t', 's')}"})
    fig.update_layout(**_layout(_title(results, what, subtitle), max(PLOT_HEIGHT, 190 * len(panels) + 110)),
                      hovermode="x unified")
    _axis_style(fig)
    _zoom_buttons(fig, results, panels, reference, transform)
    return fig


def _zoom_buttons(fig: Any, results: Sequence[Any], panels: Sequence[Tuple[str, str]],
                  reference: Optional[Sequence[Optional[str]]],
                  transform: Optional[Callable[[str, np.ndarray], np.ndarray]]) -> None:
    """Buttons "whole run" and "first N s" (the transient, where the controllers differ)."""
    zoom = _zoom_end(results)
    if not zoom:
        return
    first: Dict[str, Any] = {"xaxis.range": [0.0, zoom]}
    whole: Dict[str, Any] = {"xaxis.autorange": True}
    for k, (column, _) in enumerate(panels):
        axis = "yaxis" if k == 0 else f"yaxis{k + 1}"
        cols = [column] + ([reference[k]] if reference and reference[k] else [])
        yr = _y_range(results, cols, zoom, transform)
        if yr:
            first[f"{axis}.range"] = yr
        whole[f"{axis}.autorange"] = True
    fig.update_layout(updatemenus=[{
        "type": "buttons", "direction": "left", "x": 0.0, "xanchor": "left", "y": 1.0, "yanchor": "bottom",
        "pad": {"b": 4}, "showactive": False, "bgcolor": "#f4f5f7", "bordercolor": "#c9ccd1", "font": {"size": 11},
        "buttons": [{"label": "whole run", "method": "relayout", "args": [whole]},
                    {"label": f"first {zoom:.3g} s", "method": "relayout", "args": [first]}],
    }])


def path_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                tolerance: Optional[float] = TOLERANCE) -> Any:
    """(1) The x-y path against the reference, equal scales; hover shows the time of a point."""
    go, _ = _plotly()
    order = _order(results, order)
    units = results[0].units if results else {}
    fig = go.Figure()
    def path(log: Any, x: str, y: str) -> Dict[str, np.ndarray]:
        keep = _kept(np.asarray(log[x]), np.asarray(log[y]), tolerance, same_scale=True)
        return {"x": _f32(log[x], keep), "y": _f32(log[y], keep), "customdata": _f32(log["t"], keep)}

    if results:
        log0 = results[0].log
        fig.add_trace(go.Scatter(**path(log0, "x_r", "y_r"), mode="lines",
                                 name="reference", legendgroup="reference", line=_REFERENCE,
                                 hovertemplate="reference<br>t = %{customdata:.2f} s<br>x = %{x:.4g} m<br>"
                                               "y = %{y:.4g} m<extra></extra>"))
        fig.add_trace(go.Scatter(x=[float(log0["x_r"][0])], y=[float(log0["y_r"][0])], mode="markers",
                                 name="reference start", legendgroup="reference", showlegend=False,
                                 marker={"symbol": "square", "color": "black", "size": 9},
                                 hovertemplate="reference start<extra></extra>"))
    for i, r in enumerate(results):
        log = r.log
        line = _line(r.controller, i, order)
        fig.add_trace(go.Scatter(**path(log, "x", "y"), mode="lines", name=r.controller, legendgroup=r.controller, line=line,
                                 hovertemplate=f"{r.controller}<br>t = %{{customdata:.2f}} s<br>x = %{{x:.4g}} m<br>"
                                               f"y = %{{y:.4g}} m<extra></extra>"))
        fig.add_trace(go.Scatter(x=[float(log["x"][0])], y=[float(log["y"][0])], mode="markers",
                                 name=f"{r.controller} start", legendgroup=r.controller, showlegend=False,
                                 marker={"color": line["color"], "size": 9},
                                 hovertemplate=f"{r.controller}: robot start<extra></extra>"))
    fig.update_layout(**_layout(_title(results, "x-y path", subtitle), PLOT_HEIGHT + 80), hovermode="closest")
    fig.update_xaxes(title_text=_label(units, "x", "x"))
    fig.update_yaxes(title_text=_label(units, "y", "y"), scaleanchor="x", scaleratio=1)
    _axis_style(fig)
    return fig


def _torque_limits(results: Sequence[Any]) -> List[float]:
    limits = set()
    for r in results:
        try:
            limits.add(float(r.config.controller.backstepping.wheel_pd.torque_max))
        except AttributeError:
            pass
    return [v for lim in sorted(limits) for v in (lim, -lim)]


def states_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                  tolerance: Optional[float] = TOLERANCE) -> Any:
    """(2) x, y, theta (unwrapped) against the reference."""
    return time_series_figure(results, [("x", "x"), ("y", "y"), ("theta", "heading θ (unwrapped)")],
                              "states vs reference", subtitle, reference=["x_r", "y_r", "theta_r"], order=order,
                              transform=_unwrap, tolerance=tolerance)


def errors_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                  tolerance: Optional[float] = TOLERANCE) -> Any:
    """(3) Tracking errors in the robot frame e_x, e_y, e_theta."""
    return time_series_figure(results, [("e_x", "e_x"), ("e_y", "e_y"), ("e_theta", "e_θ")], "tracking errors",
                              subtitle, order=order, tolerance=tolerance)


def velocities_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                      tolerance: Optional[float] = TOLERANCE) -> Any:
    """(4) v and omega with the reference v_r, omega_r."""
    return time_series_figure(results, [("v", "v"), ("omega", "ω")], "velocities", subtitle,
                              reference=["v_r", "omega_r"], order=order, tolerance=tolerance)


def velocity_errors_figure(results: Sequence[Any], subtitle: Optional[str] = None,
                           order: Optional[Sequence[str]] = None, tolerance: Optional[float] = TOLERANCE) -> Any:
    """(5) Velocity tracking errors e_v = v_c - v, e_omega = omega_c - omega."""
    return time_series_figure(results, [("e_v", "e_v = v_c − v"), ("e_omega", "e_ω = ω_c − ω")], "velocity errors",
                              subtitle, order=order, tolerance=tolerance)


def torques_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                   tolerance: Optional[float] = TOLERANCE) -> Any:
    """(6) Wheel torques tau_R, tau_L, the actuator limit dotted."""
    return time_series_figure(results, [("tau_r", "τ_R (right)"), ("tau_l", "τ_L (left)")],
                              "wheel torques (limit dotted)", subtitle, order=order, hlines=_torque_limits(results),
                              tolerance=tolerance)


def gains_figure(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                 tolerance: Optional[float] = TOLERANCE) -> Any:
    """(7) The gains K_x, K_y, K_theta over time."""
    return time_series_figure(results, [("k_x", "K_x"), ("k_y", "K_y"), ("k_theta", "K_θ")], "controller gains",
                              subtitle, order=order, tolerance=tolerance)


#: (file stem as in backstep.figures.FIGURES, tab label, builder) of the seven figures, in the paper's order.
INTERACTIVE_FIGURES: List[Tuple[str, str, Callable[..., Any]]] = [
    ("fig1_path", "x–y path", path_figure),
    ("fig2_states", "x, y, θ", states_figure),
    ("fig3_errors", "e_x, e_y, e_θ", errors_figure),
    ("fig4_velocities", "v, ω", velocities_figure),
    ("fig5_velocity_errors", "e_v, e_ω", velocity_errors_figure),
    ("fig6_torques", "τ_R, τ_L", torques_figure),
    ("fig7_gains", "K_x, K_y, K_θ", gains_figure),
]


def to_json(fig: Any) -> str:
    """A figure as the JSON Plotly.newPlot takes (numpy arrays as base64 typed arrays)."""
    import plotly.io as pio

    return pio.to_json(fig, validate=False, engine="json")


def job_figures(results: Sequence[Any], subtitle: Optional[str] = None, order: Optional[Sequence[str]] = None,
                tolerance: Optional[float] = TOLERANCE) -> List[Tuple[str, str, str]]:
    """The seven figures of one scenario as (file stem, tab label, figure JSON)."""
    return [(stem, label, to_json(make(results, subtitle=subtitle, order=order, tolerance=tolerance)))
            for stem, label, make in INTERACTIVE_FIGURES]


def summary_bar(values: Mapping[str, Mapping[str, Mapping[str, Optional[float]]]], controllers: Sequence[str],
                ylabel: str = "position IAE [m s]", title: str = "position IAE per scenario and controller") -> Any:
    """Grouped bars: values[gain_set][scenario][controller], one panel per gain set (as summary_iae.png)."""
    go, make_subplots = _plotly()
    gain_sets = list(values)
    fig = make_subplots(rows=max(1, len(gain_sets)), cols=1, vertical_spacing=0.14,
                        subplot_titles=[f"gain set: {gs}" for gs in gain_sets])
    for k, gs in enumerate(gain_sets):
        scenarios = list(values[gs])
        for c in controllers:
            ys = [values[gs][s].get(c) for s in scenarios]
            fig.add_trace(go.Bar(x=scenarios, y=[None if y is None else float(y) for y in ys], name=c,
                                 legendgroup=c, showlegend=k == 0, marker_color=controller_color(c, controllers),
                                 hovertemplate=f"{c}<br>%{{x}}: %{{y:.4g}} m s<extra>gain set {gs}</extra>"),
                          row=k + 1, col=1)
        fig.update_yaxes(title_text=ylabel, row=k + 1, col=1)
    layout = _layout(title, max(PLOT_HEIGHT, 300 * len(gain_sets) + 140))
    # The legend below the last panel: above the first one are its title and the figure's.
    layout["legend"].update(x=0.5, xanchor="center", y=-0.06, yanchor="top")
    layout["margin"]["b"] = 80
    fig.update_layout(**layout, barmode="group", hovermode="closest")
    _axis_style(fig)
    return fig
