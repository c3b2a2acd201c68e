"""Do the adaptive controllers generalise beyond the paper's four paths?

``python -m backstep generalisation --out out/generalisation``
(``make generalisation``) runs fixed, adaptive-exact and adaptive-nn on
every scenario of ``config/benchmark/`` (written by
``tools/make-benchmark-paths.py``: figure-eights, circles, S-curves and
lane changes, stop-and-go lines, random splines) and on the paper's four,
from the paper's gains and from detuned ones (K_y 5, K_theta 2), and writes
``report.md`` and ``summary.json``. The cut is 1 - IAE_adaptive / IAE_fixed
(position IAE from the same gains). Families are split into a design set
and a held-out set (each benchmark file's ``# held_out:`` line): a change
made while looking at the design set must hold on the held-out one.
Every run is ``backstep.simulate`` with overrides; nothing is computed here
but the ratios.
"""

from __future__ import annotations

import glob
import os
import re
from typing import Any, Dict, List, Optional, Sequence

from ._study import write_study
from ._yaml import override_strings

__all__ = ["CONTROLLERS", "GAIN_SETS", "NORMALISED", "PAPER_SCENARIOS", "VARIANTS", "benchmark_files",
           "benchmark_scenarios", "cuts", "describe_variants", "family_tables", "report_section", "run_study",
           "sensitivity_lines", "sensitivity_study", "write_report"]

CONTROLLERS = ("fixed", "adaptive-exact", "adaptive-nn")
GAIN_SETS = {"paper": {}, "detuned": {"controller.gains.k_y": 5.0, "controller.gains.k_theta": 2.0}}
PAPER_SCENARIOS = ("linear", "sinusoidal", "rectangular", "circular")

#: The normalised step (gain_tuner.hpp, controller.adaptive.normalisation:
#: cost): G scaled to the kinematic one's size, the gradient divided by
#: eps^2 + |e|^2. One set of rates for both adaptive controllers and every path.
NORMALISED = {"controller.adaptive.normalisation": "cost", "controller.adaptive.normalisation_scale": 0.5,
              "controller.adaptive.learning_rate.k_y": 500.0, "controller.adaptive.learning_rate.k_theta": 10.0,
              "controller.adaptive_nn.learning_rate.k_y": 500.0, "controller.adaptive_nn.learning_rate.k_theta": 10.0}

#: The tuner's settings the study compares: today's defaults and the normalised step.
VARIANTS = {"default": {}, "normalised": NORMALISED}


def _family(path: str) -> Dict[str, Any]:
    """The family and held-out flag from a benchmark file's comment lines."""
    family, held_out = None, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"#\s*family:\s*(\S+)", line)
            if m:
                family = m.group(1)
            m = re.match(r"#\s*held_out:\s*(true|false)", line)
            if m:
                held_out = m.group(1) == "true"
    if family is None or held_out is None:
        raise ValueError(f"{path}: expected '# family: NAME' and '# held_out: true|false' comment lines")
    return {"family": family, "held_out": held_out}


def benchmark_files(directory: str) -> List[Dict[str, Any]]:
    """Every scenario file of a benchmark directory (path, name, family, held_out), sorted by name."""
    out = []
    for path in sorted(glob.glob(os.path.join(directory, "*.yaml"))):
        out.append({"path": path, "name": os.path.splitext(os.path.basename(path))[0], **_family(path)})
    return out


def benchmark_scenarios(config_dir: str = "config") -> List[Dict[str, Any]]:
    """Every benchmark scenario (path, name, family, held_out), then the paper's four (family 'paper')."""
    out = benchmark_files(os.path.join(config_dir, "benchmark"))
    for name in PAPER_SCENARIOS:
        out.append({"path": os.path.join(config_dir, "scenarios", name + ".yaml"), "name": name,
                    "family": "paper", "held_out": False})
    return out


def run_study(config_dir: str = "config", scenarios: Optional[Sequence[Dict[str, Any]]] = None,
              variants: Optional[Dict[str, Dict[str, Any]]] = None, echo=None,
              base_overrides: Sequence[str] = ()) -> List[Dict[str, Any]]:
    """One dict per scenario x gain set x (fixed, and each variant x adaptive controller):
    IAE, the final gains, faults. fixed reads none of the tuner's keys: it runs once.
    ``base_overrides`` ("key=value", as the CLI's --set) apply to every run, before the gain set's."""
    import numpy as np

    from .simulate import simulate

    variants = VARIANTS if variants is None else variants
    runs = [("fixed", None, {})] + [(c, v, o) for v, o in variants.items() for c in CONTROLLERS if c != "fixed"]
    rows = []
    for sc in scenarios if scenarios is not None else benchmark_scenarios(config_dir):
        for gains, gain_overrides in GAIN_SETS.items():
            for controller, variant, tuner in runs:
                r = simulate(sc["path"], controller,
                             list(base_overrides) + override_strings({**gain_overrides, **tuner}))
                log = r.log
                rows.append({"scenario": sc["name"], "family": sc["family"], "held_out": sc["held_out"],
                             "gains": gains, "controller": controller, "variant": variant,
                             "iae": r.metrics["position_iae_m_s"], "faults": r.faults,
                             "finite": bool(np.isfinite(log["tau_r"]).all() and np.isfinite(log["tau_l"]).all()),
                             "final_gains": [float(log["k_x"][-1]), float(log["k_y"][-1]),
                                             float(log["k_theta"][-1])]})
        if echo:
            echo(f"generalisation: {sc['name']} done")
    return rows


