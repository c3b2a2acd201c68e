# The sweep-engine benchmark's workload (bench/sweep_scaling.py, make bench-sweep-engine):
# 12 000 runs of the circle (40 s each) with three controllers whose runs cost
# about the same (adaptive-nn's pre-training would dominate the loop). With
# the batched simulator a run costs ~1.5 ms: 2 400 runs in tasks of 0.25 s
# were 4 s of work in all, and a task's fixed costs (scheduling, the Parquet
# file) then took 39 % on two workers; tasks of about a second suit it.
title: Sweep engine benchmark
seed: 1
scenarios: {circular: ../config/scenarios/circular.yaml}
controllers: [fixed, adaptive-exact, computed-torque]
batch: {seconds: 1.0}               # 28 tasks (the cost model overestimates: ~0.6 s each)
categories:
  mass:
    parameters: {scale: {loguniform: [0.5, 2.0]}}
    samples: 2000
    overrides: {plant.robot.chassis_mass: scale * plant.chassis_mass}
  initial_pose:
    parameters:
      radius: {uniform: [0.0, 3.0]}
      bearing: {uniform: [-3.141592653589793, 3.141592653589793]}
    samples: 2000
    overrides: {initial_pose: [ref.x + radius * cos(bearing), ref.y + radius * sin(bearing), ref.theta]}
