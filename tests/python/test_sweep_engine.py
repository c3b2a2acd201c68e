"""The sweep engine on a real Dask LocalCluster (worker processes): every run exactly once, its own
metrics, the same files whatever the worker count, a killed worker, a killed sweep and --resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import backstep
from backstep.sweep import load_sweep, local_cluster, make_plan, run_sweep
from backstep.sweep.store import read_results

# 2 scenarios x (8 + 5 cases) x 2 controllers = 52 runs, 3 runs a batch: 20 batches.
SMALL = """
seed: {seed}
scenarios: {{circular: {scenarios}/circular.yaml, linear: {scenarios}/linear.yaml}}
controllers: [fixed, computed-torque]
overrides: {{duration: {duration}}}
batch: {{runs: {batch_runs}}}
success: {{position_tolerance: 0.3, max_saturated_fraction: 0.5}}
categories:
  initial_pose:
    parameters:
      radius: [0.0, 1.0]
      heading_error: [0.0, 3.0]
      bearing: {{uniform: [-3.14, 3.14]}}
    samples: 2
    overrides:
      initial_pose: [ref.x + radius * cos(bearing), ref.y + radius * sin(bearing), ref.theta + heading_error]
  mass:
    parameters: {{scale: {{loguniform: [0.5, 2.0]}}}}
    samples: {mass_samples}
    overrides: {{plant.robot.chassis_mass: scale * plant.chassis_mass}}
