"""The tuner (backstep.tune, issue 30): the tuning file's errors and guard rails, a trial's score, the
study on a real 2-process Dask cluster, --resume, failed trials, and the best-gains fragment."""

from __future__ import annotations

import math
import os
import textwrap

import pytest

pytest.importorskip("optuna")
pytest.importorskip("distributed")

import backstep  # noqa: E402
from backstep.tune import objective, space, study  # noqa: E402
from backstep.tune.report import load_fragment  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CIRCLE = os.path.join(ROOT, "config", "scenarios", "circular.yaml")
LINE = os.path.join(ROOT, "config", "scenarios", "linear.yaml")

SWEEP = f"""\
seed: 7
scenarios: {{circular: {CIRCLE}}}
overrides: {{duration: 4}}
success: {{position_tolerance: 0.5, max_saturated_fraction: 0.5}}
categories:
  mass:
    parameters: {{scale: {{loguniform: [0.5, 2.0]}}}}
    samples: 5
    overrides: {{plant.robot.chassis_mass: scale * plant.chassis_mass}}
  noise:
    parameters: {{sigma: {{uniform: [0.0, 1.0]}}}}
    samples: 5
    overrides: {{plant.disturbance.noise: sigma, plant.disturbance.noise_seed: seed}}
"""

SPACE = """\
controller: fixed
parameters:
  controller.gains.k_x: {low: 0.5, high: 3.0, log: true}
  controller.gains.k_y: {low: 10.0, high: 100.0, log: true}
  controller.gains.k_theta: {damping: [1.0, 2.0]}
runs:
  sweep: sweep.yaml
  samples: 2
objective: {min_success: 0.5, max_saturation: 0.5}
start:
  paper: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0}
"""


def _files(tmp_path, space_text=SPACE, sweep_text=SWEEP):
    (tmp_path / "sweep.yaml").write_text(sweep_text)
    p = tmp_path / "space.yaml"
    p.write_text(textwrap.dedent(space_text))
    return str(p)


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    from backstep.sweep.engine import local_cluster

    with local_cluster(2, dashboard=None) as cluster, Client(cluster) as c:
        yield c


# -- the tuning file -------------------------------------------------------------------------------------------

BAD = [
    ("controller.gains.k_y: {low: 10.0, high: 100.0, log: true}", "controller.gains.k_y: {low: 0.0, high: 100.0}",
     r"space.yaml:4: parameters.controller.gains.k_y.low: = 0.0: expected low > 0 for a gain"),
    ("controller.gains.k_x: {low: 0.5, high: 3.0, log: true}", "controller.gains.k_x: {low: 3.0, high: 0.5}",
     r"space.yaml:3: parameters.controller.gains.k_x.high: = 0.5: expected high > low"),
    ("controller.gains.k_x: {low: 0.5, high: 3.0, log: true}", "controller.gains.k_x: {low: 0.5, hihg: 3.0}",
     r"space.yaml:3: parameters.controller.gains.k_x.hihg: unknown key; did you mean high\?"),
    ("controller.gains.k_x: {low: 0.5, high: 3.0, log: true}", "controller.gains.kx: {low: 0.5, high: 3.0}",
     r"space.yaml:3: parameters.controller.gains.kx.low: the scenario loader refuses .*unknown key"),
    ("controller.gains.k_theta: {damping: [1.0, 2.0]}", "controller.gains.k_theta: {damping: [0.5, 2.0]}",
     r"space.yaml:5: parameters.controller.gains.k_theta.damping\[0\]: = 0.5: below the damping floor"),
    ("controller.gains.k_theta: {damping: [1.0, 2.0]}", "controller.gains.k_theta: {low: 5.0, high: 40.0}",
     r"space.yaml:5: parameters.controller.gains.k_theta.low: = 5.0: the box breaks the damping floor .* = 20 at "
     r"K_y = 100"),
    ("controller.gains.k_theta: {damping: [1.0, 2.0]}",
     "controller.gains.k_theta: {damping: [1.0, 2.0]}\n  controller.wheel_pd.kp: {low: 2.0, high: 12.0}",
     r"space.yaml:6: parameters.controller.wheel_pd.kp.high: the wheel loop's gain margin is 0 at K_P = 12"),
    ("samples: 2", "samples: 2.5", r"space.yaml:8: runs.samples: = 2.5: expected draws per grid point"),
    ("objective: {min_success: 0.5, max_saturation: 0.5}", "objective: {mode: best}",
     r"space.yaml:9: objective.mode: 'best': expected iae"),
    ("  paper: {controller.gains.k_x: 1.0,", "  paper: {controller.gains.k_z: 1.0,",
     r"space.yaml:11: start.paper.controller.gains.k_z: not a tuned parameter"),
    ("runs:\n", "runs:\n  sweep: a.yaml\n", r"space.yaml:8: runs.sweep: duplicate key 'sweep'"),
]


