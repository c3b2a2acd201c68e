"""Sweep files: the plan they make (cases, seeds, batches) and one clear error, with file, line and key,
for each kind of mistake."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import backstep
from backstep.sweep import load_sweep, make_plan
from backstep.sweep.expressions import Expression, ExpressionError

GOOD = """\
seed: 3
scenarios: {{circular: {scenarios}/circular.yaml}}
controllers: [fixed, adaptive-exact]
overrides: {{duration: 1.0}}
categories:
  initial_pose:
    parameters:
      radius: [0.0, 2.0]
      heading_error: {{linspace: [0.0, 3.141592653589793, 3]}}
      bearing: {{uniform: [-3.14, 3.14]}}
    samples: 2
    overrides:
      initial_pose: [ref.x + radius * cos(bearing), ref.y + radius * sin(bearing), ref.theta + heading_error]
  friction:
    parameters: {{b: {{uniform: [0.0, 0.5]}}}}
    samples: 4
    overrides: {{plant.friction.viscous: b}}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(text)
    return path


def test_the_plan_enumerates_cases_with_seeded_draws(tmp_path, scenarios):
    plan = make_plan(load_sweep(write(tmp_path, GOOD.format(scenarios=scenarios))))
    # initial_pose: 2 radii x 3 headings x 2 draws = 12 cases; friction 4; x 2 controllers
    assert plan.runs == (12 + 4) * 2
    c = plan.columns
    assert list(c["controller"][:4]) == ["fixed", "adaptive-exact", "fixed", "adaptive-exact"]
    assert np.array_equal(c["case"], np.repeat(np.arange(16), 2))
    ref = [0.0, -1.5, 0.0]  # circular.yaml's reference at t = 0
    for i in range(0, 24, 2):
        r, h, b = c["p.radius"][i], c["p.heading_error"][i], c["p.bearing"][i]
        pose = plan.overrides[i]["initial_pose"]
        assert pose == pytest.approx([ref[0] + r * math.cos(b), ref[1] + r * math.sin(b), ref[2] + h])
        assert plan.overrides[i] == plan.overrides[i + 1]  # the same case for both controllers
        assert -3.14 <= b <= 3.14
        assert plan.overrides[i]["duration"] == 1.0
    assert sorted(set(c["p.heading_error"][:24])) == pytest.approx([0, math.pi / 2, math.pi])
    # Case k's draws are SeedSequence(seed, spawn_key=(k,))'s, whatever else is in the file.
    rng = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(13,)))
    assert plan.overrides[26]["plant.friction.viscous"] == rng.uniform(0.0, 0.5)
    assert np.isnan(c["p.b"][0]) and np.isnan(c["p.radius"][26])
    # Every run is in exactly one batch; a batch is one scenario, category and controller.
    runs = np.concatenate([b.runs for b in plan.batches])
    assert sorted(runs.tolist()) == list(range(plan.runs))
    for b in plan.batches:
        assert {c["controller"][i] for i in b.runs} == {b.controller}
        assert {c["category"][i] for i in b.runs} == {b.category}
    # The plan, and so its fingerprint, is the same when made again; another seed changes both.
    again = make_plan(load_sweep(write(tmp_path, GOOD.format(scenarios=scenarios))))
    assert again.fingerprint == plan.fingerprint and again.overrides == plan.overrides
    other = make_plan(load_sweep(write(tmp_path, GOOD.format(scenarios=scenarios).replace("seed: 3", "seed: 4"))))
    assert other.fingerprint != plan.fingerprint


def test_expressions_are_arithmetic_only():
    assert Expression("2 * a + sin(pi / 2) - robot.half_track")({"a": 1.5, "robot.half_track": 0.24}) == \
        pytest.approx(3.76)
    assert Expression("[a, -a ** 2]")({"a": 3}) == [3, -9]
    for bad in ("__import__('os')", "a.__class__", "(lambda: 1)()", "a if a else 2", "open('x')", "[x for x in a]",
                "a[0]", "a ==", "f'{a}'"):
        with pytest.raises(ExpressionError):
            Expression(bad)({"a": 1})


