# Issue 13: the paper's circle driven backwards: the robot faces the
# counter-clockwise tangent and travels clockwise at 0.5 m/s, from 0.3 m
# inside the circle and 0.2 rad off.
name: reverse_circle
duration: 30.0
initial_pose: [0.0, -1.2, 0.2]
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 1.5
  speed: -0.5                   # [m/s], negative: backwards
  start_angle: -1.5707963267948966
  direction: 1
robot: ../robot.yaml