@pytest.mark.parametrize("old,new,message", BAD, ids=[m.split(": ")[1] for _, _, m in BAD])
def test_space_errors_name_file_line_and_key(tmp_path, old, new, message):
    assert old in SPACE
    path = _files(tmp_path, SPACE.replace(old, new))
    with pytest.raises(backstep.ConfigError, match=r"^" + os.path.dirname(path) + "/" + message):
        space.load_space(path, [CIRCLE])


def test_space_default_files_load():
    for name in sorted(os.listdir(os.path.join(ROOT, "config", "tune"))):
        if name.endswith(".yaml"):
            s = space.load_space(os.path.join(ROOT, "config", "tune", name), [CIRCLE])
            assert s.params and all(p.low > 0 for p in s.params if p.log or p.damping)


def test_unknown_category_of_the_run_set(tmp_path):
    path = _files(tmp_path, SPACE.replace("  samples: 2", "  samples: 2\n  categories: [mass, nosie]"))
    s = space.load_space(path, [CIRCLE])
    with pytest.raises(backstep.ConfigError, match=r"space.yaml:9: runs.categories\[1\]: 'nosie' is not a category"):
        objective.make_run_set(s, [CIRCLE])


def test_wheel_margin_matches_the_sweeps_delay_finding():
    """The default loop (K_P 5, K_D 0.02) keeps a margin with no delay and is unstable with one period of
    delay: the sweep's finding (success 100 % at 0 ms, 0 % at 10 ms: a limit cycle)."""
    cfg = backstep.load_scenario(CIRCLE)
    assert 1.5 < space.wheel_margin(cfg.robot, 5.0, 0.02, 0.02, 0.01, 0.0) < 2.5
    assert space.wheel_margin(cfg.robot, 5.0, 0.02, 0.02, 0.01, 0.01) == 0.0
    assert 1.5 < space.wheel_margin(cfg.robot, 2.0, 0.02, 0.02, 0.01, 0.01) < 2.5  # a lower K_P keeps it
    # under a delay the box of config/tune/fixed.yaml is refused, naming the margin
    with pytest.raises(backstep.ConfigError, match=r"fixed.yaml:\d+: parameters.controller.wheel_pd.kp.high: the "
                                                   r"wheel loop's gain margin"):
        space.load_space(os.path.join(ROOT, "config", "tune", "fixed.yaml"), [CIRCLE], overrides={"sensors.delay": 0.01})


# -- a trial's score -------------------------------------------------------------------------------------------

def test_score_fails_with_a_reason_never_nan(tmp_path, monkeypatch):
    s = space.load_space(_files(tmp_path), [CIRCLE])
    runs = objective.make_run_set(s, [CIRCLE, LINE])
    assert runs.runs == 2 * 2 * 2 and runs.categories == ["mass", "noise"]
    good = objective.score(runs, s.start["paper"])
    assert good.ok and math.isfinite(good.iae) and 0 < good.success <= 1 and set(good.per_category) == {"mass", "noise"}
    assert objective.score(runs, s.start["paper"]).iae == good.iae  # the same runs for every trial
    bad = objective.score(runs, {**s.start["paper"], "controller.gains.k_y": -1.0})
    assert not bad.ok and "rejects" in bad.reason and "k_y" in bad.reason

    real = objective.kernel.simulate_runs

    def diverging(*a, **k):
        metrics, errors, batched = real(*a, **k)
        metrics[objective.IAE][1] = math.inf
        return metrics, errors, batched

    monkeypatch.setattr(objective.kernel, "simulate_runs", diverging)
    d = objective.score(runs, s.start["paper"])
    assert not d.ok and "diverged" in d.reason
    assert study.objective_values(good, s) == [good.iae]  # both floors met: the IAE itself


# -- the study -------------------------------------------------------------------------------------------------

