#!/usr/bin/env python3
"""The sweep engine's cost and scaling (make bench-sweep-engine): the same runs, four ways.

1. bare, 1 process: the kernel (the batched simulator, or simulate() in a
   loop before it is merged) called on every batch in this process, no Dask,
   no Parquet;
2. bare, 2 processes: the same batches split over two processes (what the
   machine's two cores give without the engine);
3. the sweep on a LocalCluster of 1 worker process;
4. the sweep on a LocalCluster of 2 worker processes.

A sweep's rate is runs / seconds from the first task submitted to the last
batch file written (planning, the cluster's start and the report are
reported separately). Overhead over the bare simulator = 1 - sweep rate /
bare rate, with the same number of processes. Each configuration runs
--repeat times, alternating; the best rate of each is reported (the machine
is shared: the best is the least disturbed).

    python bench/sweep_scaling.py [--sweep bench/sweep_scaling.yaml] [--repeat 2] [--out out/bench/sweep.json]

Run it with the CPU lock held and nothing else running:
    flock /tmp/backstep-cpu.lock make bench-sweep-engine
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import shutil
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def busy_fraction(seconds: float = 1.0) -> float:
    """The share of all cores that was busy over `seconds` (/proc/stat), this process's sleep included."""
    def sample():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        idle = v[3] + v[4]  # idle + iowait
        return sum(v) - idle, sum(v)

    b0, t0 = sample()
    time.sleep(seconds)
    b1, t1 = sample()
    return (b1 - b0) / max(1, t1 - t0)


def wait_quiet(limit: float = 0.1, patience: float = 300.0) -> float:
    """Wait (at most `patience` s) until the machine is idle: another build would spoil the timing."""
    deadline = time.monotonic() + patience
    while True:
        busy = busy_fraction()
        if busy <= limit or time.monotonic() > deadline:
            return busy
        print(f"  (machine {100 * busy:.0f} % busy: waiting for it to be idle)", flush=True)
        time.sleep(5)


def bare_batches(args):
    """Run some batches of the plan in this process; returns (runs, seconds)."""
    sweep_path, indices = args
    from backstep.sweep import kernel, load_sweep, make_plan

    plan = make_plan(load_sweep(sweep_path))
    tasks = [plan.task(plan.batches[i]) for i in indices]
    t0, c0 = time.perf_counter(), time.process_time()
    runs = 0
    for t in tasks:
        kernel.run_batch(t)
        runs += len(t.overrides)
    return runs, time.perf_counter() - t0, time.process_time() - c0


def bare(sweep_path: str, processes: int, n_batches: int) -> dict:
    if processes == 1:
        runs, secs, cpu = bare_batches((sweep_path, list(range(n_batches))))
        return {"runs": runs, "seconds": secs, "runs_per_second": runs / secs, "cpu_seconds": cpu}
    parts = [list(range(i, n_batches, processes)) for i in range(processes)]
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes) as pool:
        # warm the processes (imports, planning) before timing: time the kernels only
        t0 = time.perf_counter()
        results = pool.map(bare_batches, [(sweep_path, p) for p in parts])
        wall = time.perf_counter() - t0
    runs = sum(r[0] for r in results)
    slowest = max(r[1] for r in results)  # both start together; the pair is done when the slower is
    return {"runs": runs, "seconds": slowest, "runs_per_second": runs / slowest, "wall_with_startup": wall,
            "cpu_seconds": sum(r[2] for r in results)}


def sweep(sweep_path: str, workers: int) -> dict:
    from distributed import Client

    from backstep.sweep import local_cluster, run_sweep

    out = tempfile.mkdtemp(prefix="backstep-sweep-bench-")
    try:
        t0 = time.perf_counter()
        with local_cluster(workers, dashboard=None) as cluster, Client(cluster) as client:
            t_cluster = time.perf_counter() - t0
            r = run_sweep(sweep_path, out, client=client, progress=False, report=False, echo=lambda s: None)
        wall = time.perf_counter() - t0
        return {"runs": r.runs_computed, "seconds": r.seconds, "runs_per_second": r.runs_per_second,
                "worker_seconds": r.worker_seconds, "cpu_seconds": r.worker_cpu_seconds,
                "cluster_start_seconds": t_cluster, "wall_seconds": wall,
                "batches": r.batches_computed, "batched_simulator": r.batched}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweep", default=os.path.join(HERE, "sweep_scaling.yaml"))
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--out", default=None, help="write the figures as JSON here")
    args = p.parse_args()

    from backstep.sweep import kernel, load_sweep, make_plan

    plan = make_plan(load_sweep(args.sweep))
    n = len(plan.batches)
    print(f"sweep benchmark: {plan.runs} runs in {n} batches ({args.sweep}); kernel: "
          f"{'simulate_batch' if kernel.batched_simulator() else 'simulate() in a loop'}", flush=True)
    configs = [("bare_1", lambda: bare(args.sweep, 1, n)), ("sweep_1", lambda: sweep(args.sweep, 1)),
               ("bare_2", lambda: bare(args.sweep, 2, n)), ("sweep_2", lambda: sweep(args.sweep, 2))]
    results: dict = {name: [] for name, _ in configs}
    for rep in range(args.repeat):
        for name, run in configs:
            busy = wait_quiet()
            r = run()
            r["busy_before"] = busy
            results[name].append(r)
            print(f"  {name:8s} rep {rep + 1}: {r['runs_per_second']:7.1f} runs/s ({r['runs']} runs in "
                  f"{r['seconds']:.2f} s; machine {100 * busy:.0f} % busy before)", flush=True)
    best = {k: max(v, key=lambda r: r["runs_per_second"]) for k, v in results.items()}
    rate = {k: v["runs_per_second"] for k, v in best.items()}
    summary = {
        "runs": plan.runs, "batches": n, "batched_simulator": kernel.batched_simulator(),
        "runs_per_second": rate,
        "scaling_2_over_1_workers": rate["sweep_2"] / rate["sweep_1"],
        "machine_scaling_bare_2_over_1": rate["bare_2"] / rate["bare_1"],
        "overhead_1_worker": 1 - rate["sweep_1"] / rate["bare_1"],
        "overhead_2_workers": 1 - rate["sweep_2"] / rate["bare_2"],
        "cluster_start_seconds": {k: best[k]["cluster_start_seconds"] for k in ("sweep_1", "sweep_2")},
        # CPU time of the simulator per run: the same work in this process and in a Dask worker
        "kernel_cpu_ms_per_run": {k: 1e3 * min(r["cpu_seconds"] / r["runs"] for r in v)
                                  for k, v in results.items()},
        "all": results,
    }
    print(f"runs/s: bare 1 process {rate['bare_1']:.1f}, bare 2 processes {rate['bare_2']:.1f}, "
          f"sweep 1 worker {rate['sweep_1']:.1f}, sweep 2 workers {rate['sweep_2']:.1f}")
    print(f"scaling 2 vs 1 workers: {summary['scaling_2_over_1_workers']:.2f}x (target >= 1.8x; the bare simulator "
          f"on 2 processes: {summary['machine_scaling_bare_2_over_1']:.2f}x)")
    print(f"overhead over the bare simulator: {100 * summary['overhead_1_worker']:.1f} % on 1 worker, "
          f"{100 * summary['overhead_2_workers']:.1f} % on 2 (target <= 15 %)")
    cpu = summary["kernel_cpu_ms_per_run"]
    print("simulator CPU per run [ms]: " + ", ".join(f"{k} {v:.3f}" for k, v in cpu.items()))
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(summary, f, indent=2)
            f.write("\n")
        print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
