# Issue 13: a 0.5 s sensor blackout at 0.5 m/s on the paper's line. After
# 0.1 s without a valid measurement the watchdog brakes the robot to rest at
# controller.limits.accel_max (5 m/s^2: 2.5 cm), holds it, and tracking
# resumes when the measurements return.
name: blackout
duration: 12.0
initial_pose: [0.0, 0.0, 0.7853981633974483]
trajectory:
  type: linear
  start: [0.0, 0.0]
  heading: 0.7853981633974483
  speed: 0.5
robot: ../robot.yaml
sensors:
  blackout: [5.0, 5.5]          # [t_start, t_end) [s]: every measurement lost
controller:
  watchdog:
    timeout: 0.1                # [s]