def test_study_resume_fragment_and_failed_trials(tmp_path, client):
    import optuna

    path = _files(tmp_path)
    out = str(tmp_path / "study")
    r = study.run_tune([CIRCLE], path, out, trials=5, client=client, echo=lambda s: None)
    trials = r.study.get_trials()
    assert len(trials) == 5 and r.trials_run == 5
    assert trials[0].user_attrs["start"] == "paper" and trials[0].params["controller.gains.k_y"] == 55.0
    assert all(t.state == optuna.trial.TrialState.COMPLETE and math.isfinite(t.values[0]) for t in trials)
    first = [(t.number, t.values, t.params) for t in trials]

    # the best-gains fragment: loads with the scenario loader, reproduces the trial's score
    frag = load_fragment(r.best)
    best = min((t for t in trials if t.user_attrs["feasible"]), key=lambda t: t.values[0])
    assert frag == best.user_attrs["gains"]
    cfg = backstep.load_scenario(CIRCLE, frag)
    assert cfg.controller.backstepping.gains.k_y == pytest.approx(frag["controller.gains.k_y"], rel=1e-15)
    again = objective.score(r.runs, frag)
    assert again.iae == best.user_attrs["score"]["iae"] and study.objective_values(again, r.space) == best.values
    with open(r.report, encoding="utf-8") as f:
        report = f.read()
    for part in ("## The best", "## History", "## Parameter importance", "figures/history.png"):
        assert part in report
    assert os.path.isfile(os.path.join(out, "figures", "history.png"))

    # the same directory without --resume, or for another study: refused
    with pytest.raises(backstep.ConfigError, match="--resume continues it"):
        study.run_tune([CIRCLE], path, out, trials=5, client=client, echo=lambda s: None)
    with pytest.raises(backstep.ConfigError, match="holds another study"):
        study.run_tune([LINE], path, out, trials=5, client=client, resume=True, echo=lambda s: None)

    # a session killed with a trial running: resume fails it ("interrupted") and runs its parameters again
    st = optuna.load_study(study_name=study.STUDY_NAME, storage=study._storage(out))
    orphan = st.ask({p.name: optuna.distributions.FloatDistribution(p.low, p.high, log=p.log)
                     for p in r.space.params})
    r2 = study.run_tune([CIRCLE], path, out, trials=7, client=client, resume=True, echo=lambda s: None)
    trials = r2.study.get_trials()
    assert [(t.number, t.values, t.params) for t in trials[:5]] == first  # continued, not restarted
    assert trials[orphan.number].state == optuna.trial.TrialState.FAIL
    assert trials[orphan.number].user_attrs["fail_reason"].startswith("interrupted")
    rerun = [t for t in trials if t.user_attrs.get("rerun_of") == orphan.number]
    assert len(rerun) == 1 and rerun[0].params == orphan.params and rerun[0].state == optuna.trial.TrialState.COMPLETE
    assert sum(1 for t in trials if t.user_attrs.get("scored")) == 7


def test_a_trial_the_core_rejects_fails_on_the_cluster(tmp_path, client):
    """Pure pursuit's two lookahead bounds, each valid alone: a trial with min > max is refused by the core
    on the worker and told FAIL with the reason; the study goes on, no value is NaN."""
    import optuna

    text = SPACE.replace("controller: fixed", "controller: pure-pursuit").replace(
        """  controller.gains.k_x: {low: 0.5, high: 3.0, log: true}
  controller.gains.k_y: {low: 10.0, high: 100.0, log: true}
  controller.gains.k_theta: {damping: [1.0, 2.0]}
""", """  controller.pure_pursuit.min_lookahead_distance: {low: 0.1, high: 0.5}
  controller.pure_pursuit.max_lookahead_distance: {low: 0.2, high: 1.0}
""").replace("  paper: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0}",
             "  crossed: {controller.pure_pursuit.min_lookahead_distance: 0.45, "
             "controller.pure_pursuit.max_lookahead_distance: 0.25}")
    out = str(tmp_path / "pp")
    r = study.run_tune([CIRCLE], _files(tmp_path, text), out, trials=3, client=client, echo=lambda s: None)
    trials = r.study.get_trials()
    assert trials[0].user_attrs["start"] == "crossed"
    assert trials[0].state == optuna.trial.TrialState.FAIL and trials[0].values is None
    assert "rejects" in trials[0].user_attrs["fail_reason"]
    assert all(math.isfinite(v) for t in trials if t.values for v in t.values)
    with open(r.report, encoding="utf-8") as f:
        assert "Failed trials: 1 x circular, run 0" in f.read()


