"""The Optuna study: trials asked here, scored on a Dask cluster, told back as they complete.

The study lives in ``DIR/study.journal`` (Optuna's JournalStorage, file backend), written only by this
process: a worker that dies has its task rerun by Dask and loses nothing; a killed session leaves its
running trials RUNNING, and ``--resume`` marks them failed ("interrupted") and runs their parameters
again first (the same parameters on the same runs give the same score), then continues to ``--trials``
scored trials. ``DIR/tune.json`` holds the study's fingerprint (the tuning file, the scenarios, the
overrides, the run set): resuming another study's directory is refused.

Samplers: TPE (default; multivariate, constant liar for the trials in flight, the floors as the trials'
constraints, ``Trial.set_constraint``) or CMA-ES (``--sampler cmaes``, one objective). Scores are never NaN: a trial that faults
or diverges is told FAIL with its reason (user attribute ``fail_reason``); a trial outside the wheel
loop's margin (the guard rail) fails before it runs.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Sequence

from .. import _core
from ..sweep.engine import connect
from .objective import RunSet, Score, make_run_set, score
from .space import KD_KEY, KP_KEY, Space, load_space, wheel_margin

__all__ = ["run_tune", "TuneResult", "TuneError", "objective_values", "penalty", "STUDY_NAME", "JOURNAL"]

STUDY_NAME = "tune"
JOURNAL = "study.journal"
META = "tune.json"


class TuneError(RuntimeError):
    """The tune cannot go on (the output directory is another study's, or busy)."""


class OutputDirError(_core.ConfigError):
    """DIR holds another study, or this one without --resume (a usage error: exit 2)."""


@dataclass
class TuneResult:
    out_dir: str
    study: Any
    space: Space
    runs: RunSet
    trials_run: int = 0  # scored in this session
    seconds: float = 0.0
    workers: int = 0
    report: Optional[str] = None
    best: Optional[str] = None
    session: Dict[str, Any] = field(default_factory=dict)


def penalty(s: Score, space: Space) -> float:
    """How far a score misses the floors: the success shortfall plus the saturation excess (0: feasible)."""
    o = space.objective
    return max(0.0, o.min_success - s.success) + max(0.0, s.saturation - o.max_saturation)


def objective_values(s: Score, space: Space) -> List[float]:
    """What Optuna is told: mean IAE, times (1 + 10 x penalty) when a floor is missed (so CMA-ES, which has
    no constraints, avoids it too); pareto: [mean IAE, mean effort]."""
    if space.objective.mode == "pareto":
        return [s.iae, s.effort]
    return [s.iae * (1.0 + 10.0 * penalty(s, space))]


def _sampler(name: str, space: Space, seed: int) -> Any:
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True, n_startup_trials=10)
    if name == "cmaes":
        if space.objective.mode == "pareto":
            raise ValueError("--sampler cmaes optimises one objective; objective.mode pareto needs tpe")
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    raise ValueError(f"--sampler {name!r}: expected tpe or cmaes")


def _fingerprint(space: Space, runs: RunSet, targets: Sequence[str], overrides: Mapping[str, Any]) -> str:
    doc = {"space": space.text, "targets": [os.path.abspath(t) for t in targets], "runs": runs.fingerprint,
           "overrides": {k: overrides[k] for k in sorted(overrides)}, "controller": space.controller}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


@contextlib.contextmanager
def _locked(out_dir: str) -> Iterator[None]:
    with open(os.path.join(out_dir, ".lock"), "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise TuneError(f"{out_dir}: another tune is writing this directory") from None
        yield


def _storage(out_dir: str) -> Any:
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(os.path.join(out_dir, JOURNAL)))


def expand_targets(targets: Sequence[str]) -> List[str]:
    """Scenario files; a robot file (a top-level robot: map) stands for the sweep's scenarios with it."""
    return [os.path.abspath(t) for t in targets]


def _guard(space: Space, gains: Mapping[str, float], nominal: Any, delay: float) -> Optional[str]:
    """The wheel-loop margin of one trial's parameters (None: within it)."""
    if not any(p.key in (KP_KEY, KD_KEY) for p in space.params):
        return None
    wp = nominal.controller.backstepping.wheel_pd
    kp = float(gains.get(KP_KEY, max(wp.kp)))
    kd = float(gains.get(KD_KEY, max(wp.kd)))
    g = wheel_margin(nominal.robot, kp, kd, float(wp.derivative_filter), float(nominal.control_period), delay)
    if g < space.margin:
        return (f"guard rail: the wheel loop's gain margin {g:.3g} at K_P = {kp:.4g}, K_D = {kd:.4g} is below "
                f"{space.margin:g}")
    return None


