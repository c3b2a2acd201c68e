# Issue 13: the paper's line driven backwards. The robot faces pi/4 and
# travels towards 5 pi/4 at 0.5 m/s; it starts 0.28 m off the path, 0.3 rad
# off the heading. Keys: config/README.md (or `backstep keys`).
name: reverse_line
duration: 20.0
initial_pose: [0.2, -0.2, 1.0853981633974483]   # [m, m, rad]
trajectory:
  type: linear
  start: [0.0, 0.0]
  heading: 0.7853981633974483   # the robot's heading (pi/4)
  speed: -0.5                   # [m/s], negative: backwards
robot: ../robot.yaml