"""


def write_sweep(directory: Path, scenarios: Path, name: str = "small.yaml", seed: int = 7, duration: float = 2.0,
                batch_runs: int = 3, mass_samples: int = 5) -> Path:
    path = directory / name
    path.write_text(SMALL.format(seed=seed, scenarios=scenarios, duration=duration, batch_runs=batch_runs,
                                 mass_samples=mass_samples))
    return path


def parts(out: Path) -> list:
    return sorted((out / "runs").glob("part-*.parquet"))


def assert_every_run_once(out: Path, runs: int) -> None:
    table = read_results(str(out))
    assert sorted(table.column("run").to_pylist()) == list(range(runs))


@pytest.fixture(scope="module")
def client():
    """A real LocalCluster with 2 worker processes (no dashboard), closed at the end."""
    from distributed import Client

    with local_cluster(2, dashboard=None) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def reference(client, tmp_path_factory, scenarios):
    """The small sweep run once on the 2-worker cluster: (sweep file, output directory, plan)."""
    d = tmp_path_factory.mktemp("reference")
    sweep = write_sweep(d, scenarios)
    out = d / "out"
    result = run_sweep(sweep, out, client=client, progress=False, echo=lambda s: None)
    return sweep, out, result.plan


def write_heavy(directory: Path, scenarios: Path) -> Path:
    """68 runs of 20 s in 36 batches of about 15 ms: long enough to interrupt half way."""
    return write_sweep(directory, scenarios, name="heavy.yaml", duration=20.0, batch_runs=2, mass_samples=9)


@pytest.fixture(scope="module")
def heavy_reference(client, tmp_path_factory, scenarios):
    """The heavy sweep, uninterrupted: its output directory."""
    d = tmp_path_factory.mktemp("heavy")
    out = d / "out"
    run_sweep(write_heavy(d, scenarios), out, client=client, progress=False, report=False, echo=lambda s: None)
    return out


def assert_same_files(a: Path, b: Path) -> None:
    pa_, pb = parts(a), parts(b)
    assert [p.name for p in pa_] == [p.name for p in pb]
    for x, y in zip(pa_, pb):
        assert x.read_bytes() == y.read_bytes(), x.name


def test_a_small_sweep_on_two_worker_processes(client, reference):
    sweep, out, plan = reference
    pids = client.run(os.getpid)
    assert len(pids) == 2 and len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    # glibc's malloc defaults, not Dask's trim threshold (which costs the simulator 28 %, see local_cluster)
    assert set(client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_")).values()) == {None}
    assert plan.runs == 52 and len(plan.batches) == 20
    assert len(parts(out)) == len(plan.batches)
    assert_every_run_once(out, plan.runs)
    table = read_results(str(out))
    rows = table.to_pylist()
    # Each row holds its own run's inputs and metrics: recompute every run in this process.
    for row in rows:
        ov = json.loads(row["overrides"])
        assert ov == plan.overrides[row["run"]]
        r = backstep.simulate(plan.bases[row["scenario"]].path, row["controller_type"], ov)
        for key, value in r.metrics.items():
            assert row[key] == (np.nan if value is None else value) or (value is None and np.isnan(row[key])), key
        assert row["faults"] == r.faults and row["error"] is None
        tol = 0.3
        assert row["success"] == (r.metrics["position_steady_state_max_m"] < tol and r.faults == 0
                                  and r.metrics["saturated_fraction"] <= 0.5)
    # Common random numbers: both controllers run each case with the same overrides.
    by_case = {}
    for row in rows:
        by_case.setdefault(row["case"], set()).add(row["overrides"])
    assert all(len(v) == 1 for v in by_case.values()) and len(by_case) == 26
    report = (out / "report.md").read_text()
    assert "| controller | initial_pose | mass | **robustness score** |" in report
    assert (out / "figures" / "success_vs_magnitude.png").stat().st_size > 10_000
    assert (out / "figures" / "start_pose_map_initial_pose.png").stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())
    for c in ("fixed", "computed-torque"):
        rates = summary["success_rate"][c]
        assert summary["score"][c] == pytest.approx((rates["initial_pose"] + rates["mass"]) / 2)


def test_same_seed_gives_identical_parquet_whatever_the_worker_count(reference, tmp_path):
    sweep, out, plan = reference
    from distributed import Client

    with local_cluster(1, dashboard=None) as cluster, Client(cluster) as one:
        run_sweep(sweep, tmp_path / "one", client=one, progress=False, report=False, echo=lambda s: None)
    assert_same_files(out, tmp_path / "one")
    # and another seed draws other perturbations
    other = make_plan(load_sweep(_reseeded(sweep, tmp_path, 8)))
    assert other.runs == plan.runs and other.overrides != plan.overrides


def _reseeded(sweep: Path, directory: Path, seed: int) -> Path:
    path = directory / "reseeded.yaml"
    path.write_text(sweep.read_text().replace("seed: 7", f"seed: {seed}", 1))
    return path


def test_killing_a_worker_mid_sweep_keeps_every_run_exactly_once(client, heavy_reference, tmp_path, scenarios):
    heavy = write_heavy(tmp_path, scenarios)
    killed = {}

    def kill_one_worker(batch, written):
        if written == 1:
            processing = client.processing()
            worker, pid = next((w, p) for w, p in client.run(os.getpid).items() if processing.get(w))
            killed.update(worker=worker, pid=pid, keys=list(processing[worker]))
            os.kill(pid, signal.SIGKILL)

    result = run_sweep(heavy, tmp_path / "out", client=client, on_batch=kill_one_worker, progress=False,
                       report=False, echo=lambda s: None)
    assert killed["keys"], "the killed worker had no task in flight"
    # Dask recomputed what the dead worker held: its scheduler sent a task back (worker cleanup) and ran it again.
    stories = client.run_on_scheduler(
        lambda dask_scheduler, keys: [tuple(t) for k in keys for t in dask_scheduler.story(k)], keys=killed["keys"])
    requeued = {t[0] for t in stories if str(t[4]).startswith("handle-worker-cleanup") and t[2] == "released"}
    assert requeued, stories
    assert all(sum(t[0] == k and t[2] == "processing" for t in stories) >= 2 for k in requeued)
    assert result.batches_computed == len(result.plan.batches)
    assert_every_run_once(tmp_path / "out", result.plan.runs)
    assert_same_files(tmp_path / "out", heavy_reference)
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it


def test_a_killed_sweep_resumes_computing_only_the_missing_runs(client, heavy_reference, tmp_path, scenarios):
    heavy = write_heavy(tmp_path, scenarios)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "backstep", "sweep", str(heavy), "--out", str(out), "--workers", "1"]
    # Its own session, so the whole process group (the sweep and its workers) can be killed at once.
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while len(parts(out)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    written = len(parts(out))
    total = len(make_plan(load_sweep(heavy)).batches)
    assert 3 <= written < total, f"the sweep was not interrupted half way ({written} of {total} batches)"
    # The rest on an existing cluster (this module's), as on a remote one: --scheduler ADDRESS.
    resume = cmd[:-2] + ["--resume", "--scheduler", client.scheduler.address]
    resumed = subprocess.run(resume, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    runs = make_plan(load_sweep(heavy)).runs
    assert_every_run_once(out, runs)
    assert_same_files(out, heavy_reference)  # as if it had never been interrupted
    line = next(s for s in resumed.stdout.splitlines() if "resuming" in s)
    before = int(line.split("resuming: ")[1].split()[0])
    assert 0 < before < runs and f"computing the other {runs - before}" in line
    assert f"sweep: {runs - before} runs in" in resumed.stdout and "on 2 workers" in resumed.stdout
    # Without --resume a finished directory is refused (exit 2, one line naming it).
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "--resume" in again.stderr and str(out) in again.stderr


def test_a_session_that_computed_nothing_does_not_block_the_next(tmp_path, scenarios):
    """A sweep that could not reach its cluster leaves sweep.json only: the same command may run again."""
    import pyarrow as pa

    from backstep.sweep.engine import OutputDirError, _prepare
    from backstep.sweep.store import Manifest, write_part

    plan = make_plan(load_sweep(write_sweep(tmp_path, scenarios)))
    out = tmp_path / "out"
    out.mkdir()
    Manifest(str(out)).start(plan)
    assert _prepare(str(out), plan, resume=False, restart=False).data["fingerprint"] == plan.fingerprint
    # once a batch is written, only --resume or --restart go on
    write_part(str(out), 0, pa.table({"run": [0]}))
    with pytest.raises(OutputDirError, match="--resume completes it"):
        _prepare(str(out), plan, resume=False, restart=False)
    assert _prepare(str(out), plan, resume=True, restart=False).data is not None