def test_cli_reports_a_bad_tuning_file(tmp_path, capsys):
    from backstep.cli import main

    path = _files(tmp_path, SPACE.replace("low: 10.0, high: 100.0", "low: -1.0, high: 100.0"))
    assert main(["tune", CIRCLE, "--space", path, "--trials", "2", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "space.yaml:4: parameters.controller.gains.k_y.low: = -1.0" in err[0]
    assert not os.path.exists(tmp_path / "o")


def test_a_missed_floor_is_penalised_and_never_the_best(tmp_path):
    import optuna

    s = space.load_space(_files(tmp_path), [CIRCLE])  # floors: success >= 0.5, saturation <= 0.5
    missed = objective.Score(True, iae=1.0, effort=1.0, success=0.4, saturation=0.6, per_category={})
    assert study.penalty(missed, s) == pytest.approx(0.2)
    assert study.objective_values(missed, s) == [pytest.approx(3.0)]
    st = optuna.create_study()
    for value, ok in ((0.1, False), (2.0, True), (3.0, True)):  # the penalised 0.5 is the least value
        sc = objective.Score(True, iae=value, effort=1.0, success=0.9 if ok else 0.1, saturation=0.0)
        trial = st.ask({"controller.gains.k_x": optuna.distributions.FloatDistribution(0.5, 3.0)})
        trial.set_user_attr("gains", {})
        study._tell(st, s, trial, sc)
    from backstep.tune.report import best_trial

    assert [t.user_attrs["feasible"] for t in st.trials] == [False, True, True]
    assert best_trial(st, s).number == 1


def test_pareto_front_and_cmaes(tmp_path, client):
    import optuna

    path = _files(tmp_path, SPACE.replace("objective: {min_success: 0.5, max_saturation: 0.5}",
                                          "objective: {mode: pareto, weights: [1.0, 0.5]}"))
    with pytest.raises(ValueError, match="cmaes optimises one objective"):
        study.run_tune([CIRCLE], path, str(tmp_path / "c"), trials=2, client=client, sampler="cmaes",
                       echo=lambda s: None)
    assert not os.path.exists(tmp_path / "c")  # refused before anything is written
    r = study.run_tune([CIRCLE], path, str(tmp_path / "p"), trials=5, client=client, echo=lambda s: None)
    front = r.study.best_trials
    assert front and all(len(t.values) == 2 for t in front)
    assert load_fragment(r.best) in [t.user_attrs["gains"] for t in front]  # the chosen point is on the front
    with open(r.report, encoding="utf-8") as f:
        assert "## Pareto front" in f.read()
    assert os.path.isfile(os.path.join(str(tmp_path / "p"), "figures", "pareto.png"))

    r = study.run_tune([CIRCLE], _files(tmp_path), str(tmp_path / "cma"), trials=4, client=client,
                       sampler="cmaes", echo=lambda s: None)
    assert sum(t.state == optuna.trial.TrialState.COMPLETE for t in r.study.get_trials()) == 4


def test_a_killed_worker_loses_no_trial(tmp_path):
    """A worker process SIGKILLed in the middle of the study (its task running, or its result not yet
    fetched): the nanny starts a new one, Dask runs the task again, and every trial is scored, with the
    score its gains give when scored again in this process."""
    import signal
    import time

    import optuna
    from distributed import Client

    from backstep.sweep.engine import local_cluster

    path = _files(tmp_path, SPACE.replace("samples: 2", "samples: 8"), SWEEP.replace("duration: 4", "duration: 12"))
    out = str(tmp_path / "study")
    killed = []

    with local_cluster(2, dashboard=None) as cluster, Client(cluster) as c:
        def kill_one(trial, n):
            if killed or n != 2:
                return
            mine = lambda keys: [k for k in keys if str(k).startswith("backstep-tune-")]  # noqa: E731
            for _ in range(200):  # a worker that runs one of the study's tasks, else one that holds a result
                busy = [w for w, keys in c.processing().items() if mine(keys)]
                busy = busy or [w for w, keys in c.has_what().items() if mine(keys)]
                if busy:
                    pid = c.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
                time.sleep(0.005)
            raise AssertionError("no worker held a task of the study to kill")

        r = study.run_tune([CIRCLE], path, out, trials=6, client=c, echo=lambda s: None, report=False,
                           on_trial=kill_one)
        assert len(killed) == 1
        c.wait_for_workers(2, timeout=60)  # the nanny replaced it
        assert killed[0] not in c.run(os.getpid).values()

    trials = r.study.get_trials()
    assert r.trials_run == 6 and len(trials) == 6
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials), [t.user_attrs.get("fail_reason")
                                                                               for t in trials]
    for t in trials:  # nothing lost or changed by the kill: each score is its gains' score
        again = objective.score(r.runs, t.user_attrs["gains"])
        assert again.ok and again.iae == t.user_attrs["score"]["iae"]
