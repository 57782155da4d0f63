# The EKET scene with two PR2s facing each other across the table: robot A
# at the origin as in eket.yaml (x forward, y to its left, z up), robot B at
# the far side, turned to face it.  Coordinates are the world's (A's base
# frame).  The table is 1.0 m deep and each arm reaches 0.86 m from its
# shoulder, so the two reach spheres do not meet: the workspace rule is
# that the robots' workspaces are disjoint (checked when the world loads),
# and no arm can touch the other robot.  Each part lies, and is placed,
# within one robot's reach: green_leg, pink_bar, blue_leg and orange_top on
# A's side, yellow_bar and purple_top on B's.  purple_top is beyond A's
# reach, as in the paper's scenario.
table:
  position: [0.9, 0.0, 0.0]
  yaw_deg: 90
  size: [1.0, 1.5]
  top_z: 0.625
robot:
  torso_lift: 0.30
  head_pan: -0.1
  head_tilt: 1.0
  reach_radius: 0.86
robots:
  A: {x: 0.0, y: 0.0, yaw_deg: 0}
  B: {x: 1.80, y: 0.0, yaw_deg: 180}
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
    start: {x: 1.26, y: -0.14}
    place: {x: 1.28, y: 0.14}
  purple_top:
    size: [0.14, 0.05, 0.025]
    color: [0.55, 0.10, 0.85]
    mass: 0.12
    start: {x: 1.30, y: 0.32, yaw_deg: 90}
    place: {x: 1.25, y: -0.02, yaw_deg: 90}
  orange_top:
    size: [0.14, 0.05, 0.025]
    color: [1.00, 0.45, 0.00]
    mass: 0.12
    start: {x: 0.43, y: 0.36, yaw_deg: 90}
    place: {x: 0.66, y: -0.08, yaw_deg: 90}
