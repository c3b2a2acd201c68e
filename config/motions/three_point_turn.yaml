# Issue 13: a three-point turn, two cusps. Forwards up to the left, backwards
# down to the right, forwards again: with motion auto the reference comes to
# rest at each cusp and turns round without a heading jump, then rests at
# the end (the posture law holds the final pose).
name: three_point_turn
duration: 16.0
initial_pose: [0.0, 0.0, 0.0]
trajectory:
  type: waypoints
  interpolation: cubic
  motion: auto
  points:                       # [t s, x m, y m]
    - [0.0, 0.0, 0.0]
    - [4.0, 1.5, 0.8]
    - [8.0, 1.2, -0.3]
    - [12.0, 2.2, 0.8]
robot: ../robot.yaml
