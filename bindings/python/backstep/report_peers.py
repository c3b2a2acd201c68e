"""The report's section on the peers: back-stepping against pure pursuit and the NMPC.

The controllers users pick instead of back-stepping, run on the same plant,
scenarios, limits and metrics: ``pure-pursuit`` (Regulated Pure Pursuit, a
geometric law) and ``nmpc`` (a nonlinear MPC, CasADi/IPOPT). Neither uses
the back-stepping gains, so a gain set changes only the back-stepping
family's numbers. Every number here is one the comparison measured; this
module only compares and words them.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

__all__ = ["BACKSTEPPING", "PEERS", "METRIC_TABLES", "metric_table", "peer_section"]

#: The back-stepping family: Kanayama's law with fixed, adapted or torque-level loops.
BACKSTEPPING = ("fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque")
#: The peers and the family each stands for.
PEERS = {"pure-pursuit": "a geometric law, Regulated Pure Pursuit", "nmpc": "optimisation, a nonlinear MPC"}
ADAPTIVE = ("adaptive-exact", "adaptive-nn")

IAE = "position_iae_m_s"
STEADY = "position_steady_state_rms_m"
SMOOTH = "angular_acceleration_integral_rad2_s3"
TORQUE = "torque_max_n_m"


def _num(v: Any) -> Optional[float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v)):
        return float(v)
    return None


def _g(v: Optional[float]) -> str:
    return "–" if v is None else f"{v:.4g}"


class _Runs:
    def __init__(self, summary: Dict[str, Any]):
        self.controllers: List[str] = list(summary["controllers"])
        self.gain_sets: List[str] = list(summary["gain_sets"])
        self.scenarios: List[str] = [s["name"] for s in summary["scenarios"]]
        self.extra = {s["name"] for s in summary["scenarios"] if s.get("extra")}
        self.runs = {(r["gain_set"], r["scenario"], r["controller"]): r for r in summary["runs"]}

    def m(self, gs: str, sc: str, c: str, key: str) -> Optional[float]:
        r = self.runs.get((gs, sc, c))
        return _num(r["metrics"].get(key)) if r else None

    def best(self, gs: str, sc: str, names: Sequence[str], key: str = IAE) -> Tuple[Optional[str], Optional[float]]:
        vals = {c: self.m(gs, sc, c, key) for c in names if c in self.controllers}
        vals = {c: v for c, v in vals.items() if v is not None}
        if not vals:
            return None, None
        c = min(vals, key=lambda k: vals[k])
        return c, vals[c]


def _pct(a: Optional[float], b: Optional[float]) -> Optional[float]:
    if a is None or b is None or b == 0:
        return None
    return (a - b) / abs(b) * 100.0


def _iae_table(rx: _Runs, peers: List[str]) -> List[str]:
    bs = [c for c in BACKSTEPPING if c in rx.controllers]
    header = ["scenario"]
    for gs in rx.gain_sets:
        header += [f"`fixed` ({gs})", f"best back-stepping ({gs})"]
    header += [f"`{p}`" for p in peers]
    rows = []
    for sc in rx.scenarios:
        cells = [sc + (" (extra)" if sc in rx.extra else "")]
        for gs in rx.gain_sets:
            c, v = rx.best(gs, sc, bs)
            cells += [_g(rx.m(gs, sc, "fixed", IAE)), f"{_g(v)} (`{c}`)" if c else "–"]
        g0 = rx.gain_sets[0]
        cells += [_g(rx.m(g0, sc, p, IAE)) for p in peers]
        rows.append(cells)
    out = ["| " + " | ".join(header) + " |", "|:---|" + "---:|" * (len(header) - 1)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


#: The issue's four metrics, each as one table of every controller.
METRIC_TABLES = ((IAE, "Position IAE [m s]"), (STEADY, "Steady-state position RMS (last 20 % of the run) [m]"),
                 (SMOOTH, "∫ω̇² dt [rad²/s³]"), (TORQUE, "Max \\|τ\\| [N m]"))


def metric_table(rx: _Runs, key: str) -> List[str]:
    """One metric, every controller: a row per scenario and gain set (the peers' numbers repeat)."""
    header = ["scenario", "gains"] + [f"`{c}`" for c in rx.controllers]
    out = ["| " + " | ".join(header) + " |", "|:---|:---|" + "---:|" * len(rx.controllers)]
    for sc in rx.scenarios:
        for gs in rx.gain_sets:
            cells = [sc + (" (extra)" if sc in rx.extra else ""), gs]
            cells += [_g(rx.m(gs, sc, c, key)) for c in rx.controllers]
            out.append("| " + " | ".join(cells) + " |")
    return out


def _metric_tables(rx: _Runs) -> List[str]:
    out: List[str] = []
    for key, title in METRIC_TABLES[1:]:
        out += [title + ", every controller:", ""] + metric_table(rx, key) + [""]
    return out[:-1]


def _solver_table(rx: _Runs) -> List[str]:
    g0 = rx.gain_sets[0]
    rows = []
    for sc in rx.scenarios:
        r = rx.runs.get((g0, sc, "nmpc"))
        s = (r or {}).get("solver")
        if not s:
            continue
        med, worst = s.get("solve_time_median_s"), s.get("solve_time_worst_s")
        rows.append([sc, str(s["solves"]), str(s["failures"]), str(s["held_periods"]),
                     _g(s.get("iterations_median")), str(s.get("iterations_max")),
                     "–" if med is None else f"{med * 1e3:.2f}", "–" if worst is None else f"{worst * 1e3:.2f}"])
    if not rows:
        return []
    out = [f"The NMPC's solves (gain set `{g0}`; wall time of each IPOPT call in this run, so on a busy machine "
           "an upper bound; `make bench-peers` measures them with the machine quiet):", "",
           "| scenario | solves | failed | held periods | iterations (median) | iterations (max) | "
           "solve median [ms] | solve worst [ms] |", "|:---|---:|---:|---:|---:|---:|---:|---:|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _findings(rx: _Runs, peers: List[str]) -> List[str]:
    bs = [c for c in BACKSTEPPING if c in rx.controllers]
    adaptive = [c for c in ADAPTIVE if c in rx.controllers]
    g0, g_last = rx.gain_sets[0], rx.gain_sets[-1]
    paper = [sc for sc in rx.scenarios if sc not in rx.extra] or rx.scenarios
    out: List[str] = []

    # Who wins where (lowest position IAE; back-stepping with its best gain set's numbers kept apart).
    for gs in rx.gain_sets:
        wins: Dict[str, List[str]] = {}
        for sc in rx.scenarios:
            families = {"back-stepping": rx.best(gs, sc, bs)}
            for p in peers:
                families[f"`{p}`"] = (p, rx.m(g0, sc, p, IAE))
            families = {k: v for k, v in families.items() if v[1] is not None}
            if not families:
                continue
            win = min(families, key=lambda k: families[k][1])
            name, v = families[win]
            label = f"{sc} (`{name}` {v:.4g} m s)" if win == "back-stepping" else f"{sc} ({v:.4g} m s)"
            wins.setdefault(win, []).append(label)
        if wins:
            out.append(f"- **Lowest position IAE, back-stepping with gain set `{gs}`:** " +
                       "; ".join(f"{k} in {', '.join(v)}" for k, v in wins.items()) + ".")

    # Each peer against fixed and adaptive back-stepping, with good and bad gains.
    for p in peers:
        for gs in rx.gain_sets:
            parts = []
            for c in ["fixed"] + adaptive:
                ps = [_pct(rx.m(g0, sc, p, IAE), rx.m(gs, sc, c, IAE)) for sc in paper]
                ps = [x for x in ps if x is not None]
                if not ps:
                    continue
                lower = sum(1 for x in ps if x < -1.0)
                parts.append(f"`{c}`: {p} lower in {lower} of {len(ps)} (IAE {min(ps):+.0f} % to {max(ps):+.0f} %)")
            if parts:
                out.append(f"- `{p}` against back-stepping with gain set `{gs}`, position IAE over the "
                           f"{len(paper)} paper scenarios: " + "; ".join(parts) + ".")

    # What adaptation buys: from bad gains, how much of the gap to each peer the adaptive controllers close.
    if len(rx.gain_sets) >= 2 and adaptive:
        for p in peers:
            words = []
            for sc in paper:
                fixed_bad = rx.m(g_last, sc, "fixed", IAE)
                peer = rx.m(g0, sc, p, IAE)
                a_name, a_bad = rx.best(g_last, sc, adaptive)
                if fixed_bad is None or peer is None or a_bad is None:
                    continue
                state = ("beats" if a_bad < peer * 0.99 else "matches" if a_bad <= peer * 1.01 else "trails")
                words.append(f"{sc}: `fixed` {fixed_bad:.3g} → `{a_name}` {a_bad:.3g} m s, which {state} "
                             f"`{p}` ({peer:.3g})")
            if words:
                out.append(f"- **What adaptation buys against `{p}`** (gain set `{g_last}`): " + "; ".join(words) + ".")

    # Steady state, smoothness and torque of the peers against fixed back-stepping.
    for p in peers:
        steady = [(sc, rx.m(g0, sc, p, STEADY), rx.m(g0, sc, "fixed", STEADY)) for sc in rx.scenarios]
        steady = [(sc, a, b) for sc, a, b in steady if a is not None and b is not None]
        smooth = [(sc, _pct(rx.m(g0, sc, p, SMOOTH), rx.m(g0, sc, "fixed", SMOOTH))) for sc in rx.scenarios]
        smooth = [(sc, x) for sc, x in smooth if x is not None]
        torque = [rx.m(g0, sc, p, TORQUE) for sc in rx.scenarios]
        torque = [t for t in torque if t is not None]
        if steady:
            out.append(f"- `{p}`: steady-state RMS " + ", ".join(f"{sc} {a:.2g} m (`fixed` {b:.2g})" for sc, a, b in
                                                               steady) +
                       (f"; ∫ω̇² dt vs `fixed` " + ", ".join(f"{sc} {x:+.0f} %" for sc, x in smooth) if smooth else "") +
                       (f"; max |τ| up to {max(torque):.3g} N m." if torque else "."))
    return out


def peer_section(summary: Dict[str, Any]) -> List[str]:
    """'## Back-stepping against the peers': tables and findings; empty when no peer ran."""
    rx = _Runs(summary)
    peers = [p for p in PEERS if p in rx.controllers]
    if not peers:
        return []
    out = ["## Back-stepping against the controllers users pick instead", ""]
    out.append("The same plant, scenarios, limits, wheel loop and metrics for " +
               ", ".join(f"`{p}` ({PEERS[p]})" for p in peers) +
               ". They do not use the back-stepping gains: their numbers are the same in every gain set.")
    out.append("")
    out.append("Position IAE [m s]:")
    out.append("")
    out += _iae_table(rx, peers)
    out.append("")
    out += _metric_tables(rx)
    out.append("")
    out += _findings(rx, peers)
    out.append("")
    solver = _solver_table(rx)
    if solver:
        out += solver
        out.append("")
    return out
