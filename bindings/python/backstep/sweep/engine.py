"""Run a sweep on Dask: one task per batch, each batch's rows written as it completes.

    python -m backstep sweep config/sweeps/robustness.yaml --out DIR [--workers N] [--scheduler ADDRESS]

By default a ``LocalCluster`` with one single-threaded worker process per
core; with a scheduler address (``--scheduler`` or ``DASK_SCHEDULER_ADDRESS``)
the same tasks go to an existing cluster (dask-jobqueue, Kubernetes, ...).
Workers need the same backstep package and must see the scenario files at
the same paths (checked before anything runs).

The client writes the results, not the workers: a batch's file is written
once, when its future completes. A worker that dies mid-task has its tasks
rescheduled by Dask's scheduler (``distributed.scheduler.allowed-failures``
times), and since a re-run batch still completes once, every run appears in
the dataset exactly once. A killed or interrupted sweep keeps every batch
written so far; ``--resume`` computes only the missing batches.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import logging
import os
import shutil
import sys
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Optional, Union

from .. import _core
from . import kernel
from .plan import Batch, Plan, make_plan
from .spec import MAX_RUNS, PLAN_BYTES_PER_RUN, SweepSpec, check_run_count, load_sweep
from .store import RUNS_DIR, Manifest, batch_table, completed_batches, now, write_part

__all__ = ["run_sweep", "SweepResult", "SweepError", "local_cluster"]


class SweepError(RuntimeError):
    """The sweep cannot go on (a task failed, the workers cannot run it, the output directory is another's)."""


class OutputDirError(_core.ConfigError):
    """The output directory holds another sweep, or this one without --resume (a usage error: exit 2)."""


@dataclass
class SweepResult:
    plan: Plan
    out_dir: str
    runs_computed: int = 0
    batches_computed: int = 0
    seconds: float = 0.0  # from the first submission to the last file written
    runs_per_second: float = 0.0
    worker_seconds: float = 0.0  # the kernel's time summed over tasks
    worker_cpu_seconds: float = 0.0  # the same in CPU time
    workers: int = 0
    batched: Optional[bool] = None
    dashboard: Optional[str] = None
    report: Optional[str] = None
    session: Dict[str, Any] = field(default_factory=dict)


def local_cluster(workers: Optional[int] = None, dashboard: Union[str, None] = ":8787", **kwargs: Any) -> Any:
    """A LocalCluster as the sweep uses it: `workers` single-threaded processes on 127.0.0.1.

    dashboard=None: no dashboard (the scheduler's HTTP endpoints then take a free port, not 8787).

    Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (to hand freed memory back to the OS).
    That turns off glibc's adaptive mmap threshold, so every run's log buffer (about 1 MB) is mapped
    and unmapped afresh: 188 page faults a run instead of 7 and the simulator 28 % slower (measured,
    circular scenario, 4000 periods). These workers are short-lived; they keep glibc's defaults.
    """
    import dask
    from distributed import LocalCluster

    if dashboard is None:
        kwargs.setdefault("scheduler_kwargs", {}).setdefault("dashboard_address", "127.0.0.1:0")
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            host="127.0.0.1", dashboard_address=dashboard, silence_logs=logging.ERROR, **kwargs)


@contextlib.contextmanager
def connect(workers: Optional[int], scheduler: Optional[str], client: Any, echo: Callable[[str], None],
            who: str = "sweep", **cluster: Any) -> Iterator[Any]:
    """A Dask client for a study: `client` itself when given, else one on `scheduler` (or
    $DASK_SCHEDULER_ADDRESS), else on a LocalCluster of `workers` processes (local_cluster(**cluster)),
    closed when the block ends. `who` names the command in the one line it echoes."""
    if client is not None:
        yield client
        return
    from distributed import Client

    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        echo(f"{who}: connecting to the Dask scheduler at {address}")
        with Client(address, timeout="30s") as c:
            yield c
        return
    with local_cluster(workers, **cluster) as cluster_, Client(cluster_) as c:
        yield c


