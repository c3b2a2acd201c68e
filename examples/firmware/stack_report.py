#!/usr/bin/env python3
"""Worst-case stack of a call chain from GCC's -fcallgraph-info=su output.

Usage: stack_report.py ROOT_FUNCTION FILE.ci...

Prints the largest frames (-fstack-usage) and the deepest path from ROOT.
Functions without a .ci node (newlib's libm, compiled without the flag)
count as 0 bytes and are listed, so the figure is a lower bound for them.
"""
import re
import sys

root, files = sys.argv[1], sys.argv[2:]
frames, labels, edges = {}, {}, {}
node_re = re.compile(r'node:\s*\{\s*title:\s*"([^"]+)"\s*label:\s*"([^"]*)"')
edge_re = re.compile(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"')
for f in files:
    text = open(f).read()
    for title, label in node_re.findall(text):
        parts = label.split("\\n")
        labels[title] = parts[0]
        m = re.search(r"(\d+) bytes \((\w+)\)", label)
        if m:
            frames[title] = (int(m.group(1)), m.group(2))
    for a, b in edge_re.findall(text):
        edges.setdefault(a, set()).add(b)

memo = {}
unknown = set()


def deepest(fn, stack=()):
    if fn in stack:
        return (0, [fn + " (recursion)"])
    if fn in memo:
        return memo[fn]
    own = frames.get(fn, (0, "unknown"))[0]
    if fn not in frames:
        unknown.add(labels.get(fn, fn.split(":")[-1]))
    best = (0, [])
    for callee in edges.get(fn, ()):
        d = deepest(callee, stack + (fn,))
        if d[0] > best[0]:
            best = d
    memo[fn] = (own + best[0], [fn] + best[1])
    return memo[fn]


roots = [t for t in labels if labels[t] == root or t == root]
if not roots:
    sys.exit(f"stack_report: no function {root} in the call graph")
total, path = max((deepest(r) for r in roots), key=lambda d: d[0])
print(f"largest frames (-fstack-usage):")
for t, (b, q) in sorted(frames.items(), key=lambda kv: -kv[1][0])[:8]:
    print(f"  {b:6d} B {q:8s} {labels.get(t, t)[:100]}")
print(f"worst stack from {root}: {total} B (+ 32/104 B exception frame for the ISR entry with FPU context)")
for fn in path:
    b, q = frames.get(fn, (0, "unknown"))
    print(f"  {b:6d} B {q:8s} {labels.get(fn, fn)[:100]}")
dyn = [labels.get(t, t) for t, (b, q) in frames.items() if q != "static"]
if dyn:
    print("not static (bounded/dynamic) frames:", ", ".join(d[:60] for d in dyn))
if unknown:
    print("callees without stack data (library code, counted as 0):", ", ".join(sorted(u[:40] for u in unknown)))
