"""simulate_batch(): every run equal to simulate()'s, as columns; the input forms; errors; the GIL."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

import backstep


def quick(overrides=None):
    """Short runs with a short identification run (adaptive-nn pre-trains per robot)."""
    o = {"duration": 3.0, "controller.direct_model.pretrain.duration": 20,
         "controller.direct_model.pretrain.epochs": 2}
    o.update(overrides or {})
    return o


def perturbed(n):
    rng = np.random.default_rng(3)
    return [quick({"initial_pose": [float(rng.uniform(-1, 1)), float(rng.uniform(-2.5, -0.5)),
                                    float(rng.uniform(-3, 3))],
                   "controller.gains.k_y": float(rng.uniform(5, 60)),
                   "plant.robot.chassis_mass": float(rng.uniform(14, 22))}) for _ in range(n)]


def assert_same_metrics(batch_metrics, i, metrics):
    for key, value in metrics.items():
        got = batch_metrics[key][i]
        if value is None:
            assert math.isnan(got), key
        else:
            assert got == value, f"{key}: run {i}: {got!r} vs simulate {value!r}"


@pytest.mark.parametrize("controller", backstep._core.controller_types())
def test_every_run_equals_simulate(scenarios, controller):
    base = scenarios / "circular_mismatch.yaml"
    sets = perturbed(5)
    res = backstep.simulate_batch(base, controller, overrides=sets, logs=True)
    assert len(res) == 5 == len(res.logs)
    assert set(res.metrics) == set(backstep.simulate(base, controller, quick()).metrics) | {"faults"}
    for i, o in enumerate(sets):
        r = backstep.simulate(base, controller, o)
        assert_same_metrics(res.metrics, i, r.metrics)
        assert res.metrics["faults"][i] == r.faults
        assert np.array_equal(res.logs[i].array, r.log.array), f"run {i}: logs differ"
        assert tuple(res.logs[i]) == tuple(r.log)
        assert res.controllers[i] == r.controller == controller
    # The kernel runs these three; the computed-torque controllers go through the scalar core.
    assert bool(res.batched.all()) == (controller in ("fixed", "adaptive-exact", "adaptive-nn"))
    assert res.metrics["samples"].dtype == np.int64 and res.metrics["faults"].dtype == np.int64


def test_a_list_of_paths_dicts_and_configs(scenarios):
    cfg = backstep.load_scenario(scenarios / "linear.yaml", quick())
    as_dict = {"name": "from-dict", "duration": 2.0, "trajectory": {"type": "circular", "radius": 2.0}}
    runs = [scenarios / "circular.yaml", str(scenarios / "sinusoidal.yaml"), as_dict, cfg]
    res = backstep.simulate_batch(runs)  # each scenario's own controller
    assert len(res) == 4 and not res.logs
    assert res.scenarios == ["circular", "sinusoidal", "from-dict", "linear"]
    for i, s in enumerate(runs):
        assert_same_metrics(res.metrics, i, backstep.simulate(s, None).metrics)
    core = list(backstep._core.controller_types())
    mixed = backstep.simulate_batch(scenarios / "linear.yaml", overrides=[quick({"controller.type": t}) for t in core])
    assert mixed.controllers == core


@pytest.mark.parametrize("controller", backstep._core.external_command_types())
def test_a_controller_driven_from_python_is_refused(scenarios, controller):
    # Its planner runs in Python each period: the core alone would hold a zero command.
    with pytest.raises(ValueError, match=f"run 0: controller '{controller}' is driven from Python.*backstep.simulate"):
        backstep.simulate_batch([scenarios / "linear.yaml"], controller)
    # A scenario file cannot name it (the loader takes the core's controllers only).
    with pytest.raises(backstep.ConfigError, match=controller):
        backstep.simulate_batch(scenarios / "linear.yaml", overrides=[quick({"controller.type": controller})])


def test_the_result_keeps_its_logs_alive(scenarios):
    logs = backstep.simulate_batch(scenarios / "circular.yaml", overrides=[quick(), quick()], logs=True).logs
    import gc

    gc.collect()
    assert logs[1]["x"].shape == (300,) and not logs[1].array.flags.writeable


def test_bad_input(scenarios):
    base = scenarios / "circular.yaml"
    with pytest.raises(ValueError, match="controller.type = nope"):
        backstep.simulate_batch(base, "nope", overrides=[quick()])
    with pytest.raises(backstep.ConfigError, match="controller.gains.k_y"):
        backstep.simulate_batch(base, overrides=[quick(), quick({"controller.gains.k_y": -1})])
    with pytest.raises(TypeError, match="list of override sets"):
        backstep.simulate_batch(base, overrides={"controller.gains.k_y": 5})
    with pytest.raises(TypeError, match="one base scenario"):
        backstep.simulate_batch([base, base], overrides=[quick()])
    with pytest.raises(TypeError, match="a list of scenarios"):
        backstep.simulate_batch(base)
    assert len(backstep.simulate_batch([])) == 0


def test_pretraining_is_shared_between_runs_and_calls(scenarios):
    backstep.batch_clear_pretraining_cache()
    before = backstep.batch_pretraining_count()
    sets = [quick({"initial_pose": [0.1 * i, -1.5, 0.0]}) for i in range(6)]
    backstep.simulate_batch(scenarios / "circular.yaml", "adaptive-nn", overrides=sets)
    assert backstep.batch_pretraining_count() - before == 1  # one robot
    other = [quick({"plant.robot.chassis_mass": 20.0})] * 2
    backstep.simulate_batch(scenarios / "circular.yaml", "adaptive-nn", overrides=sets + other)
    assert backstep.batch_pretraining_count() - before == 2  # only the new robot


def test_the_loop_releases_the_gil(scenarios):
    configs = [backstep.scenario_config(scenarios / "circular.yaml")] * 128
    span = []

    def work():
        t0 = time.perf_counter()
        backstep.simulate_batch(configs, "fixed")
        span.extend([t0, time.perf_counter()])

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0)
    worker.join()
    t0, t1 = span
    # The middle half of the call is inside the C++ loop; with the GIL held there
    # this thread could not tick at all then.
    middle = [t for t in ticks if t0 + 0.25 * (t1 - t0) < t < t1 - 0.25 * (t1 - t0)]
    assert len(middle) > 10, f"{len(middle)} ticks in the middle of a {t1 - t0:.3f} s call"
