# The sweep-engine benchmark's workload (bench/sweep_scaling.py, make bench-sweep-engine):
# 2 400 runs of the circle (40 s each) with three controllers whose runs cost
# about the same (adaptive-nn's pre-training would dominate the loop).
title: Sweep engine benchmark
seed: 1
scenarios: {circular: ../config/scenarios/circular.yaml}
controllers: [fixed, adaptive-exact, computed-torque]
batch: {seconds: 0.25}              # 48 tasks, so the last one is a small part of the whole
categories:
  mass:
    parameters: {scale: {loguniform: [0.5, 2.0]}}
    samples: 400
    overrides: {plant.robot.chassis_mass: scale * plant.chassis_mass}
  initial_pose:
    parameters:
      radius: {uniform: [0.0, 3.0]}
      bearing: {uniform: [-3.141592653589793, 3.141592653589793]}
    samples: 400
    overrides: {initial_pose: [ref.x + radius * cos(bearing), ref.y + radius * sin(bearing), ref.theta]}
