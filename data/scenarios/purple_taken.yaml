# The human takes the purple top away while the robot works on the blue
# leg, so when the tree reaches its OR the only top in view is the orange one.
name: purple_taken
description: The paper's scenario, but the purple top is taken away, so the orange top is used.
tree: ../trees/eket.yaml
scene: ../../sim/scenes/eket.yaml
robot_voice: en-us
needs_human: [yellow_bar, blue_leg]
human:
  - {when: {object: pink_bar, event: step, step: 5}, do: take_from_gripper}
  - {when: {object: pink_bar, event: resolution, resolution: human_finish}, do: place}
  - {when: {object: yellow_bar, event: step, step: 4}, do: take_from_gripper}
  - {when: {object: yellow_bar, event: issue, issue: dropped}, do: put_back}
  - {when: {object: yellow_bar, event: issue, issue: positioning}, do: hold}
  - {when: {object: blue_leg, event: step, step: 2}, do: move_part, xyz: [0.58, 0.12]}
  - {when: {object: blue_leg, event: issue, issue: missed}, do: put_back}
  - {when: {object: blue_leg, event: issue, issue: positioning}, do: hold}
  - {when: {object: blue_leg, event: step, step: 6}, do: take_away, part: purple_top}
answers:
  - {object: pink_bar, issue: dropped, wav: [../../audio_fixtures/no_us_150.wav, ../../audio_fixtures/yes_f3_130.wav]}
  - {object: yellow_bar, issue: dropped, wav: [../../audio_fixtures/yes_us_150.wav]}
  - {object: blue_leg, issue: missed, wav: [../../audio_fixtures/yeah_us_150.wav]}
expect:
  faults:
    - [pink_bar, dropped, human_finish]
    - [yellow_bar, dropped, robot_retry]
    - [yellow_bar, positioning, collab_finish]
    - [blue_leg, missed, robot_retry]
    - [blue_leg, positioning, collab_finish]
  placed: [green_leg, pink_bar, yellow_bar, blue_leg, orange_top]