def cuts(rows: List[Dict[str, Any]]) -> Dict[tuple, float]:
    """(scenario, gains, variant, controller) -> 1 - IAE / IAE_fixed."""
    fixed = {(r["scenario"], r["gains"]): r["iae"] for r in rows if r["controller"] == "fixed"}
    return {(r["scenario"], r["gains"], r["variant"], r["controller"]): 1 - r["iae"] / fixed[(r["scenario"], r["gains"])]
            for r in rows if r["controller"] != "fixed"}


def _mean(values: List[float]) -> float:
    return sum(values) / len(values) if values else float("nan")


def family_tables(rows: List[Dict[str, Any]], heading: str = "##") -> List[str]:
    """Markdown: the cut per family and set from each gain set, then every scenario from the detuned gains."""
    c = cuts(rows)
    columns = list(dict.fromkeys((v, a) for (_, _, v, a) in c))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    info = {r["scenario"]: r for r in rows}
    families = list(dict.fromkeys(r["family"] for r in rows))
    gain_sets = list(dict.fromkeys(r["gains"] for r in rows))
    head = " | ".join(f"{a} ({v})" for v, a in columns)
    lines: List[str] = []
    for gains in gain_sets:
        lines += [f"{heading} By family, from the {gains} gains", "", "| family | set | runs | " + head + " |",
                  "|---|---|---|" + "---|" * len(columns)]

        def row(label: str, members: List[str], kind: str) -> str:
            cells = [f"{100 * _mean([c[(s, gains, v, a)] for s in members]):.1f} %" for v, a in columns]
            return f"| {label} | {kind} | {len(members)} | " + " | ".join(cells) + " |"

        for fam in families:
            members = [s for s in scenarios if info[s]["family"] == fam]
            kind = "paper" if fam == "paper" else ("held out" if info[members[0]]["held_out"] else "design")
            lines.append(row(fam, members, kind))
        for label, keep in (("**design set**", lambda s: info[s]["family"] != "paper" and not info[s]["held_out"]),
                            ("**held-out set**", lambda s: info[s]["held_out"]),
                            ("**whole benchmark set**", lambda s: info[s]["family"] != "paper"),
                            ("**the paper's four**", lambda s: info[s]["family"] == "paper")):
            members = [s for s in scenarios if keep(s)]
            if members:
                lines.append(row(label, members, ""))
        lines.append("")
    if "detuned" in gain_sets:
        by = {(r["scenario"], r["gains"], r["variant"], r["controller"]): r for r in rows}
        lines += [f"{heading} Every scenario, from the detuned gains", "",
                  "| scenario | family | fixed IAE [m s] | " + head + " |", "|---|---|---|" + "---|" * len(columns)]
        for s in scenarios:
            cells = [f"{100 * c[(s, 'detuned', v, a)]:.1f} %" for v, a in columns]
            lines.append(f"| {s} | {info[s]['family']} | {by[(s, 'detuned', None, 'fixed')]['iae']:.3f} | " +
                         " | ".join(cells) + " |")
        lines.append("")
    bad = [r for r in rows if not r["finite"] or r["faults"]]
    lines += [f"Runs with a fault or a non-finite torque: {len(bad)} of {len(rows)}.", ""]
    return lines


def describe_variants() -> List[str]:
    """Markdown: what the cut and the two variants are."""
    return ["Position IAE cut against the fixed controller from the same gains, 1 - IAE / IAE_fixed "
            "(positive: adaptation helps).",
            "Variants: `default` is the tuner as the paper's comparison runs it; `normalised` is",
            "`controller.adaptive.normalisation: cost` with one set of rates for both controllers:",
            "`" + ", ".join(f"{k}={v}" for k, v in NORMALISED.items()) + "`."]


