#!/usr/bin/env python3
"""Summarise Google Benchmark JSON (make bench / bench-native).

    python3 bench/compare.py out/bench/bench.json [out/bench/bench-native.json]

Prints one row per benchmark: medians over the repetitions of CPU time and
wall time, allocations per iteration, the -march=native CPU time when a
second file is given, and the target check. Targets are judged on the median
CPU time of the first file (the machine is shared: wall time also counts the
time other builds held the core). Writes the same table as Markdown next to
the first file (summary.md).
"""
import json
import os
import re
import sys

# (regex over the benchmark name, limit in ns, description)
TARGETS = [
    (r"^Controller/double/adaptive-nn$", 250.0, "<= 250 ns"),
    (r"^SigmoidNet/double/4-10-3/forward\+jac3x2\+train$", 120.0, "<= 120 ns"),
    (r"^Loop/Simulation::step/", 1000.0, "<= 1 us"),
]
NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def load(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        scale = NS[b.get("time_unit", "ns")]
        rows[name] = {"cpu_ns": b["cpu_time"] * scale, "real_ns": b["real_time"] * scale,
                      "allocs": b.get("allocs_per_iter"), "unit": b.get("time_unit", "ns")}
    return data.get("context", {}), rows


def fmt(ns, unit):
    if unit == "ms" and ns >= 1e5:
        return f"{ns / 1e6:.2f} ms"
    return f"{ns:.1f} ns" if ns < 1e4 else f"{ns / 1e3:.2f} us"


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    ctx, base = load(argv[1])
    native = load(argv[2])[1] if len(argv) > 2 and os.path.exists(argv[2]) else None
    header = ["benchmark", "CPU median", "wall median", "allocs/iter"]
    if native is not None:
        header.append("CPU -march=native")
    header.append("target")
    lines, missed = [], 0
    for name, r in base.items():
        target = ""
        for rx, limit, text in TARGETS:
            if re.search(rx, name):
                ok = r["cpu_ns"] <= limit
                missed += not ok
                target = f"{text}: {'met' if ok else 'MISSED'} ({r['cpu_ns'] / limit:.2f}x)"
        if r["allocs"] is not None and r["allocs"] > 0 and not name.startswith(("Paper/", "Construct/")):
            target += " ALLOCATES"
            missed += 1
        row = [name, fmt(r["cpu_ns"], r["unit"]), fmt(r["real_ns"], r["unit"]),
               "" if r["allocs"] is None else f"{r['allocs']:g}"]
        if native is not None:
            n = native.get(name)
            row.append(fmt(n["cpu_ns"], n["unit"]) if n else "")
        row.append(target)
        lines.append(row)
    widths = [max(len(h), *(len(l[i]) for l in lines)) for i, h in enumerate(header)]
    print(f"{ctx.get('host_name', '')}: {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
          f"load {ctx.get('load_avg', '?')}")
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    for l in lines:
        print("  ".join(c.ljust(w) for c, w in zip(l, widths)))
    md = os.path.join(os.path.dirname(argv[1]), "summary.md")
    with open(md, "w") as f:
        f.write("| " + " | ".join(header) + " |\n|" + "---|" * len(header) + "\n")
        for l in lines:
            f.write("| " + " | ".join(l) + " |\n")
    print(f"targets missed: {missed}; wrote {md}")


if __name__ == "__main__":
    main(sys.argv)