def run_tune(targets: Sequence[str], space_path: str, out_dir: str, *, trials: int = 100,
             workers: Optional[int] = None, scheduler: Optional[str] = None, client: Any = None,
             sampler: str = "tpe", seed: int = 0, resume: bool = False, restart: bool = False,
             overrides: Optional[Mapping[str, Any]] = None, controller: Optional[str] = None,
             report: bool = True, echo: Callable[[str], None] = print,
             on_trial: Optional[Callable[[Any, int], None]] = None) -> TuneResult:
    """Run (or continue, resume=True) a study of `trials` scored trials into out_dir; write its report.

    targets: scenario files tuned for (every run of the run set on each); overrides: scenario keys for every
    run (the robot tuned for); client: an existing distributed.Client (not closed), else `scheduler`
    (or $DASK_SCHEDULER_ADDRESS), else a LocalCluster of `workers` processes.
    on_trial(trial, scored) is called after each trial is told (a test's hook).
    """
    import optuna

    from ..simulate import load_scenario

    if trials < 1:
        raise ValueError(f"--trials {trials}: expected at least 1")
    overrides = dict(overrides or {})
    targets = expand_targets(targets)
    space = load_space(space_path, targets, controller, overrides)
    smp = _sampler(sampler, space, seed)  # (refuses cmaes with two objectives before DIR is touched)
    runs = make_run_set(space, targets, overrides)
    nominal = load_scenario(targets[0], {**overrides, "controller.type": space.controller})
    delay = float(nominal.sensors.delay) if space.delay is None else space.delay
    fp = _fingerprint(space, runs, targets, overrides)
    os.makedirs(out_dir, exist_ok=True)
    meta_path = os.path.join(out_dir, META)
    journal = os.path.join(out_dir, JOURNAL)
    result = TuneResult(out_dir, None, space, runs)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with _locked(out_dir):
        if restart:
            for name in (journal, meta_path, journal + ".lock"):
                with contextlib.suppress(FileNotFoundError):
                    os.remove(name)
        if os.path.exists(meta_path):
            with open(meta_path, encoding="utf-8") as f:
                meta = json.load(f)
            if meta.get("fingerprint") != fp:
                raise OutputDirError(f"{out_dir}: holds another study ({meta.get('space')}, or this one before a "
                                     f"change); choose another --out, or --restart to delete it")
            if not resume:
                raise OutputDirError(f"{out_dir}: already holds this study; --resume continues it, --restart "
                                     f"starts over")
        elif os.path.exists(journal):
            raise OutputDirError(f"{out_dir}: holds {JOURNAL} but no {META}; choose another --out, or --restart")
        meta = {"fingerprint": fp, "space": space.path, "targets": targets, "overrides": overrides,
                "controller": space.controller, "sampler": sampler, "seed": seed, "runs": runs.runs,
                "objective": space.objective.mode}
        tmp = meta_path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(meta, f, indent=1)
        os.replace(tmp, meta_path)

        storage = _storage(out_dir)
        study = optuna.create_study(study_name=STUDY_NAME, storage=storage, load_if_exists=True,
                                    directions=space.objective.directions, sampler=smp)
        result.study = study
        _recover(study, space, echo)
        if not study.trials:
            for name, point in space.start.items():
                study.enqueue_trial(space.values(point), user_attrs={"start": name})
        done = _scored(study)
        todo = trials - done
        echo(f"tune: {space.controller}, {len(space.params)} parameters, {runs.runs} runs a trial "
             f"({len(runs.groups)} scenarios x {len(runs.categories)} categories) -> {out_dir}")
        if done:
            echo(f"tune: resuming: {done} trials scored, {max(todo, 0)} to go")
        t0 = time.perf_counter()
        if todo > 0:
            with connect(workers, scheduler, client, echo, who="tune", dashboard=None) as c:
                info = c.scheduler_info()
                if not info.get("workers"):
                    c.wait_for_workers(1, timeout=120)
                result.workers = len(c.scheduler_info()["workers"])
                echo(f"tune: {result.workers} Dask workers ({c.scheduler.address}), {trials} trials, sampler "
                     f"{sampler}")
                _execute(c, study, space, runs, nominal, delay, todo, result, echo, on_trial,
                         constraints=sampler == "tpe")
        result.seconds = time.perf_counter() - t0
        result.session = {"seconds": result.seconds, "trials": result.trials_run, "workers": result.workers}
        if report:
            from .report import write_report

            result.report, result.best = write_report(study, space, runs, out_dir, targets, overrides,
                                                      session=result.session)
    return result


def _scored(study: Any) -> int:
    return sum(1 for t in study.get_trials(deepcopy=False) if t.user_attrs.get("scored"))


