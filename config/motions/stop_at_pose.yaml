# Issue 13: a goal at rest, (0, 0) facing +x, with the robot 0.2 m to the
# side and 30 degrees off. The reference arrived before t = 0 and rests
# from the start, so only the posture law acts.
name: stop_at_pose
duration: 15.0
initial_pose: [0.0, 0.2, 0.5235987755982988]
trajectory:
  type: waypoints
  interpolation: cubic
  motion: forward
  points:
    - [-2.0, -1.0, 0.0]
    - [-0.001, 0.0, 0.0]
robot: ../robot.yaml
