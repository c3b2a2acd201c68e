"""A parameter study in ten lines: position IAE over K_y (K_theta kept at critical damping)."""
import pathlib

import backstep

scenario = pathlib.Path(__file__).resolve().parents[2] / "config/scenarios/sinusoidal.yaml"
for k_y in (5, 15, 55, 150, 400):
    gains = {"controller.gains.k_y": k_y, "controller.gains.k_theta": 2 * k_y ** 0.5}
    r = backstep.simulate(scenario, "fixed", gains)
    print(f"K_y {k_y:5g}  K_theta {2 * k_y ** 0.5:5.1f}  position IAE {r.metrics['position_iae_m_s']:.3f} m s")
