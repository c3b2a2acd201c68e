"""The results of a sweep on disk: a Parquet dataset, one file per batch, and its manifest.

    DIR/sweep.json                 what sweep this is (its fingerprint), its size, each session's timing
    DIR/runs/part-000042.parquet   the rows of batch 42: one row per run, every input and metric

A batch's file is written to a temporary name, flushed to disk and renamed,
so a file that exists is complete and a sweep killed at any moment loses at
most the batches in flight. Which runs are done is read back from the files
themselves; a file that cannot be read is removed (its batch runs again).
"""

from __future__ import annotations

import glob
import json
import os
import re
import time
from typing import Any, Dict, List, Optional, Set

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .kernel import INTEGER_METRICS, TaskResult
from .outcome import judge
from .plan import Batch, Plan

__all__ = ["batch_table", "write_part", "completed_batches", "read_results", "schema", "Manifest", "RUNS_DIR"]

RUNS_DIR = "runs"
MANIFEST = "sweep.json"
_PART = re.compile(r"^part-(\d{6})\.parquet$")
_STRING_INPUTS = ("scenario", "category", "controller", "controller_type", "overrides")


def part_name(batch: int) -> str:
    return f"part-{batch:06d}.parquet"


def schema(plan: Plan) -> pa.Schema:
    fields: List[pa.Field] = [pa.field("run", pa.int64(), nullable=False), pa.field("batch", pa.int32())]
    for name, col in plan.columns.items():
        if name == "run":
            continue
        if name in _STRING_INPUTS:
            fields.append(pa.field(name, pa.string()))
        else:
            fields.append(pa.field(name, pa.from_numpy_dtype(np.asarray(col).dtype)))
    for key in plan.metric_keys:
        fields.append(pa.field(key, pa.int64() if key in INTEGER_METRICS else pa.float64()))
    fields += [pa.field("faults", pa.int64()), pa.field("error", pa.string()),
               pa.field("success", pa.bool_()), pa.field("pass_position", pa.bool_()),
               pa.field("pass_faults", pa.bool_()), pa.field("pass_saturation", pa.bool_())]
    return pa.schema(fields, metadata={"backstep.sweep.fingerprint": plan.fingerprint})


def batch_table(plan: Plan, batch: Batch, result: TaskResult) -> pa.Table:
    """The rows of one batch: the plan's inputs, the worker's metrics and the criterion's verdict."""
    idx = batch.runs
    n = len(idx)
    if len(result.errors) != n or any(len(v) != n for v in result.metrics.values()):
        raise RuntimeError(f"batch {batch.index}: the kernel returned {len(result.errors)} results for {n} runs")
    sch = schema(plan)
    data: Dict[str, Any] = {"run": idx, "batch": np.full(n, batch.index, dtype=np.int32)}
    for name, col in plan.columns.items():
        if name == "run":
            continue
        data[name] = [col[i] for i in idx] if isinstance(col, list) else np.asarray(col)[idx]
    crit = next(c.criterion for c in plan.spec.categories if c.name == batch.category)
    nan = np.full(n, np.nan)
    for key in plan.metric_keys:
        v = result.metrics.get(key)
        data[key] = (np.full(n, -1, dtype=np.int64) if key in INTEGER_METRICS else nan) if v is None else v
    data["faults"] = result.metrics.get("faults", np.full(n, -1, dtype=np.int64))
    data["error"] = list(result.errors)
    data.update(judge(crit, {k: data[k] for k in (*plan.metric_keys, "faults")}, result.errors))
    return pa.Table.from_pydict({f.name: data[f.name] for f in sch}, schema=sch)


def write_part(out_dir: str, batch: int, table: pa.Table) -> str:
    """Write one batch's file atomically; returns its path."""
    runs = os.path.join(out_dir, RUNS_DIR)
    os.makedirs(runs, exist_ok=True)
    final = os.path.join(runs, part_name(batch))
    tmp = os.path.join(runs, f".{part_name(batch)}.{os.getpid()}.tmp")
    pq.write_table(table, tmp, compression="zstd")
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, final)
    return final


def completed_batches(out_dir: str, plan: Plan, echo: Any = print) -> Set[int]:
    """The batches whose file exists, reads back and holds exactly the batch's runs."""
    runs_dir = os.path.join(out_dir, RUNS_DIR)
    for tmp in glob.glob(os.path.join(runs_dir, ".part-*.tmp")):
        os.remove(tmp)  # a write that was interrupted
    done: Set[int] = set()
    for path in sorted(glob.glob(os.path.join(runs_dir, "part-*.parquet"))):
        m = _PART.match(os.path.basename(path))
        b = int(m.group(1)) if m else -1
        try:
            if not 0 <= b < len(plan.batches):
                raise ValueError(f"no batch {b} in this sweep")
            f = pq.ParquetFile(path)
            meta = f.schema_arrow.metadata or {}
            if meta.get(b"backstep.sweep.fingerprint", b"").decode() != plan.fingerprint:
                raise ValueError("written by another sweep")
            got = f.read(columns=["run"]).column("run").to_numpy()
            if not np.array_equal(got, plan.batches[b].runs):
                raise ValueError("its runs are not the batch's")
        except (OSError, ValueError, pa.ArrowException) as e:
            echo(f"sweep: {path}: {e}; removed, its batch runs again")
            os.remove(path)
            continue
        done.add(b)
    return done


def read_results(out_dir: str) -> pa.Table:
    """Every row written so far, sorted by run."""
    files = sorted(glob.glob(os.path.join(out_dir, RUNS_DIR, "part-*.parquet")))
    if not files:
        raise FileNotFoundError(f"{out_dir}: no results (no {RUNS_DIR}/part-*.parquet)")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    return table.sort_by("run")


class Manifest:
    """DIR/sweep.json: the sweep's identity and each session's timing."""

    def __init__(self, out_dir: str):
        self.path = os.path.join(out_dir, MANIFEST)
        self.data: Optional[Dict[str, Any]] = None
        if os.path.exists(self.path):
            with open(self.path, encoding="utf-8") as f:
                self.data = json.load(f)

    @staticmethod
    def describe(plan: Plan) -> Dict[str, Any]:
        spec = plan.spec
        return {"format": 1, "fingerprint": plan.fingerprint, "sweep_file": spec.path, "title": spec.title,
                "seed": spec.seed, "runs": plan.runs, "batches": len(plan.batches),
                "scenarios": [s.label for s in spec.scenarios], "controllers": [c.label for c in spec.controllers],
                "categories": [c.name for c in spec.categories], "sessions": []}

    def start(self, plan: Plan) -> None:
        if self.data is None:
            self.data = self.describe(plan)
        self.save()

    def add_session(self, session: Dict[str, Any]) -> None:
        assert self.data is not None
        self.data.setdefault("sessions", []).append(session)
        self.save()

    def save(self) -> None:
        tmp = self.path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(self.data, f, indent=2)
            f.write("\n")
        os.replace(tmp, self.path)


def now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
