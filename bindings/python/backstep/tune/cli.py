"""``python -m backstep tune``: its arguments and its run (backstep/cli.py hands them over)."""

from __future__ import annotations

import argparse
import os
from typing import Any, Dict, List, Tuple

__all__ = ["add_arguments", "run", "targets_of"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("targets", nargs="+", metavar="SCENARIO_OR_ROBOT",
                   help="scenario files tuned for (every run of the run set on each), or one robot file (a "
                        "top-level robot: map): the sweep's scenarios with that robot")
    p.add_argument("--space", required=True, metavar="SPACE.yaml",
                   help="tuning file: parameters, guard rails, run set, objective (config/tune/, "
                        "docs/guide/tuning.md)")
    p.add_argument("--trials", type=int, required=True, metavar="N", help="scored trials the study ends with")
    p.add_argument("--out", required=True, metavar="DIR", help="the study's directory (created if needed)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask cluster, e.g. tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS, else "
                        "a local cluster)")
    p.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe", help="Optuna sampler (default: tpe)")
    p.add_argument("--seed", type=int, default=0, help="the sampler's seed (default: 0)")
    p.add_argument("--controller", default=None, metavar="NAME", help="tune this controller (default: the file's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario key for every run: the robot tuned for (repeatable)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue the study in DIR up to --trials")
    g.add_argument("--restart", action="store_true", help="delete the study in DIR first")


def _overrides(items: List[str]) -> Dict[str, Any]:
    import yaml

    out: Dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE")
        out[key.strip()] = yaml.safe_load(value)
    return out


def targets_of(paths: List[str], space_path: str) -> Tuple[List[str], Dict[str, Any]]:
    """Scenario files as given; one robot file: the tuning file's sweep's scenarios, with `robot:` it."""
    import yaml

    if len(paths) == 1 and os.path.isfile(paths[0]):
        with open(paths[0], encoding="utf-8") as f:
            data = yaml.safe_load(f)
        if isinstance(data, dict) and "robot" in data and "trajectory" not in data:
            from ..sweep.spec import load_sweep

            sweep = load_sweep(_sweep_of(space_path))
            return [s.path for s in sweep.scenarios], {"robot": os.path.abspath(paths[0])}
    return list(paths), {}


def _sweep_of(space_path: str) -> str:
    import yaml

    with open(space_path, encoding="utf-8") as f:
        data = yaml.safe_load(f) or {}
    sweep = (data.get("runs") or {}).get("sweep", "")
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(space_path)), sweep))


def run(args: argparse.Namespace) -> int:
    try:
        from .study import run_tune
    except ImportError as e:
        raise RuntimeError(f"the tuner needs optuna, cmaes and the sweep's packages ({e}); `make tune-deps "
                           f"sweep-deps` installs them into .venv") from None
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: expected at least 1")
    if args.workers is not None and args.scheduler:
        raise ValueError("--workers starts a local cluster; with --scheduler the cluster's workers run the trials")
    targets, robot = targets_of(args.targets, args.space)
    try:
        r = run_tune(targets, args.space, args.out, trials=args.trials, workers=args.workers,
                     scheduler=args.scheduler, sampler=args.sampler, seed=args.seed, resume=args.resume,
                     restart=args.restart, overrides={**robot, **_overrides(args.set)}, controller=args.controller,
                     echo=lambda s: print(s, flush=True))
    except KeyboardInterrupt:
        print(f"tune: interrupted; every scored trial is in {args.out}; --resume continues", flush=True)
        return 130
    print(f"tune: done in {r.seconds:.1f} s ({r.trials_run} trials this session)")
    print(f"  report: {r.report}")
    if r.best:
        print(f"  best:   {r.best}")
    return 0