def _recover(study: Any, space: Space, echo: Callable[[str], None]) -> None:
    """Trials a killed session left RUNNING: failed ("interrupted") and their parameters enqueued again."""
    import optuna

    stale = [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))]
    for t in stale:
        study._storage.set_trial_user_attr(t._trial_id, "fail_reason", "interrupted: the session ended")
        study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
        if set(t.params) == {p.name for p in space.params}:
            study.enqueue_trial(dict(t.params), user_attrs={"rerun_of": t.number, **(
                {"start": t.user_attrs["start"]} if "start" in t.user_attrs else {})})
    if stale:
        echo(f"tune: {len(stale)} trials of an interrupted session run again")


def _ask(study: Any, space: Space) -> Any:
    trial = study.ask()
    for p in space.params:
        trial.suggest_float(p.name, p.low, p.high, log=p.log)
    return trial


# A trial whose task Dask cancels (a worker killed when no replica of the scattered run set or of the
# task's state survived it) is submitted again, on a fresh scatter, up to this many times.
RESUBMITS = 3


def _execute(client: Any, study: Any, space: Space, runs: RunSet, nominal: Any, delay: float, todo: int,
             result: TuneResult, echo: Callable[[str], None], on_trial: Optional[Callable[[Any, int], None]],
             constraints: bool = True) -> None:
    from distributed import wait
    from distributed.client import FuturesCancelledError

    runs_ref = client.scatter([runs], broadcast=True)
    inflight: Dict[Any, Any] = {}  # future -> trial
    resubmitted: Dict[int, int] = {}  # trial number -> times
    asked = 0
    slots = max(1, result.workers)
    best = math.inf

    def submit(trial: Any) -> None:
        f = client.submit(score, runs_ref[0], trial.user_attrs["gains"], pure=False,
                          key=f"backstep-tune-{trial.number}-{os.getpid()}-{time.time_ns()}")
        inflight[f] = trial

    try:
        while result.trials_run < todo:
            while asked < todo and len(inflight) < slots:
                trial = _ask(study, space)
                asked += 1
                gains = space.gains(trial.params)
                trial.set_user_attr("gains", gains)
                reason = _guard(space, gains, nominal, delay)
                if reason is not None:
                    _fail(study, trial, reason)
                    result.trials_run += 1
                    if on_trial:
                        on_trial(trial, result.trials_run)
                    continue
                submit(trial)
            if not inflight:
                continue
            try:
                finished, _ = wait(list(inflight), return_when="FIRST_COMPLETED")
            except FuturesCancelledError:  # wait() raises for a cancelled future instead of returning it
                finished = {f for f in inflight if f.cancelled()}
            for f in finished:
                trial = inflight.pop(f)
                if f.cancelled() and resubmitted.get(trial.number, 0) < RESUBMITS:
                    resubmitted[trial.number] = resubmitted.get(trial.number, 0) + 1
                    echo(f"tune: trial {trial.number}: its task was lost with a worker; submitted again")
                    runs_ref[:] = client.scatter([runs], broadcast=True)
                    submit(trial)
                    continue
                try:
                    s: Score = f.result()
                except Exception as e:  # the task raised, killed its workers too often, or was cancelled
                    s = Score(False, f"{type(e).__name__}: {e}")
                f.release()
                _tell(study, space, trial, s, constraints)
                result.trials_run += 1
                if s.ok:
                    v = objective_values(s, space)[0]
                    if v < best:
                        best = v
                        echo(f"tune: trial {trial.number}: mean IAE {s.iae:.4g} m s, success {s.success:.1%}, "
                             f"saturation {s.saturation:.2%} (best so far; {result.trials_run}/{todo})")
                if on_trial:
                    on_trial(trial, result.trials_run)
    finally:
        for f in inflight:
            f.cancel()


def _fail(study: Any, trial: Any, reason: str) -> None:
    import optuna

    trial.set_user_attr("fail_reason", reason)
    trial.set_user_attr("scored", True)
    study.tell(trial, state=optuna.trial.TrialState.FAIL)


def _tell(study: Any, space: Space, trial: Any, s: Score, constraints: bool = True) -> None:
    trial.set_user_attr("score", {k: v for k, v in s.to_dict().items() if k != "reason"})
    if not s.ok:
        _fail(study, trial, s.reason)
        return
    values = objective_values(s, space)
    if not all(math.isfinite(v) for v in values):  # (score() fails such trials; kept as a guard)
        _fail(study, trial, f"non-finite objective {values}")
        return
    o = space.objective
    if o.mode == "iae" and constraints:  # TPE models feasibility from these (<= 0: met); CMA-ES has none
        trial.set_constraint("success", o.min_success - s.success)
        trial.set_constraint("saturation", s.saturation - o.max_saturation)
    trial.set_user_attr("feasible", penalty(s, space) == 0.0)
    trial.set_user_attr("scored", True)
    study.tell(trial, values)
