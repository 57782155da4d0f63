# A fault type added as data only (no code): the pink bar slips out of the
# gripper as the robot lowers it onto its place (step 6).  The monitor sees
# it with the forearm camera ("slipped", declared in the faults file below),
# the robot asks with the dialogue declared beside it, the human says
# "yes" and puts the bar back, and the robot places it on its second try.
name: slipped
description: A new fault type, its dialogue and this scenario, all data; the pink bar slips at step 6.
tree: ../trees/eket.yaml
scene: ../../sim/scenes/eket.yaml
faults: ../extensions/slipped/faults.yaml
dialogues: ../extensions/slipped/dialogues
robot_voice: en-us
needs_human: []
human:
  - {when: {object: pink_bar, event: step, step: 6}, do: take_from_gripper}
  - {when: {object: pink_bar, event: issue, issue: slipped}, do: put_back}
  - {when: {object: purple_top, event: issue, issue: unreachable}, do: hand_over}
answers:
  - {object: pink_bar, issue: slipped, say: [yes]}
  - {object: purple_top, issue: unreachable, wav: [../../audio_fixtures/yes_gb_175.wav]}
expect:
  faults:
    - [pink_bar, slipped, robot_retry]
    - [purple_top, unreachable, robot_finish]
  placed: [green_leg, pink_bar, yellow_bar, blue_leg, purple_top]