def write_report(rows: List[Dict[str, Any]], out_dir: str, sensitivity: Optional[Dict[str, Any]] = None) -> str:
    """report.md and summary.json in out_dir (with sensitivity_study's result when given); returns the report's path."""
    lines = ["# Beyond the paper's four paths: do the adaptive controllers generalise?", ""]
    lines += describe_variants()
    lines += ["Generated by `python -m backstep generalisation` (`make generalisation`).", ""]
    lines += family_tables(rows)
    lines += sensitivity_lines(sensitivity)
    return write_study(out_dir, rows, lines)


#: The path of the sensitivity figure: the tight circle, where the paper's step
#: left adaptive-nn furthest behind adaptive-exact.
SENSITIVITY_SCENARIO = "circle_r0_5_ccw"


def sensitivity_study(directory: str, out_dir: Optional[str] = None,
                      base_overrides: Sequence[str] = ()) -> Optional[Dict[str, Any]]:
    """The learnt sensitivity against the plant's on SENSITIVITY_SCENARIO from the detuned gains
    (backstep.sensitivity), before and after the normalised step, with adaptive-exact's kinematic G;
    the figure into out_dir/sensitivity.png when out_dir is given. None if the directory lacks the path."""
    from . import sensitivity

    path = os.path.join(directory, SENSITIVITY_SCENARIO + ".yaml")
    if not os.path.isfile(path):
        return None
    res = sensitivity.study(path, GAIN_SETS["detuned"], NORMALISED, base_overrides)
    exact = sensitivity.trace(path, "adaptive-exact", list(base_overrides) + override_strings(GAIN_SETS["detuned"]))
    res["summary"]["adaptive-exact, kinematic G"] = sensitivity.summarise(exact, False)
    figure = None
    if out_dir:
        figure = "sensitivity.png"
        sensitivity.sensitivity_figure(res["runs"], f"{SENSITIVITY_SCENARIO}, adaptive-nn from the detuned gains: "
                                       "the G its tuner uses against the plant's", os.path.join(out_dir, figure))
    return {"scenario": SENSITIVITY_SCENARIO, "summary": res["summary"], "figure": figure}


def sensitivity_lines(result: Optional[Dict[str, Any]], heading: str = "##") -> List[str]:
    """Markdown of sensitivity_study's result: the figure and the medians."""
    if not result:
        return []
    lines = [f"{heading} The learnt sensitivity against the plant's", "",
             f"On `{result['scenario']}` from the detuned gains, period by period after the first 2 s: the G = "
             "T_e ∂Δq/∂[v_c, ω_c] each tuner step used, against the plant's own G_cl at the same state and command "
             "(central differences of one period through the wheel loop and the dynamics, "
             "`backstep.sensitivity`). Before: the network's G as the paper's step uses it; after: the same "
             "network's G as the normalised step uses it, scaled to the kinematic G's size √2 T (only its "
             "direction counts). Medians of the ratio of two entries and of the cosine between the two G.", ""]
    if result.get("figure"):
        lines += [f"![learnt against true sensitivity]({result['figure']})", ""]
    lines += ["| G used by | ∂Δx/∂v_c over the plant's | ∂Δθ/∂ω_c over the plant's | cos ∠(G, G_cl) |",
              "|---|---|---|---|"]
    for label, m in result["summary"].items():
        lines.append(f"| {label} | {m['ratio_x_v']:.2f} | {m['ratio_theta_omega']:.2f} | {m['cosine']:.3f} |")
    return lines + [""]


def report_section(benchmark: Dict[str, Any]) -> List[str]:
    """The comparison report's section on the benchmark paths (compare's ``benchmark:`` key); [] without it."""
    if not benchmark:
        return []
    rows = benchmark["rows"]
    n_paths = len({r["scenario"] for r in rows if r["family"] != "paper"})
    families = list(dict.fromkeys(r["family"] for r in rows if r["family"] != "paper"))
    lines = ["## Beyond the paper's four paths", "",
             f"The adaptive controllers on {n_paths} paths of `{benchmark['dir']}` in {len(families)} families "
             f"({', '.join(families)}) and on the comparison's paper scenarios, fixed against adaptive-exact and "
             f"adaptive-nn, from the paper's gains and from detuned ones (K_y 5, K_θ 2): {len(rows)} runs. The design "
             "set is what the normalised step was designed on; the held-out set was not looked at while designing it.",
             ""]
    lines += describe_variants()
    lines += ["The same study alone: `make generalisation`.", ""]
    return lines + family_tables(rows, "###") + sensitivity_lines(benchmark.get("sensitivity"), "###")


def main(out_dir: str, config_dir: str = "config") -> int:
    rows = run_study(config_dir, echo=lambda s: print(s, flush=True))
    os.makedirs(out_dir, exist_ok=True)
    path = write_report(rows, out_dir, sensitivity_study(os.path.join(config_dir, "benchmark"), out_dir))
    print(f"generalisation: {len(rows)} runs -> {path}")
    return 0 if all(r["finite"] and not r["faults"] for r in rows) else 1
