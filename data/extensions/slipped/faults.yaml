# The paper's four faults and a fifth, declared as data only: "slipped", a
# part that leaves the gripper while the robot lowers it onto its place
# (step 6), which the shipped "dropped" (steps 4-5) does not watch.  Its
# dialogue is dialogues/slipped.yaml beside this file.
# Steps are the paper's eight: 1 above pick, 2 to pick, 3 close gripper,
# 4 back above pick, 5 above place, 6 to place, 7 open gripper, 8 back above
# place; step 0 is "started, not yet moving".  A fault is watched from
# from_step to to_step (inclusive) and fires at most once per activation.
#   check          what it looks at (sim/monitor.py, CHECKS)
#   gripper_closed only once the gripper has been closed
#   pauses         false for a minor fault: talk, but keep the tree running
faults:
  - name: unreachable
    from_step: 0
    to_step: 0
    check: beyond_reach         # head camera: part farther from r_shoulder_pan_link than the arm reaches
    pauses: true
  - name: missed
    from_step: 1
    to_step: 4
    gripper_closed: true
    check: never_held           # forearm camera: no part at the tool point since the gripper closed
    pauses: true
  - name: dropped
    from_step: 4
    to_step: 5
    check: lost_from_gripper    # forearm camera: the part seen held is no longer at the tool point
    pauses: true
  - name: positioning
    from_step: 5
    to_step: 5
    check: needs_human          # the part is on the needs_human list below
    pauses: false
  - name: slipped
    description: The part slipped out of the gripper while the robot lowered it onto its place.
    from_step: 6
    to_step: 6
    check: lost_from_gripper    # forearm camera: the part seen held is no longer at the tool point
    frames: 2                   # two frames in a row: the fingers' contact with the table must not count
    pauses: true
    dialogue: slipped

# parts a human has to align while the robot places them (the paper's yellow bar and blue leg)
needs_human: [yellow_bar, blue_leg]

# forearm checks run at most this often (simulated seconds) to keep each control cycle cheap
forearm_period_s: 0.02
# consecutive not-held forearm frames before missed fires
confirm_frames: 2
# dropped: frames in a row in which the part's coverage of the tool window fell
# under the held threshold, or under drop_ratio of its running level
lost_frames: 1
drop_ratio: 0.8
