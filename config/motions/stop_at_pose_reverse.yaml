# Issue 13: the same goal backed into: the path is driven backwards, so the
# goal faces -x; the robot is 0.2 m to the side and 30 degrees off it.
name: stop_at_pose_reverse
duration: 15.0
initial_pose: [0.0, 0.2, 3.665191429188092]
trajectory:
  type: waypoints
  interpolation: cubic
  motion: reverse
  points:
    - [-2.0, -1.0, 0.0]
    - [-0.001, 0.0, 0.0]
robot: ../robot.yaml
