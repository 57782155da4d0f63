# The paper's scenario, but the human first says something that is not an
# answer each time; the robot says which answers it expects and asks again.
name: unrecognised
description: The paper's scenario with an unrecognised word before each real answer.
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
  - {when: {object: purple_top, event: issue, issue: unreachable}, do: hand_over}
answers:
  - {object: pink_bar, issue: dropped, wav: [../../audio_fixtures/banana_gb_150.wav, ../../audio_fixtures/no_us_150.wav, ../../audio_fixtures/yes_f3_130.wav]}
  - {object: yellow_bar, issue: dropped, wav: [../../audio_fixtures/hello_gb_160.wav, ../../audio_fixtures/yes_us_150.wav]}
  - {object: blue_leg, issue: missed, wav: [../../audio_fixtures/table_us_160.wav, ../../audio_fixtures/yeah_us_150.wav]}
  - {object: purple_top, issue: unreachable, wav: [../../audio_fixtures/purple_f3_140.wav, ../../audio_fixtures/yes_gb_175.wav]}
expect:
  faults:
    - [pink_bar, dropped, human_finish]
    - [yellow_bar, dropped, robot_retry]
    - [yellow_bar, positioning, collab_finish]
    - [blue_leg, missed, robot_retry]
    - [blue_leg, positioning, collab_finish]
    - [purple_top, unreachable, robot_finish]
  placed: [green_leg, pink_bar, yellow_bar, blue_leg, purple_top]
  not_understood: 4