# (what is wrong, a replacement of one line of GOOD, the line it is on, what the error must say)
BAD = [
    ("unknown top key", ("seed: 3", "sead: 3"), 1, "sead: unknown key; did you mean seed?"),
    ("seed not an integer", ("seed: 3", "seed: three"), 1, "seed: expected a seed in [0, 2^63) (an integer)"),
    ("no such scenario", ("circular: {scenarios}/circular.yaml", "circular: nowhere.yaml"), 2,
     "scenarios.circular: nowhere.yaml: no such scenario file"),
    ("unknown controller", ("[fixed, adaptive-exact]", "[fixed, adaptive]"), 3,
     "controllers[1]: 'adaptive' is not a controller"),
    ("unknown distribution", ("{{uniform: [-3.14, 3.14]}}", "{{unifrom: [-3.14, 3.14]}}"), 10,
     "categories.initial_pose.parameters.bearing.unifrom: unknown kind; did you mean uniform?"),
    ("low above high", ("{{uniform: [0.0, 0.5]}}", "{{uniform: [0.5, 0.0]}}"), 15,
     "categories.friction.parameters.b.uniform: = [0.5, 0.0]: expected [low, high] with low <= high"),
    ("grid of strings", ("radius: [0.0, 2.0]", "radius: [0.0, two]"), 8,
     "categories.initial_pose.parameters.radius[1]: expected a number, got str 'two'"),
    ("unknown name in an expression", ("plant.friction.viscous: b}}", "plant.friction.viscous: 2 * bb}}"), 17,
     "categories.friction.overrides.plant.friction.viscous: '2 * bb': unknown name 'bb'"),
    ("not an expression", ("plant.friction.viscous: b}}", "plant.friction.viscous: b +}}"), 17,
     "categories.friction.overrides.plant.friction.viscous: 'b +' is not an expression"),
    ("unknown scenario key", ("plant.friction.viscous: b}}", "plant.friction.viscus: b}}"), 17,
     "categories.friction.overrides: in scenario circular, case 12 (b = "),
    ("value out of the key's range", ("plant.friction.viscous: b}}", "plant.friction.viscous: b - 1}}"), 17,
     "expected a number >= 0"),
    ("magnitude not a parameter", ("    samples: 4", "    samples: 4\n    magnitude: c"), 17,
     "categories.friction.magnitude: 'c' is not a parameter of this category"),
    ("reserved parameter name", ("radius: [0.0, 2.0]", "seed: [0.0, 2.0]"), 8, "'seed' is a reserved name"),
    ("duplicate key", ("    samples: 4", "    samples: 4\n    samples: 5"), 17, "duplicate key 'samples'"),
    ("not YAML", ("seed: 3", "seed: [3"), 0, "not valid YAML"),
    ("a category without overrides", ("    overrides: {{plant.friction.viscous: b}}", ""), 14,
     "categories.friction: missing key 'overrides'"),
]


@pytest.mark.parametrize("what, change, line, message", BAD, ids=[b[0] for b in BAD])
def test_a_bad_sweep_file_is_one_error_with_file_line_and_key(tmp_path, scenarios, what, change, line, message):
    text = GOOD.replace(change[0], change[1], 1).format(scenarios=scenarios)
    assert text != GOOD.format(scenarios=scenarios), what
    path = write(tmp_path, text)
    with pytest.raises(backstep.ConfigError) as e:
        make_plan(load_sweep(path))
    msg = str(e.value)
    assert msg.startswith(f"{path}:{line}:" if line else f"{path}:"), msg
    assert message.format(scenarios=scenarios) in msg, msg
    assert "\n" not in msg


