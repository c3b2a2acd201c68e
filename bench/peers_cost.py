#!/usr/bin/env python3
"""The cost of one control step of every controller, side by side (make bench-peers).

    python bench/peers_cost.py --steps out/bench/peers-steps.json --config config/paper.yaml --out out/bench/peers

The C++ steps (Controller::step, double, the recorded circular sequence:
the back-stepping family, computed torque and pure pursuit) come from the
Google Benchmark JSON given (median CPU time over its repetitions). The
NMPC's are its IPOPT solves (time.perf_counter around each) over full runs
of the comparison's scenarios, measured right after in this process. Each
row gives the time of one step (for the NMPC: the median and the worst
solve) and the largest control rate it holds, 1 / time. The NMPC re-solves
every controller.nmpc.step (50 ms by default), so it needs its solve to fit
in that period, not in the 10 ms control period; its row says both.

Writes PREFIX.json and PREFIX.md, prints the table.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np


def cpp_steps(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        if not name.startswith("Controller/double/"):
            continue
        rows[name.split("/", 2)[2]] = b["cpu_time"] * scale[b.get("time_unit", "ns")]
    return data.get("context", {}), rows


def nmpc_solves(config_path):
    import backstep
    from backstep.compare import load_comparison

    cfg = load_comparison(config_path)
    times, per_scenario = [], {}
    loop_seconds, periods = 0.0, 0
    for sc in cfg.scenarios:
        t0 = time.perf_counter()
        r = backstep.simulate(sc.path, "nmpc")
        loop_seconds += time.perf_counter() - t0
        periods += r.log.rows
        times.append(r.solve_seconds)
        per_scenario[r.scenario] = r.solver
    secs = np.concatenate(times)
    step = backstep.load_scenario(cfg.scenarios[0].path).controller.nmpc.step
    return secs, per_scenario, loop_seconds, periods, step


def rate(ns):
    hz = 1e9 / ns
    return f"{hz / 1e6:.2f} MHz" if hz >= 1e6 else f"{hz / 1e3:.1f} kHz" if hz >= 1e3 else f"{hz:.0f} Hz"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", required=True, help="Google Benchmark JSON with Controller/double/* rows")
    ap.add_argument("--config", required=True, help="comparison config whose scenarios the NMPC runs")
    ap.add_argument("--out", required=True, help="output prefix (PREFIX.json, PREFIX.md)")
    args = ap.parse_args(argv)

    ctx, steps = cpp_steps(args.steps)
    secs, per_scenario, loop_seconds, periods, step = nmpc_solves(args.config)
    med, worst, p99 = float(np.median(secs)) * 1e9, float(secs.max()) * 1e9, float(np.percentile(secs, 99)) * 1e9
    rows = [{"controller": k, "ns": v, "max_rate_hz": 1e9 / v, "what": "Controller::step (C++, double)"}
            for k, v in steps.items()]
    rows.append({"controller": "nmpc (median solve)", "ns": med, "max_rate_hz": 1e9 / med,
                 "what": f"IPOPT solve, {len(secs)} solves"})
    rows.append({"controller": "nmpc (99th percentile)", "ns": p99, "max_rate_hz": 1e9 / p99, "what": "IPOPT solve"})
    rows.append({"controller": "nmpc (worst solve)", "ns": worst, "max_rate_hz": 1e9 / worst, "what": "IPOPT solve"})
    doc = {
        "machine": {"cpu": ctx.get("cpu_scaling_enabled"), "num_cpus": ctx.get("num_cpus"),
                    "mhz_per_cpu": ctx.get("mhz_per_cpu"), "python": platform.python_version(),
                    "host": platform.node()},
        "rows": rows,
        "nmpc": {"step_s": step, "solves": int(len(secs)), "median_s": med / 1e9, "p99_s": p99 / 1e9,
                 "worst_s": worst / 1e9, "per_scenario": per_scenario,
                 "python_loop_s_per_period": loop_seconds / periods},
    }
    with open(args.out + ".json", "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    lines = ["| controller | one step | largest control rate |", "|---|---:|---:|"]
    for r in rows:
        ns = r["ns"]
        lines.append(f"| `{r['controller']}` | {ns:,.0f} ns | {rate(ns)} |")
    lines.append("")
    lines.append(f"NMPC: {len(secs)} solves over {periods} control periods; it re-solves every {step * 1e3:g} ms, "
                 f"so its worst solve uses {worst / 1e9 / step * 100:.0f} % of that period; the Python loop around "
                 f"it (reference sampling, bindings, plant) costs {loop_seconds / periods * 1e6:.0f} µs a 10 ms "
                 "period on average, solves included.")
    text = "\n".join(lines) + "\n"
    with open(args.out + ".md", "w", encoding="utf-8") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
