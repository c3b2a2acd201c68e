# The comparison of the paper's Section VI (Figures 5-31): every scenario x
# controller x gain set, with its figures, tables and findings.
#
#   python -m backstep compare config/paper.yaml --out out/paper     (or `make demo`)
#
# Paths are relative to this file. Gain sets are overrides applied to each
# scenario file, written like the CLI's `--set KEY=VALUE` (keys: `backstep keys`).
title: "Fixed vs adaptive back-stepping gains: the paper's Section VI, reproduced"

scenarios:                      # the paper's four (docs/theory.md section 4)
  - scenarios/linear.yaml
  - scenarios/sinusoidal.yaml
  - scenarios/rectangular.yaml
  - scenarios/circular.yaml

extra_scenarios:                # beyond the paper, reported apart: the circle with a
  - scenarios/circular_mismatch.yaml   # heavier plant, wheel friction and a torque disturbance

controllers: all                # every name of backstep.controller_types(), or a list

gain_sets:
  paper: {}                     # the scenario's own gains: K_x 1, K_y 55 (65 rectangular), K_theta 15
  detuned:                      # a poorly tuned start: what adaptation should recover from
    controller.gains.k_x: 1
    controller.gains.k_y: 5
    controller.gains.k_theta: 2

motions:                        # the motions a robot really makes (docs/theory.md section 6):
  - motions/reverse_line.yaml   # every core controller on each, a table and the paths
  - motions/reverse_circle.yaml
  - motions/three_point_turn.yaml
  - motions/stop_at_pose.yaml
  - motions/stop_at_pose_reverse.yaml
  - motions/blackout.yaml

benchmark: benchmark            # the adaptive controllers beyond the paper's four: config/benchmark/'s
                                # paths (figure-eights, circles, S-curves, lane changes, stops,
                                # splines) and the scenarios above, fixed vs adaptive-exact and
                                # adaptive-nn, both tuner variants, both gain sets: a section of report.md

overrides: {}                   # applied to every run first, e.g. {duration: 5} for a quick look

mujoco: true                    # every run again on MuJoCo beside the plant, when backstep.mujoco's
                                # extra is installed (`make demo` installs it): a section of report.md
