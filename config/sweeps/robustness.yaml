# The default robustness study (`make sweep`): every controller of the core
# (the paper's five and regulated pure pursuit; the NMPC, planned in Python,
# is too slow for a sweep) against perturbed starts, plants, torques and
# sensors on three of the paper's paths, about 12 000 runs. Format: config/sweeps/README.md. Every run of a case (one
# perturbation) is made with each controller, so they are compared on the
# same perturbations; a case's random draws come from the seed and its index.
title: Robustness of every controller
description: >
  Monte Carlo study of the paper's claims: zero tracking error regardless of
  the initial position, and robustness to model uncertainty, measured by the
  success rate per perturbation category and the robustness score (the mean
  of the category success rates).
seed: 20090614

scenarios:                       # label: scenario file (relative to this file)
  circular: ../scenarios/circular.yaml
  linear: ../scenarios/linear.yaml
  sinusoidal: ../scenarios/sinusoidal.yaml

controllers: all                 # the core's: fixed, adaptive-exact, adaptive-nn, computed-torque, nn-computed-torque, pure-pursuit

success:                         # a run succeeds when all hold
  position_tolerance: 0.05       # [m] max true position error over the last 20 % of the run
  max_faults: 0                  # controller periods that faulted
  max_saturated_fraction: 0.2    # of the periods with a wheel at its torque limit

batch:
  seconds: 0.5                   # a task's estimated length (batches of runs, one Dask task each)

categories:
  initial_pose:
    description: start on a ring round the reference's start point, with a heading error
    label: distance from the reference's start [m]
    parameters:
      radius: [0.0, 0.5, 1.0, 2.0, 3.5, 5.0]                        # [m]
      heading_error: {linspace: [0.0, 3.141592653589793, 5]}         # [rad], 0 to pi
      bearing: {uniform: [-3.141592653589793, 3.141592653589793]}   # [rad], where on the ring
    samples: 4                   # bearings per (radius, heading error)
    magnitude: radius
    overrides:
      initial_pose: [ref.x + radius * cos(bearing), ref.y + radius * sin(bearing), ref.theta + heading_error]

  mass:
    description: plant chassis mass x scale (a payload); the controller keeps the nominal model
    label: chassis mass scale
    parameters: {scale: {loguniform: [0.5, 4.0]}}   # up to a payload of three times the chassis
    samples: 42
    overrides: {plant.robot.chassis_mass: scale * plant.chassis_mass}

  inertia:
    description: plant chassis yaw inertia x scale (the wheels' inertias are bounded by their mass and radius)
    label: chassis inertia scale
    parameters: {scale: {loguniform: [0.5, 4.0]}}
    samples: 42
    overrides: {plant.robot.chassis_inertia: scale * plant.chassis_inertia}

  wheel_radius:
    description: plant wheel radius x scale (the controller's inverse kinematics keeps the nominal one)
    label: wheel radius scale
    parameters: {scale: {uniform: [0.8, 1.2]}}
    samples: 42
    overrides: {plant.robot.wheel_radius: scale * plant.wheel_radius}

  half_track:
    description: plant half-track x scale
    label: half-track scale
    parameters: {scale: {uniform: [0.8, 1.2]}}
    samples: 42
    overrides: {plant.robot.half_track: scale * plant.half_track}

  com_offset:
    description: plant centre-of-mass offset ahead of the axle x scale (nominal 5 cm)
    label: COM offset scale
    parameters: {scale: {uniform: [0.0, 4.0]}}
    samples: 42
    overrides: {plant.robot.com_offset: scale * plant.com_offset}

  friction:
    description: viscous wheel friction the controllers do not model
    label: viscous friction [N m s/rad]
    parameters: {b: {uniform: [0.0, 1.0]}}
    samples: 42
    overrides: {plant.friction.viscous: b}

  load_torque:
    description: a constant load torque on both wheels from t = 0 (a slope, a tow), either sign
    label: load torque per wheel [N m]
    parameters:
      torque: {uniform: [0.0, 4.0]}
      sign: {choice: [-1, 1]}      # braking or pushing
    samples: 42
    overrides: {plant.disturbance.bias: [sign * torque, sign * torque]}

  torque_step:
    description: a push, a torque step on both wheels for 0.5 s, between 30 % and 60 % of the run
    label: push torque per wheel [N m]
    parameters:
      torque: {uniform: [0.0, 10.0]}
      sign: {choice: [-1, 1]}
      at: {uniform: [0.3, 0.6]}     # of the run's duration; the robot must recover by 80 %
    samples: 42
    overrides:
      plant.disturbance.step_time: at * duration
      plant.disturbance.step_duration: 0.5
      plant.disturbance.step_torque: [sign * torque, sign * torque]

  torque_ripple:
    description: a sinusoidal torque disturbance on each wheel, random frequency and phases
    label: ripple amplitude per wheel [N m]
    parameters:
      amplitude: {uniform: [0.0, 3.0]}
      frequency: {loguniform: [0.2, 5.0]}
      phase_r: {uniform: [0.0, 6.283185307179586]}
      phase_l: {uniform: [0.0, 6.283185307179586]}
    samples: 42
    overrides:
      plant.disturbance.amplitude: [amplitude, amplitude]
      plant.disturbance.frequency: frequency
      plant.disturbance.phase: [phase_r, phase_l]

  torque_noise:
    description: Gaussian torque noise on each wheel, a new sample every control period
    label: torque noise sigma per wheel [N m]
    parameters: {sigma: {uniform: [0.0, 3.0]}}
    samples: 42
    overrides: {plant.disturbance.noise: sigma, plant.disturbance.noise_seed: seed}

  sensor_noise:
    description: Gaussian noise on the measured pose and velocity (the criterion reads the true error)
    label: noise scale (1 = 5 mm, 5 mm, 0.01 rad; 0.02 m/s, 0.02 rad/s)
    parameters: {scale: {uniform: [0.0, 4.0]}}
    samples: 42
    overrides:
      sensors.pose_noise: [0.005 * scale, 0.005 * scale, 0.01 * scale]
      sensors.velocity_noise: [0.02 * scale, 0.02 * scale]
      sensors.seed: seed

  delay:
    description: the measurement the controller gets is this many control periods old
    label: measurement delay [control periods of 10 ms]
    parameters: {periods: {integers: [0, 10]}}
    samples: 42
    overrides: {sensors.delay: periods * control_period}

  dropout:
    description: measurements lost at random (NaN; the controller's fault path runs)
    label: dropout probability per period
    parameters: {p: {uniform: [0.0, 0.2]}}
    samples: 42
    success: {max_faults: null}      # a lost measurement is a faulted period by design
    overrides: {sensors.dropout: p, sensors.seed: seed}
