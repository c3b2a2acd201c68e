"""Errors come back as Python exceptions carrying the core's and the loader's messages."""

from __future__ import annotations

import numpy as np
import pytest

import backstep


def test_config_error_is_a_value_error():
    assert issubclass(backstep.ConfigError, ValueError)


def test_bad_path(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(backstep.ConfigError, match="cannot read") as e:
        backstep.simulate(missing)
    assert str(missing) in str(e.value) and e.value.file == str(missing)


def test_bad_yaml(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: [1, 2\n")
    with pytest.raises(backstep.ConfigError) as e:
        backstep.load_scenario(bad)
    assert str(e.value).startswith(str(bad)) and e.value.line >= 1


def test_bad_override_key_suggests(scenarios):
    with pytest.raises(backstep.ConfigError, match=r"did you mean controller\.gains\.k_y") as e:
        backstep.simulate(scenarios / "linear.yaml", overrides={"controller.gains.k_yy": 3})
    assert e.value.file == "overrides"  # the argument the override came from (the CLI says --set)


def test_impossible_values(scenarios):
    with pytest.raises(backstep.ConfigError, match=r"controller\.gains\.k_y = -3: expected") as e:
        backstep.simulate(scenarios / "linear.yaml", overrides={"controller.gains.k_y": -3})
    assert e.value.key == "controller.gains.k_y"
    with pytest.raises(backstep.ConfigError, match="duration"):
        backstep.simulate({"duration": -1.0, "trajectory": {"type": "linear"}})
    with pytest.raises(ValueError, match=r"robot\.wheel_spin_inertia"):
        backstep.RobotParams(wheel_spin_inertia=1.0)
    cfg = backstep.paper_scenario("linear")
    cfg.controller.backstepping.gains.k_theta = -1.0  # past the loader: the core's own check
    with pytest.raises(ValueError, match=r"controller\.gains\.k_theta = -1"):
        backstep.simulate(cfg)


def test_unknown_controller(scenarios):
    with pytest.raises(ValueError, match="expected one of") as e:
        backstep.simulate(scenarios / "linear.yaml", "nope")
    assert "nope" in str(e.value) and "fixed" in str(e.value)
    with pytest.raises(ValueError, match="nope"):
        backstep.make_controller(backstep.paper_scenario("linear"), "nope")


def test_wrong_argument_types(scenarios):
    with pytest.raises(TypeError, match="scenario"):
        backstep.simulate(42)
    with pytest.raises(TypeError, match="overrides"):
        backstep.simulate(scenarios / "linear.yaml", overrides=[1, 2])
    with pytest.raises(ValueError, match="ScenarioConfig"):
        backstep.simulate(backstep.paper_scenario("linear"), overrides={"duration": 1})
    with pytest.raises(ValueError, match="scalar"):
        backstep.simulate(scenarios / "linear.yaml", scalar="half")


def test_faults_are_statuses_not_exceptions():
    plant = backstep.Plant()
    state = np.zeros(5)
    new, status = plant.step(state, [np.nan, 0.0], 0.0, 0.01)
    assert status == backstep.Status.fault_invalid_input and np.array_equal(new, state)
    new, status = plant.step(state, [0.0, 0.0], 0.0, -0.01)
    assert status == backstep.Status.fault_invalid_dt


def _controller_and_input():
    cfg = backstep.paper_scenario("circular")
    controller = backstep.make_controller(cfg, "adaptive-exact")
    state = np.array([0.0, -1.4, 0.1, 0.2, 0.0])
    controller.reset(state)
    ref = backstep.make_trajectory(cfg.trajectory).sample(0.0)
    return controller, ref, state


@pytest.mark.parametrize("shape", [(4,), (6,), (5, 2), (1, 5, 1), ()])
def test_controller_step_rejects_a_wrong_shaped_state(shape):
    """A measured state that is not 5 numbers is a TypeError naming the argument and its shape."""
    controller, ref, _ = _controller_and_input()
    with pytest.raises(TypeError, match=r"measured_state.*5") as e:
        controller.step(ref, np.zeros(shape), 0.01)
    assert "step()" in str(e.value)


def test_controller_step_rejects_a_wrong_shaped_reference():
    with pytest.raises(TypeError, match="pose"):
        backstep.ReferenceSample(pose=[1.0, 2.0], v=0.5)
    ref = backstep.ReferenceSample()
    with pytest.raises(TypeError):
        ref.pose = np.zeros(4)
    with pytest.raises(TypeError, match="measured_state"):
        _controller_and_input()[0].step(ref, "not a state", 0.01)


@pytest.mark.parametrize("where", ["state", "pose", "v", "dt"])
def test_controller_step_with_nan_is_a_fault_with_zero_torque(where):
    """NaN anywhere: a fault status and zero torque; the controller then goes on as if it had never seen it."""
    controller, ref, state = _controller_and_input()
    twin, _, _ = _controller_and_input()
    for c in (controller, twin):
        assert not backstep.is_fault(c.step(ref, state, 0.01).status)
    bad_ref, bad_state, dt = backstep.ReferenceSample(ref.pose, ref.v, ref.omega), state.copy(), 0.01
    if where == "state":
        bad_state[3] = np.nan
    elif where == "pose":
        bad_ref.pose = [np.nan, 0.0, 0.0]
    elif where == "v":
        bad_ref.v = np.nan
    else:
        dt = np.nan
    bad = controller.step(bad_ref, bad_state, dt)
    expected = backstep.Status.fault_invalid_dt if where == "dt" else backstep.Status.fault_invalid_input
    assert backstep.is_fault(bad.status) and bad.status & expected
    np.testing.assert_array_equal(bad.torque, [0.0, 0.0])
    nxt = state + np.array([0.005, 0.0, 0.0, 0.0, 0.0])
    a, b = controller.step(ref, nxt, 0.01), twin.step(ref, nxt, 0.01)
    np.testing.assert_array_equal(a.torque, b.torque)
    np.testing.assert_array_equal(a.gains, b.gains)
    assert np.all(np.isfinite(a.torque))