@contextlib.contextmanager
def _locked(out_dir: str) -> Iterator[None]:
    """One sweep writes a directory at a time."""
    with open(os.path.join(out_dir, ".lock"), "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"{out_dir}: another sweep is writing this directory") from None
        yield


def _check_workers(client: Any, plan: Plan, echo: Callable[[str], None]) -> int:
    import backstep

    info = client.scheduler_info()
    if not info.get("workers"):
        echo("sweep: waiting for a worker to join the cluster ...")
        client.wait_for_workers(1, timeout=120)
    paths = sorted({b.path for b in plan.bases.values()})
    answers = client.run(kernel.worker_probe, paths)
    for worker, a in answers.items():
        if a["missing"]:
            raise SweepError(f"worker {worker} cannot read {a['missing'][0]}: the workers must see the scenario "
                             f"files at the same paths as this process (a shared file system, or the same checkout)")
        if a["version"] != backstep.__version__:
            raise SweepError(f"worker {worker} has backstep {a['version']}, this process {backstep.__version__}")
    return len(answers)


def _prepare(out_dir: str, plan: Plan, resume: bool, restart: bool) -> Manifest:
    manifest = Manifest(out_dir)
    has_parts = os.path.isdir(os.path.join(out_dir, RUNS_DIR)) and any(
        n.startswith("part-") for n in os.listdir(os.path.join(out_dir, RUNS_DIR)))
    if restart:
        shutil.rmtree(os.path.join(out_dir, RUNS_DIR), ignore_errors=True)
        if manifest.data is not None:
            os.remove(manifest.path)
        return Manifest(out_dir)
    if manifest.data is None:
        if has_parts:
            raise OutputDirError(f"{out_dir}: holds {RUNS_DIR}/part-*.parquet but no sweep.json; choose another "
                                 f"--out, or --restart to delete them")
        return manifest
    if manifest.data.get("fingerprint") != plan.fingerprint:
        raise OutputDirError(f"{out_dir}: holds the results of another sweep ({manifest.data.get('sweep_file')}, "
                             f"or this file before a change); choose another --out, or --restart to delete them")
    if not resume and has_parts:  # a session that computed nothing (no cluster, say) left nothing to keep
        raise OutputDirError(f"{out_dir}: already holds results of this sweep; --resume completes it, "
                             f"--restart starts over")
    return manifest


def _plural(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def _fmt_time(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class _Progress:
    """tqdm on a terminal (runs/s and ETA); elsewhere a line every 10 %."""

    def __init__(self, total: int, done: int, enabled: Optional[bool], echo: Callable[[str], None]):
        self.total, self.count, self.echo = total, 0, echo
        self.t0 = time.perf_counter()
        self.next_line = 0.1
        tty = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        if tty:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", desc="sweep", smoothing=0.05, dynamic_ncols=True,
                            postfix={"done before": done} if done else None)

    def update(self, n: int) -> None:
        self.count += n
        if self.bar is not None:
            self.bar.update(n)
            return
        if self.total and self.count / self.total >= self.next_line - 1e-12:
            dt = time.perf_counter() - self.t0
            rate = self.count / dt if dt > 0 else 0.0
            eta = (self.total - self.count) / rate if rate > 0 else 0.0
            self.echo(f"sweep: {self.count}/{self.total} runs, {rate:.1f} runs/s, ETA {_fmt_time(eta)}")
            while self.next_line <= self.count / self.total + 1e-12:
                self.next_line += 0.1

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _execute(client: Any, plan: Plan, todo: List[Batch], out_dir: str, progress: _Progress,
             on_batch: Optional[Callable[[Batch, int], None]], result: SweepResult) -> None:
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    by_key: Dict[str, Batch] = {}
    futures = []
    t0 = time.perf_counter()
    # Largest first: the long tasks do not end up alone at the tail.
    for b in sorted(todo, key=lambda b: (-b.estimated_seconds, b.index)):
        f = client.submit(kernel.run_batch, plan.task(b), key=f"backstep-sweep-{token}-{b.index:06d}", pure=False)
        by_key[f.key] = b
        futures.append(f)
    written = set()
    try:
        for f in as_completed(futures):
            b = by_key[f.key]
            try:
                res = f.result()
            except Exception as e:  # a task that raised, or killed its workers too often
                raise SweepError(f"batch {b.index} ({b.scenario}, {b.category}, {b.controller}, runs "
                                 f"{b.runs[0]}..{b.runs[-1]}) failed: {type(e).__name__}: {e}") from e
            f.release()
            if b.index in written:  # (as_completed yields a future once; kept as a guard)
                continue
            write_part(out_dir, b.index, batch_table(plan, b, res))
            written.add(b.index)
            result.batches_computed += 1
            result.runs_computed += len(b.runs)
            result.worker_seconds += res.seconds
            result.worker_cpu_seconds += res.cpu_seconds
            result.batched = res.batched if result.batched is None else (result.batched and res.batched)
            result.seconds = time.perf_counter() - t0
            progress.update(len(b.runs))
            if on_batch is not None:
                on_batch(b, result.batches_computed)
    finally:
        for f in futures:
            if not f.done():
                f.cancel()
    result.runs_per_second = result.runs_computed / result.seconds if result.seconds > 0 else 0.0


def available_memory() -> Optional[float]:
    """Bytes this process may still allocate: the smaller of the system's MemAvailable and what the
    address-space limit leaves (Linux; None elsewhere or when unknown)."""
    import resource

    try:
        with open("/proc/meminfo") as f:
            info = {line.split(":")[0]: line.split()[1] for line in f}
        available = float(info["MemAvailable"]) * 1024
        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            with open("/proc/self/status") as f:
                size = next(float(line.split()[1]) * 1024 for line in f if line.startswith("VmSize:"))
            available = min(available, soft - size)
        return max(available, 0.0)
    except (OSError, KeyError, ValueError, StopIteration):
        return None


def run_sweep(sweep: Union[str, "os.PathLike[str]", SweepSpec], out_dir: Union[str, "os.PathLike[str]"], *,
              workers: Optional[int] = None, scheduler: Optional[str] = None, client: Any = None,
              resume: bool = False, restart: bool = False, progress: Optional[bool] = None,
              on_batch: Optional[Callable[[Batch, int], None]] = None, report: bool = True,
              echo: Callable[[str], None] = print, max_runs: Optional[int] = None) -> SweepResult:
    """Run (or complete, with resume=True) a sweep into out_dir; write its report.

    client: an existing distributed.Client to use (not closed); else `scheduler`
    (or $DASK_SCHEDULER_ADDRESS), else a LocalCluster of `workers` processes.
    on_batch(batch, batches_written) is called after each batch's file is written.
    max_runs: refuse a sweep of more runs (default spec.MAX_RUNS; a ConfigError before anything is built).
    """
    if isinstance(sweep, SweepSpec):
        spec = sweep if max_runs is None else dataclasses.replace(sweep, max_runs=max_runs)
    else:
        spec = load_sweep(sweep, max_runs=MAX_RUNS if max_runs is None else max_runs)
    out_dir = os.fspath(out_dir)
    check_run_count(spec, available=available_memory())  # a plan that cannot fit is refused before it is built
    try:
        plan = make_plan(spec)
        failure = None
    except (MemoryError, RecursionError) as e:  # the estimate was short: still one error
        failure = type(e).__name__  # (leaving the except block frees the half-built plan for the message)
    if failure:
        spec.fail((), f"{failure} while planning its {spec.planned_runs:,} runs (estimated "
                      f"{spec.planned_runs * PLAN_BYTES_PER_RUN / 1e9:.3g} GB): it needs a smaller sweep or more "
                      f"memory")
    os.makedirs(out_dir, exist_ok=True)
    result = SweepResult(plan, out_dir)
    with _locked(out_dir):
        manifest = _prepare(out_dir, plan, resume, restart)
        manifest.start(plan)
        done = completed_batches(out_dir, plan, echo)
        todo = [b for b in plan.batches if b.index not in done]
        n_todo = sum(len(b.runs) for b in todo)
        echo(f"sweep: {spec.title}: {plan.runs} runs ({len(spec.scenarios)} scenarios, {len(spec.controllers)} "
             f"controllers, {len(spec.categories)} categories) in {len(plan.batches)} batches -> {out_dir}")
        if done:
            echo(f"sweep: resuming: {plan.runs - n_todo} runs done, computing the other {n_todo}")
        if todo:
            started = now()
            with connect(workers, scheduler, client, echo) as c:
                result.workers = _check_workers(c, plan, echo)
                result.dashboard = getattr(c, "dashboard_link", None)
                where = "local cluster" if client is None and not (scheduler or os.environ.get(
                    "DASK_SCHEDULER_ADDRESS")) else "cluster"
                echo(f"sweep: {_plural(result.workers, 'Dask worker')} ({where} {c.scheduler.address})" +
                     (f"; dashboard {result.dashboard}" if result.dashboard else ""))
                bar = _Progress(n_todo, plan.runs - n_todo, progress, echo)
                try:
                    _execute(c, plan, todo, out_dir, bar, on_batch, result)
                except KeyboardInterrupt:
                    bar.close()
                    echo(f"sweep: interrupted after {result.runs_computed} of {n_todo} runs; every finished batch "
                         f"is in {os.path.join(out_dir, RUNS_DIR)}; --resume computes the rest")
                    raise
                finally:
                    bar.close()
                    result.session = {"started": started, "finished": now(), "runs": result.runs_computed,
                                      "batches": result.batches_computed, "seconds": round(result.seconds, 3),
                                      "runs_per_second": round(result.runs_per_second, 2),
                                      "worker_seconds": round(result.worker_seconds, 3),
                                      "worker_cpu_seconds": round(result.worker_cpu_seconds, 3),
                                      "workers": result.workers,
                                      "batched_simulator": result.batched}
                    manifest.add_session(result.session)
            echo(f"sweep: {result.runs_computed} runs in {result.seconds:.1f} s ({result.runs_per_second:.1f} runs/s "
                 f"on {_plural(result.workers, 'worker')}; the simulator's own time {result.worker_seconds:.1f} s)")
        if report:
            from .report import write_report

            result.report = write_report(out_dir, plan, manifest.data)
            echo(f"sweep: report {result.report}")
    return result
