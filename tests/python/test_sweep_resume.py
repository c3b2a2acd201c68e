"""--resume and the output directory's identity (issue 33): a part file of another sweep is dropped, a
directory whose sweep file changed is refused (or, with --restart, emptied), and the batches already written
are not computed again. Asserted on the store's files and the engine's counts, not on printed lines."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from backstep.sweep import load_sweep, local_cluster, make_plan, run_sweep
from backstep.sweep.engine import OutputDirError, _prepare
from backstep.sweep.kernel import TaskResult
from backstep.sweep.store import Manifest, batch_table, completed_batches, part_name, read_results, write_part

# 2 scenarios x 4 cases x 2 controllers = 16 runs, 2 runs a batch: 8 batches of 1 s runs.
SWEEP = """
seed: {seed}
scenarios: {{circular: {scenarios}/circular.yaml, linear: {scenarios}/linear.yaml}}
controllers: [fixed, computed-torque]
overrides: {{duration: 1.0}}
batch: {{runs: 2}}
success: {{position_tolerance: 0.5}}
categories:
  mass:
    parameters: {{scale: {{loguniform: [{low}, 2.0]}}}}
    samples: 4
    overrides: {{plant.robot.chassis_mass: scale * plant.chassis_mass}}
"""


def write_sweep(directory: Path, scenarios: Path, seed: int = 7, low: float = 0.5, name: str = "resume.yaml") -> Path:
    path = directory / name
    path.write_text(SWEEP.format(seed=seed, scenarios=scenarios, low=low))
    return path


def parts(out: Path) -> list:
    return sorted((out / "runs").glob("part-*.parquet"))


def placeholder_part(out: Path, plan, index: int) -> Path:
    """Batch `index` of `plan` written as the engine writes it, with empty metrics (nothing is simulated)."""
    b = plan.batches[index]
    n = len(b.runs)
    result = TaskResult(b.index, {}, [None] * n, 0.0, 0.0, True, "test")
    return Path(write_part(str(out), b.index, batch_table(plan, b, result)))


class NoCluster:
    """A client that must not be used: the sweep was to stop before computing anything."""

    def __getattr__(self, name):
        raise AssertionError(f"the sweep went on to use its cluster (client.{name})")


def test_resume_drops_a_part_file_written_by_another_sweep(tmp_path, scenarios):
    plan = make_plan(load_sweep(write_sweep(tmp_path, scenarios)))
    other = make_plan(load_sweep(write_sweep(tmp_path, scenarios, seed=8, name="other.yaml")))
    # the same batches (so the same run indices in each), other draws: only the fingerprint tells them apart
    assert [list(b.runs) for b in other.batches] == [list(b.runs) for b in plan.batches]
    assert other.fingerprint != plan.fingerprint
    out = tmp_path / "out"
    mine = placeholder_part(out, plan, 0)
    foreign = placeholder_part(out, other, 1)
    said = []
    done = completed_batches(str(out), plan, echo=said.append)
    assert done == {0}  # batch 1 runs again
    assert mine.exists() and not foreign.exists()
    assert len(said) == 1 and foreign.name in said[0] and "another sweep" in said[0]


def test_resume_refuses_a_directory_whose_sweep_file_changed(tmp_path, scenarios):
    sweep = write_sweep(tmp_path, scenarios)
    plan = make_plan(load_sweep(sweep))
    out = tmp_path / "out"
    out.mkdir()
    Manifest(str(out)).start(plan)
    written = [placeholder_part(out, plan, i) for i in (0, 1, 2)]
    before = {p.name: p.read_bytes() for p in written}
    manifest = (out / "sweep.json").read_text()
    # The sweep file edited: another parameter range, so other runs (the same batch layout).
    edited = write_sweep(tmp_path, scenarios, low=0.6)
    assert make_plan(load_sweep(edited)).fingerprint != plan.fingerprint
    with pytest.raises(OutputDirError, match="another sweep"):
        run_sweep(edited, out, client=NoCluster(), resume=True, report=False, echo=lambda s: None)
    # Refused before anything was touched: the old results and their manifest are as they were.
    assert {p.name: p.read_bytes() for p in parts(out)} == before
    assert (out / "sweep.json").read_text() == manifest
    # --restart starts over: no part file and no manifest of the old sweep are left.
    fresh = _prepare(str(out), make_plan(load_sweep(edited)), resume=True, restart=True)
    assert fresh.data is None and parts(out) == [] and not (out / "sweep.json").exists()


@pytest.fixture(scope="module")
def client():
    """A real LocalCluster with 1 worker process (no dashboard), closed at the end."""
    from distributed import Client

    with local_cluster(1, dashboard=None) as cluster, Client(cluster) as c:
        yield c


def test_resume_computes_only_the_batches_not_yet_written(client, tmp_path, scenarios):
    sweep = write_sweep(tmp_path, scenarios)
    out = tmp_path / "out"
    first = run_sweep(sweep, out, client=client, progress=False, report=False, echo=lambda s: None)
    plan = first.plan
    assert first.batches_computed == len(plan.batches) == len(parts(out))
    complete = {p.name: p.read_bytes() for p in parts(out)}
    # Two batches lost (a sweep killed before writing them), the others kept.
    lost = [plan.batches[2], plan.batches[5]]
    for b in lost:
        os.remove(out / "runs" / part_name(b.index))
    kept = {p.name: os.stat(p) for p in parts(out)}
    computed = []
    resumed = run_sweep(sweep, out, client=client, resume=True, progress=False, report=False,
                        on_batch=lambda b, n: computed.append(b.index), echo=lambda s: None)
    assert sorted(computed) == [b.index for b in lost]
    assert resumed.batches_computed == len(lost)
    assert resumed.runs_computed == sum(len(b.runs) for b in lost)
    # The kept files were not rewritten (write_part replaces a file: a new inode), the lost ones are back as
    # they were, and every run is in the dataset once.
    for name, st in kept.items():
        now = os.stat(out / "runs" / name)
        assert (now.st_ino, now.st_mtime_ns) == (st.st_ino, st.st_mtime_ns), name
    assert {p.name: p.read_bytes() for p in parts(out)} == complete
    assert sorted(read_results(str(out)).column("run").to_pylist()) == list(range(plan.runs))
    # The manifest records both sessions and what each computed.
    sessions = json.loads((out / "sweep.json").read_text())["sessions"]
    assert [s["batches"] for s in sessions] == [len(plan.batches), len(lost)]
    # A finished sweep resumed computes nothing (and needs no cluster).
    again = run_sweep(sweep, out, client=NoCluster(), resume=True, progress=False, report=False, echo=lambda s: None)
    assert again.batches_computed == 0 and again.runs_computed == 0
