"""A control loop written in Python around the C++ controller: your own
robot, your own disturbances.

The plant is backstep's rigid-body model, but the loop is yours: here the
robot crosses a slippery patch (each wheel delivers only part of its
torque there), gets a shove sideways at t = 12 s, and its odometry is
noisy. The controller is whatever the scenario names (``--controller``
overrides), stepped once per period exactly as a robot's control thread
would step it.

    python examples/python/custom_loop.py [--controller adaptive-exact]

Prints the tracking error before the shove, right after it and at the end,
and exits 0 when the robot has recovered to within 5 cm.
"""

import argparse
import pathlib

import numpy as np

import backstep

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(ROOT / "config/scenarios/circular.yaml"))
    parser.add_argument("--controller", default="fixed", choices=backstep.controller_types())
    args = parser.parse_args()

    cfg = backstep.load_scenario(args.scenario)
    controller = backstep.make_controller(cfg, args.controller)
    reference = backstep.make_trajectory(cfg.trajectory)
    plant = backstep.Plant(backstep.plant_params(cfg))
    dt, rng = cfg.control_period, np.random.default_rng(1)

    state = np.r_[cfg.initial_pose, cfg.initial_velocity]
    controller.reset(state)
    errors = {}
    for k in range(int(round(cfg.duration / dt))):
        t = k * dt
        measured = state + rng.normal(0.0, [2e-3, 2e-3, 2e-3, 5e-3, 1e-2])  # noisy odometry
        out = controller.step(reference.sample(t), measured, dt)
        torque = np.zeros(2) if backstep.is_fault(out.status) else out.torque
        if 1.0 < state[0] < 1.5:  # a slippery patch: the wheels grip at 40 %
            torque = 0.4 * torque
        if abs(t - 12.0) < dt / 2:  # a shove: 20 cm to the robot's left
            state[:2] += 0.2 * np.array([-np.sin(state[2]), np.cos(state[2])])
        state, status = plant.step(state, torque, t, dt)
        for name, at in (("before the shove", 11.99), ("after the shove", 12.01), ("at the end", cfg.duration - dt)):
            if abs(t - at) < dt / 2:
                errors[name] = float(np.hypot(*out.error[:2]))
    for name, e in errors.items():
        print(f"{args.controller}: position error {name}: {e * 100:.1f} cm")
    return 0 if errors["at the end"] < 0.05 else 1


if __name__ == "__main__":
    raise SystemExit(main())
