# The EKET scene: a PR2 at the origin (x forward, y to its left, z up) in
# front of a table, six coloured cabinet parts lying on it.  start is where
# a part lies at the beginning, place where the robot must put it.  size is
# length (part x), width across the gripper's fingers (part y), height, in m.
# Scenario constraints (paper, section 4.1): pink_bar starts closer to the
# gripper than yellow_bar, purple_top closer than orange_top, and
# purple_top lies beyond the arm's reach (the human hands it over).
table:
  position: [0.9, 0.0, 0.0]
  yaw_deg: 90
  size: [1.0, 1.5]
  top_z: 0.625
robot:
  torso_lift: 0.30
  head_pan: -0.1
  head_tilt: 1.0
  # gripper pointing down, torso at 0.30: every point within this distance of
  # r_shoulder_pan_link at working heights (table to 0.13 m above) has an IK
  # solution with this IK (measured on a grid; 0.88 let 4 unsolvable points through)
  reach_radius: 0.86
parts:
  green_leg:
    size: [0.16, 0.04, 0.04]
    color: [0.10, 0.75, 0.20]
    mass: 0.15
    start: {x: 0.50, y: -0.56}
    place: {x: 0.52, y: -0.30}
  blue_leg:
    size: [0.16, 0.04, 0.04]
    color: [0.10, 0.30, 0.90]
    mass: 0.15
    start: {x: 0.54, y: 0.05}
    place: {x: 0.52, y: -0.06}
  pink_bar:
    size: [0.20, 0.03, 0.03]
    color: [0.95, 0.30, 0.65]
    mass: 0.10
    start: {x: 0.56, y: -0.44}
    place: {x: 0.52, y: -0.22}
  yellow_bar:
    size: [0.20, 0.03, 0.03]
    color: [0.95, 0.85, 0.05]
    mass: 0.10
    start: {x: 0.54, y: 0.14}
    place: {x: 0.52, y: -0.14}
  purple_top:
    size: [0.14, 0.05, 0.025]
    color: [0.55, 0.10, 0.85]
    mass: 0.12
    start: {x: 0.84, y: -0.10}
    place: {x: 0.66, y: -0.28, yaw_deg: 90}
  orange_top:
    size: [0.14, 0.05, 0.025]
    color: [1.00, 0.45, 0.00]
    mass: 0.12
    start: {x: 0.43, y: 0.36, yaw_deg: 90}
    place: {x: 0.66, y: -0.08, yaw_deg: 90}