def test_the_cli_prints_one_error_line_and_exits_2(tmp_path, scenarios):
    path = write(tmp_path, GOOD.replace("seed: 3", "sead: 3").format(scenarios=scenarios))
    proc = subprocess.run([sys.executable, "-m", "backstep", "sweep", str(path), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"backstep: error: {path}:1: sead: unknown key; did you mean seed?"
    assert not (tmp_path / "out").exists()


def test_the_default_study_is_a_valid_sweep_of_about_twelve_thousand_runs(repo):
    plan = make_plan(load_sweep(repo / "config" / "sweeps" / "robustness.yaml"))
    assert 11_500 <= plan.runs <= 12_500
    # 'all' is the core's controllers; the NMPC (planned in Python each period) is not swept.
    assert {c.type for c in plan.spec.controllers} == set(backstep._core.controller_types())
    cats = {c.name for c in plan.spec.categories}
    assert {"initial_pose", "mass", "inertia", "wheel_radius", "half_track", "com_offset", "friction",
            "load_torque", "torque_step", "torque_noise", "sensor_noise", "delay", "dropout"} <= cats
    start = [c for c in plan.spec.categories if c.name == "initial_pose"][0]
    assert max(start.grid[0].args) >= 5.0 and max(start.grid[1].args) == pytest.approx(math.pi)


# Dropout: lost measurements are faulted periods by design, so that category may lift the fault limit.
DROPOUT = """\
seed: 5
scenarios: {{circular: {scenarios}/circular.yaml}}
controllers: [fixed]
overrides: {{duration: 3.0}}
success: {{position_tolerance: 1.0, max_saturated_fraction: 0.5}}
categories:
  strict:
    parameters: {{p: [0.2]}}
    overrides: {{sensors.dropout: p, sensors.seed: 11}}
  faults_allowed:
    parameters: {{p: [0.2]}}
    success: {{max_faults: null}}
    overrides: {{sensors.dropout: p, sensors.seed: 11}}
"""


def test_a_category_may_relax_the_criterion_and_only_its_runs_are_judged_by_it(tmp_path, scenarios):
    from backstep.sweep import kernel
    from backstep.sweep.store import batch_table

    plan = make_plan(load_sweep(write(tmp_path, DROPOUT.format(scenarios=scenarios))))
    crit = {c.name: c.criterion for c in plan.spec.categories}
    assert crit["strict"].max_faults == 0 and crit["faults_allowed"].max_faults is None
    # the rest is inherited from the file's criterion
    assert crit["faults_allowed"].position_tolerance == 1.0 and crit["faults_allowed"].max_saturated_fraction == 0.5
    rows = {}
    for b in plan.batches:
        for row in batch_table(plan, b, kernel.run_batch(plan.task(b))).to_pylist():
            rows[row["category"]] = row
    # the same run (the same sensor seed, so the same dropouts) ...
    assert rows["strict"]["faults"] == rows["faults_allowed"]["faults"] > 0
    assert rows["strict"]["pass_position"] and rows["faults_allowed"]["pass_position"]
    # ... fails where faults count and succeeds where they do not
    assert not rows["strict"]["success"] and not rows["strict"]["pass_faults"]
    assert rows["faults_allowed"]["success"] and rows["faults_allowed"]["pass_faults"]


SIZED = """\
seed: 2
scenarios: {{circular: {scenarios}/circular.yaml}}
controllers: [fixed, computed-torque]
overrides: {{duration: 4.0}}
categories:
  mass:
    parameters: {{scale: [1.0, 2.0]}}
    overrides: {{plant.robot.chassis_mass: scale * plant.chassis_mass}}
  torque_noise:
    parameters: {{sigma: [0.5, 1.0]}}
    overrides: {{plant.disturbance.noise: sigma}}
"""


@pytest.mark.skipif(not hasattr(backstep, "simulate_batch"),
                    reason="the batched simulator (backstep.simulate_batch) is not in this build")
def test_tasks_are_sized_by_the_path_that_computes_them(tmp_path, scenarios):
    """The SIMD kernel's runs by its cost, the runs simulate_batch hands to the scalar core by the loop's."""
    from backstep.sweep import kernel

    plan = make_plan(load_sweep(write(tmp_path, SIZED.format(scenarios=scenarios))))
    periods = plan.bases["circular"].periods
    per_run = {(b.controller, b.category): b.estimated_seconds / len(b.runs) for b in plan.batches}
    assert per_run[("fixed", "mass")] == kernel.estimated_seconds("fixed", periods, True)
    assert per_run[("fixed", "torque_noise")] == kernel.estimated_seconds("fixed", periods, False)
    for category in ("mass", "torque_noise"):
        assert per_run[("computed-torque", category)] == kernel.estimated_seconds("computed-torque", periods, False)
    assert kernel.estimated_seconds("fixed", periods, True) < kernel.estimated_seconds("fixed", periods, False) / 5
