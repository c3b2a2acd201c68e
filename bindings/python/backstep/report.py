"""report.md from a comparison's summary: tables, settings and findings in words.

Every number in the report is one the C++ core computed (the metrics of
metrics.hpp, as metrics_to_json names them) or read off its log; this module
only compares and formats them.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

__all__ = ["METRIC_COLUMNS", "write_report", "render_report", "findings"]

#: (metrics.json key, column heading with unit, scale) of the per-scenario tables.
METRIC_COLUMNS: List[Tuple[str, str, float]] = [
    ("position_iae_m_s", "pos. IAE [m s]", 1.0),
    ("position_ise_m2_s", "pos. ISE [m² s]", 1.0),
    ("position_rms_m", "pos. RMS [m]", 1.0),
    ("position_max_m", "pos. max [m]", 1.0),
    ("position_steady_state_rms_m", "steady RMS [m]", 1.0),
    ("heading_iae_rad_s", "heading IAE [rad s]", 1.0),
    ("reach_time_s", "reach time [s]", 1.0),
    ("angular_acceleration_integral_rad2_s3", "∫ω̇² dt [rad²/s³]", 1.0),
    ("control_effort_n2m2_s", "effort ∫τ² dt [N² m² s]", 1.0),
    ("torque_max_n_m", "max \\|τ\\| [N m]", 1.0),
    ("saturated_fraction", "saturated [%]", 100.0),
]

IAE = "position_iae_m_s"
STEADY = "position_steady_state_rms_m"
REACH = "reach_time_s"
SMOOTH = "angular_acceleration_integral_rad2_s3"
TORQUE = "torque_max_n_m"
SATURATED = "saturated_fraction"


def _num(v: Any) -> Optional[float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v)):
        return float(v)
    return None


def _fmt(v: Any, scale: float = 1.0, key: str = "") -> str:
    x = _num(v)
    if x is None:
        return "never" if key == REACH else "–"
    x *= scale
    if x == 0:
        return "0"
    return f"{x:.4g}"


def _pct(new: Optional[float], base: Optional[float]) -> Optional[float]:
    if new is None or base is None or base == 0:
        return None
    return (new - base) / abs(base) * 100.0


def _fmt_pct(p: Optional[float]) -> str:
    if p is None:
        return "–"
    return f"{p:+.1f} %"


class _Index:
    """Runs by (gain set, scenario, controller)."""

    def __init__(self, summary: Dict[str, Any]):
        self.summary = summary
        self.controllers: List[str] = list(summary["controllers"])
        self.gain_sets: List[str] = list(summary["gain_sets"])
        self.scenarios: List[str] = [s["name"] for s in summary["scenarios"]]
        self.extra = {s["name"] for s in summary["scenarios"] if s.get("extra")}
        self.runs: Dict[Tuple[str, str, str], Dict[str, Any]] = {
            (r["gain_set"], r["scenario"], r["controller"]): r for r in summary["runs"]}
        self.baseline = "fixed" if "fixed" in self.controllers else self.controllers[0]
        self.others = [c for c in self.controllers if c != self.baseline]

    def metric(self, gs: str, sc: str, c: str, key: str) -> Optional[float]:
        r = self.runs.get((gs, sc, c))
        return _num(r["metrics"].get(key)) if r else None

    def settings(self, sc: str, gs: str) -> Dict[str, Any]:
        return self.summary.get("settings", {}).get(sc, {}).get(gs, {})

    def paper_scenarios(self) -> List[str]:
        return [s for s in self.scenarios if s not in self.extra]


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], align_left: int = 1,
           left: Sequence[int] = ()) -> List[str]:
    out = ["| " + " | ".join(header) + " |",
           "|" + "|".join(":---" if i < align_left or i in left else "---:" for i in range(len(header))) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _metrics_table(ix: _Index, gs: str, sc: str) -> List[str]:
    rows = []
    for c in ix.controllers:
        r = ix.runs.get((gs, sc, c))
        if not r:
            continue
        cells = [f"`{c}`"] + [_fmt(r["metrics"].get(k), scale, k) for k, _, scale in METRIC_COLUMNS]
        if r.get("faults"):
            cells[0] += f" ({r['faults']} faulted periods)"
        rows.append(cells)
    return _table(["controller"] + [h for _, h, _ in METRIC_COLUMNS], rows)


def _gains_table(ix: _Index, gs: str, sc: str) -> List[str]:
    rows = []
    for c in ix.controllers:
        r = ix.runs.get((gs, sc, c))
        if not r or not r.get("gains"):
            continue
        cells = [f"`{c}`"]
        for k in ("k_x", "k_y", "k_theta"):
            g = r["gains"].get(k)
            if not g:
                cells.append("–")
            elif g["min"] == g["max"]:
                cells.append(f"{g['final']:.4g} (constant)")
            else:
                cells.append(f"{g['initial']:.4g} → {g['final']:.4g} (range {g['min']:.4g}–{g['max']:.4g})")
        rows.append(cells)
    return _table(["controller", "K_x [1/s]", "K_y [1/m²]", "K_θ [1/m]"], rows)


def _summary_tables(ix: _Index) -> List[str]:
    out: List[str] = []
    for gs in ix.gain_sets:
        out.append(f"**Position IAE [m s], gain set `{gs}`** (in brackets: change vs `{ix.baseline}`)")
        out.append("")
        rows = []
        for sc in ix.scenarios:
            base = ix.metric(gs, sc, ix.baseline, IAE)
            cells = [sc + (" (extra)" if sc in ix.extra else "")]
            for c in ix.controllers:
                v = ix.metric(gs, sc, c, IAE)
                cells.append(_fmt(v) if c == ix.baseline else f"{_fmt(v)} ({_fmt_pct(_pct(v, base))})")
            rows.append(cells)
        out += _table(["scenario"] + [f"`{c}`" for c in ix.controllers], rows)
        out.append("")
    return out


def _words_pct(p: float) -> str:
    return f"{abs(p):.1f} % {'lower' if p < 0 else 'higher'}"


def findings(summary: Dict[str, Any]) -> List[str]:
    """The Findings section as Markdown bullet points, generated from the numbers."""
    ix = _Index(summary)
    base = ix.baseline
    out: List[str] = []
    same = 1.0  # % within which two IAEs count as the same

    # The gist first: the mean change of position IAE over the paper's scenarios.
    scen0 = ix.paper_scenarios() or ix.scenarios
    for gs in ix.gain_sets:
        means = {}
        for c in ix.others:
            ps = [_pct(ix.metric(gs, sc, c, IAE), ix.metric(gs, sc, base, IAE)) for sc in scen0]
            ps = [p for p in ps if p is not None]
            if ps:
                means[c] = sum(ps) / len(ps)
        if means:
            best = min(means, key=lambda c: means[c])
            ranking = ", ".join(f"`{c}` {means[c]:+.1f} %" for c in sorted(means, key=lambda c: means[c]))
            out.append(f"- **In short, gain set `{gs}`:** mean change of position IAE vs `{base}` over the "
                       f"{len(scen0)} paper scenarios: {ranking}. " +
                       (f"`{best}` is the best on average." if means[best] < -same else
                        f"No controller beats `{base}` by more than {same:g} % on average."))

    if not ix.others:
        out.append(f"- Only `{base}` ran, so there is nothing to compare it with; add controllers to the config "
                   f"(`controllers: all`).")

    # Best controller per scenario and gain set.
    for gs in ix.gain_sets:
        out.append(f"- **Best tracking (lowest position IAE), gain set `{gs}`:**")
        for sc in ix.scenarios:
            vals = {c: ix.metric(gs, sc, c, IAE) for c in ix.controllers}
            vals = {c: v for c, v in vals.items() if v is not None}
            if not vals:
                continue
            best = min(vals, key=lambda c: vals[c])
            b = vals.get(base)
            if b is None:
                out.append(f"  - {sc}: `{best}` ({vals[best]:.4g} m s).")
            elif best == base:
                runner = min((c for c in vals if c != base), key=lambda c: vals[c], default=None)
                tail = (f"; next is `{runner}`, {_words_pct(_pct(vals[runner], b))}" if runner else "")
                out.append(f"  - {sc}: `{base}` itself ({b:.4g} m s){tail}.")
            else:
                p = _pct(vals[best], b)
                tag = "practically the same as" if p is not None and abs(p) < same else f"{_words_pct(p)} than"
                out.append(f"  - {sc}: `{best}` ({vals[best]:.4g} m s), {tag} `{base}` ({b:.4g} m s).")

    # Where adaptation helps and where it does not.
    for c in ix.others:
        for gs in ix.gain_sets:
            better, worse, equal = [], [], []
            for sc in ix.scenarios:
                p = _pct(ix.metric(gs, sc, c, IAE), ix.metric(gs, sc, base, IAE))
                if p is None:
                    continue
                (equal if abs(p) < same else better if p < 0 else worse).append((sc, p))
            n = len(better) + len(worse) + len(equal)
            if n == 0:
                continue
            parts = []
            if better:
                parts.append("lower in " + ", ".join(f"{s} ({p:+.1f} %)" for s, p in better))
            if worse:
                parts.append("higher in " + ", ".join(f"{s} ({p:+.1f} %)" for s, p in worse))
            if equal:
                parts.append("within 1 % in " + ", ".join(s for s, _ in equal))
            what = "adaptation" if "adaptive" in c else "it"
            if len(better) == n:
                verdict = f"{what} helps in every scenario"
            elif not better and not worse:
                verdict = "no difference that matters (all within 1 %)"
            elif not better:
                verdict = f"{what} helps in none"
            else:
                verdict = f"{what} helps in {len(better)} of {n} scenarios"
            out.append(f"- `{c}` vs `{base}`, gain set `{gs}`: position IAE {'; '.join(parts)} - {verdict}.")

    # Detuned (or any second) gain set vs the first: does adaptation recover what detuning lost?
    if len(ix.gain_sets) >= 2:
        g0, g1 = ix.gain_sets[0], ix.gain_sets[1]
        for sc in ix.scenarios:
            b0, b1 = ix.metric(g0, sc, base, IAE), ix.metric(g1, sc, base, IAE)
            p = _pct(b1, b0)
            if p is None:
                continue
            words = [f"- {sc}: starting from gain set `{g1}` instead of `{g0}` changes `{base}`'s position IAE by "
                     f"{p:+.1f} %"]
            for c in ix.others:
                c1 = ix.metric(g1, sc, c, IAE)
                q = _pct(c1, b1)
                if q is None or c1 is None or b0 is None or b1 is None:
                    continue
                if b1 > b0 and q < 0:
                    recovered = (b1 - c1) / (b1 - b0) * 100.0
                    words.append(f"`{c}` gets {min(recovered, 100.0):.0f} % of that back ({_words_pct(q)})")
                elif q >= 0:
                    words.append(f"`{c}` does not help ({_words_pct(q)} than `{base}`)")
                else:
                    words.append(f"`{c}` is {_words_pct(q)}")
            out.append(words[0] + ("; " + "; ".join(words[1:]) if len(words) > 1 else "") + ".")

    # The paper's claims (Section VI and VII), checked against the numbers.
    out.append("- **The paper's claims, checked** (paper gains unless said otherwise):")
    adaptive = [c for c in ix.others if "adaptive" in c] or ix.others
    g0 = ix.gain_sets[0]
    scen = ix.paper_scenarios() or ix.scenarios
    if not adaptive:
        out.append("  - No adaptive controller ran; the claims about adaptation cannot be checked.")
    for c in adaptive:
        wins = [sc for sc in scen if (_pct(ix.metric(g0, sc, c, IAE), ix.metric(g0, sc, base, IAE)) or 0) < -same]
        claim = ("holds" if len(wins) == len(scen) else "does not hold" if not wins else "holds only partly")
        g_last = ix.gain_sets[-1]
        wins_last = [sc for sc in scen
                     if (_pct(ix.metric(g_last, sc, c, IAE), ix.metric(g_last, sc, base, IAE)) or 0) < -same]
        out.append(f"  - \"Better tracking than fixed-gain back-stepping\" (Figs. 5-31) for `{c}`: {claim} with the "
                   f"paper's gains - lower position IAE (by more than 1 %) in {len(wins)} of {len(scen)} paper "
                   f"scenarios" + (f" ({', '.join(wins)})" if wins else "") +
                   (f"; with gain set `{g_last}` in {len(wins_last)} of {len(scen)}" if g_last != g0 else "") + ".")
        # Zero steady-state error regardless of trajectory and start (conclusion 2).
        tol = 0.01
        steady = {(gs, sc): ix.metric(gs, sc, c, STEADY) for gs in ix.gain_sets for sc in ix.scenarios}
        bad = [f"{sc}/{gs} ({v:.3g} m; `{base}` {_fmt(ix.metric(gs, sc, base, STEADY))} m)"
               for (gs, sc), v in steady.items() if v is not None and v >= tol]
        fixed_ok = all((ix.metric(gs, sc, base, STEADY) or 0) < tol for gs in ix.gain_sets for sc in ix.scenarios)
        if not bad:
            out.append(f"  - \"Zero tracking error regardless of trajectory and initial position\" for `{c}`: holds "
                       f"to within {tol * 100:.0f} cm steady-state RMS (last 20 %) in every run" +
                       (f", but `{base}` does so too, so it is not an advantage of adaptation." if fixed_ok else "."))
        else:
            out.append(f"  - \"Zero tracking error regardless of trajectory and initial position\" for `{c}`: does "
                       f"not hold everywhere - steady-state RMS ≥ {tol * 100:.0f} cm in " + ", ".join(bad) + ".")
        # Reach time (conclusion 3).
        faster, slower = [], []
        for sc in scen:
            rc, rb = ix.metric(g0, sc, c, REACH), ix.metric(g0, sc, base, REACH)
            if rc is not None and (rb is None or rc < rb - 1e-9):
                faster.append(sc)
            elif rb is not None and (rc is None or rc > rb + 1e-9):
                slower.append(sc)
        out.append(f"  - \"Small reach time\" for `{c}`: reaches the 5 cm band sooner than `{base}` in "
                   f"{len(faster)} of {len(scen)} scenarios" + (f" ({', '.join(faster)})" if faster else "") +
                   (f", later in {', '.join(slower)}" if slower else "") + ".")
        # Smoothness (conclusion 4).
        smooth = [(sc, _pct(ix.metric(g0, sc, c, SMOOTH), ix.metric(g0, sc, base, SMOOTH))) for sc in scen]
        smooth = [(sc, p) for sc, p in smooth if p is not None]
        if smooth:
            smoother = [sc for sc, p in smooth if p < -same]
            out.append(f"  - \"Smooth robot trajectory\" for `{c}` (∫ω̇² dt): smoother than `{base}` in "
                       f"{len(smoother)} of {len(smooth)} scenarios; changes " +
                       ", ".join(f"{sc} {p:+.0f} %" for sc, p in smooth) + ".")
        # Torques within the actuator range (conclusion 5).
        over = []
        for gs in ix.gain_sets:
            for sc in ix.scenarios:
                sat = ix.metric(gs, sc, c, SATURATED)
                if sat is not None and sat > 0:
                    over.append(f"{sc}/{gs} ({sat * 100:.1f} % of the time)")
        lim = ix.settings(scen[0], g0).get("wheel_pd", {}).get("torque_max")
        out.append(f"  - \"Torques within the actuators' range\" for `{c}`: " +
                   ("holds: no period saturated" + (f" (limit {lim:g} N m)" if lim else "") if not over else
                    "saturates in " + ", ".join(over) + (f" (limit {lim:g} N m)" if lim else "")) + ".")
        # Gains settle when the error vanishes (Section VI, linear).
        moving = []
        for gs in ix.gain_sets:
            for sc in ix.scenarios:
                r = ix.runs.get((gs, sc, c))
                if not r:
                    continue
                for k, g in (r.get("gains") or {}).items():
                    span = max(abs(g["max"] - g["min"]), 1e-12)
                    if g.get("late_spread", 0.0) > 0.05 * span and g["max"] != g["min"]:
                        moving.append(f"{k} in {sc}/{gs}")
        out.append(f"  - \"The gains become constant when the error becomes zero\" for `{c}`: " +
                   ("holds: over the last 20 % of every run each gain moves by less than 5 % of its range." if not moving
                    else "not everywhere - still moving over the last 20 % of the run: " + ", ".join(moving) + "."))
    return out


def _settings(ix: _Index) -> List[str]:
    out: List[str] = []
    first = None
    for sc in ix.scenarios:
        s = ix.settings(sc, ix.gain_sets[0])
        if s:
            first = s
            break
    if not first:
        return out
    r = first["robot"]
    out.append("**Robot (the controller's nominal model)**: " + ", ".join(
        f"{k} = {v:g}" for k, v in r.items()) + " (SI units: kg, kg m², m).")
    out.append("")
    rows = []
    for sc in ix.scenarios:
        for gs in ix.gain_sets:
            s = ix.settings(sc, gs)
            if not s:
                continue
            g = s["gains"]
            plant = "nominal" if s["plant_robot"] == s["robot"] else "differs: " + ", ".join(
                f"{k} {v:g}" for k, v in s["plant_robot"].items() if s["robot"].get(k) != v)
            if s.get("plant_friction_viscous"):
                plant += f"; friction b_w {s['plant_friction_viscous']:g} N m s/rad"
            d = s.get("plant_disturbance", {})
            if any(d.get("bias", [])) or any(d.get("amplitude", [])):
                plant += (f"; disturbance bias {d['bias']} N m, amplitude {d['amplitude']} N m at "
                          f"{d['frequency']:g} Hz")
            rows.append([sc, f"`{gs}`", s["trajectory"], f"{s['duration_s']:g}", f"{s['control_period_s']:g}",
                         str(s["substeps"]), str([round(x, 4) for x in s["initial_pose"]]),
                         f"{g['k_x']:g}, {g['k_y']:g}, {g['k_theta']:g}", plant])
    out += _table(["scenario", "gain set", "trajectory", "T_run [s]", "T [s]", "RK4 substeps", "start [x, y, θ]",
                   "K_x, K_y, K_θ", "plant"], rows, align_left=3, left=[8])
    out.append("")

    def same_everywhere(key: str) -> Tuple[bool, Dict[str, Any]]:
        per = {sc: ix.settings(sc, ix.gain_sets[0]).get(key) for sc in ix.scenarios}
        per = {sc: v for sc, v in per.items() if v is not None}
        values = list(per.values())
        return all(v == values[0] for v in values), per

    def limits_text(lim: Dict[str, Any]) -> str:
        return (f"|v_c| ≤ {lim['v_max']:g} m/s, |ω_c| ≤ {lim['omega_max']:g} rad/s, "
                f"|v̇_c| ≤ {lim['accel_max']:g} m/s², |ω̇_c| ≤ {lim['alpha_max']:g} rad/s²")

    def pd_text(pd: Dict[str, Any]) -> str:
        return (f"K_P = {pd['kp']} N m s/rad, K_D = {pd['kd']} N m s²/rad, derivative filter "
                f"{pd['derivative_filter']:g} s, |τ| ≤ {pd['torque_max']:g} N m, curvature keeping "
                f"{'on' if pd['curvature_keeping'] else 'off'}")

    def tuner_text(a: Dict[str, Any]) -> str:
        return ", ".join(f"{k} = {v}" for k, v in a.items())

    for key, title, text in (("limits", "Command limits", limits_text), ("wheel_pd", "Wheel PD loop", pd_text),
                             ("adaptive", "Gain tuner (adaptive controllers)", tuner_text)):
        equal, per = same_everywhere(key)
        if not per:
            continue
        if equal:
            out.append(f"**{title}** (every scenario): {text(next(iter(per.values())))}.")
        else:
            out.append(f"**{title}**:")
            out.append("")
            out += [f"- {sc}: {text(v)}" for sc, v in per.items()]
        out.append("")
    if first.get("adaptive"):
        out.append("The gain tuner's cost_weights are γx, γy, γθ of J = ½ eᵀ Γ e; its vectors are [K_x, K_y, K_θ]; "
                   "nn_learning_rate is the rate adaptive-nn uses instead of learning_rate. The controllers' other "
                   "settings (direct model, computed torque) are in the scenario files and the core's defaults.")
        out.append("")
    return out


def render_report(summary: Dict[str, Any]) -> str:
    """The comparison's summary (summary.json's content) as the Markdown of report.md."""
    ix = _Index(summary)
    n_runs = len(summary["runs"])
    lines: List[str] = [f"# {summary.get('title', 'Controller comparison')}", ""]
    lines.append(f"{n_runs} closed-loop runs: {len(ix.scenarios)} scenarios × {len(ix.controllers)} controllers "
                 f"({', '.join('`' + c + '`' for c in ix.controllers)}) × {len(ix.gain_sets)} gain sets "
                 f"({', '.join('`' + g + '`' for g in ix.gain_sets)}), simulated by the C++ core in double precision. "
                 f"Generated by `python -m backstep compare {os.path.relpath(summary['config'])}` in "
                 f"{summary.get('seconds', 0):.1f} s; all metrics also in [summary.json](summary.json).")
    lines.append("")
    gs_desc = []
    for gs, ov in summary["gain_sets"].items():
        gs_desc.append(f"`{gs}`: " + (", ".join(f"`{o}`" for o in ov) if ov else "the scenario's own gains"))
    lines.append("Gain sets: " + "; ".join(gs_desc) + ".")
    if summary.get("overrides"):
        lines.append("")
        lines.append("Applied to every run: " + ", ".join(f"`{o}`" for o in summary["overrides"]) + ".")
    lines.append("")

    lines.append("## Summary")
    lines.append("")
    if summary.get("summary_figure"):
        lines.append(f"![position IAE per scenario and controller]({summary['summary_figure']})")
        lines.append("")
    lines += _summary_tables(ix)

    lines.append("## Findings")
    lines.append("")
    lines += findings(summary)
    lines.append("")
    from .report_peers import peer_section

    lines += peer_section(summary)
    from .report_motions import motions_section

    lines += motions_section(summary)
    from .generalisation import report_section

    lines += report_section(summary.get("benchmark") or {})

    for sc in ix.scenarios:
        lines.append(f"## Scenario `{sc}`" + (" (beyond the paper)" if sc in ix.extra else ""))
        lines.append("")
        for gs in ix.gain_sets:
            lines.append(f"### `{sc}`, gain set `{gs}`")
            lines.append("")
            any_run = next((ix.runs[(gs, sc, c)] for c in ix.controllers if (gs, sc, c) in ix.runs), None)
            figs = (any_run or {}).get("figures") or {}
            if figs:
                names = {"fig1_path": "x–y path", "fig2_states": "x, y, θ", "fig3_errors": "e_x, e_y, e_θ",
                         "fig4_velocities": "v, ω", "fig5_velocity_errors": "e_v, e_ω",
                         "fig6_torques": "τ_R, τ_L", "fig7_gains": "K_x, K_y, K_θ"}
                lines.append("Figures: " + " · ".join(f"[{i + 1} {names.get(k, k)}]({v})"
                                                      for i, (k, v) in enumerate(figs.items())))
                lines.append("")
                if "fig1_path" in figs:
                    lines.append(f"![x–y path, {sc}, {gs}]({figs['fig1_path']})")
                    lines.append("")
            lines += _metrics_table(ix, gs, sc)
            lines.append("")
            lines.append("Gains over the run:")
            lines.append("")
            lines += _gains_table(ix, gs, sc)
            lines.append("")

    if summary.get("mujoco"):
        from .mujoco.report import render_section

        lines += render_section(summary)
    lines.append("## Settings")
    lines.append("")
    lines += _settings(ix)
    lines.append("")
    lines.append("## How the metrics are defined")
    lines.append("")
    lines.append("docs/theory.md section 12, computed by the C++ core (metrics.hpp) per control period T: position error "
                 "e_pos = √(e_x² + e_y²); IAE = ∫ e_pos dt, ISE = ∫ e_pos² dt, RMS and max of e_pos; steady-state "
                 "RMS over the last 20 % of the run; heading IAE = ∫ |e_θ| dt; reach time = first time after which "
                 "e_pos stays below 0.05 m (\"never\" if it does not); ∫ ω̇² dt of the robot (smoothness); control "
                 "effort ∫ (τ_R² + τ_L²) dt; max |τ|; saturated = share of periods with a wheel torque at its "
                 "limit.")
    lines.append("")
    return "\n".join(lines)


def write_report(summary: Dict[str, Any], path: str) -> None:
    """render_report(summary) into the file at path."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(render_report(summary))
