# Every answer is "no". The robot retries after each fault (the human puts
# the part back), and its retries are bounded: after 4 attempts at the
# unreachable purple top it gives up on it, and the OR takes the orange top.
name: all_no
description: The paper's faults, but the human answers every question with "no".
tree: ../trees/eket.yaml
scene: ../../sim/scenes/eket.yaml
robot_voice: en-us
needs_human: [yellow_bar, blue_leg]
human:
  - {when: {object: pink_bar, event: step, step: 5}, do: take_from_gripper}
  - {when: {object: pink_bar, event: issue, issue: dropped}, do: put_back}
  - {when: {object: yellow_bar, event: step, step: 4}, do: take_from_gripper}
  - {when: {object: yellow_bar, event: issue, issue: dropped}, do: put_back}
  - {when: {object: yellow_bar, event: issue, issue: positioning}, do: hold}
  - {when: {object: blue_leg, event: step, step: 2}, do: move_part, xyz: [0.58, 0.12]}
  - {when: {object: blue_leg, event: issue, issue: missed}, do: put_back}
  - {when: {object: blue_leg, event: issue, issue: positioning}, do: hold}
answers:
  - {object: pink_bar, issue: dropped, wav: [../../audio_fixtures/no_us_150.wav, ../../audio_fixtures/nope_us_150.wav]}
  - {object: yellow_bar, issue: dropped, wav: [../../audio_fixtures/no_gb_175.wav, ../../audio_fixtures/no_f3_130.wav]}
  - {object: blue_leg, issue: missed, wav: [../../audio_fixtures/no_m3_190.wav, ../../audio_fixtures/no_us_150.wav]}
  - {object: purple_top, issue: unreachable, wav: [../../audio_fixtures/no_gb_175.wav, ../../audio_fixtures/nope_us_150.wav], times: 4}
expect:
  faults:
    - [pink_bar, dropped, robot_retry]
    - [yellow_bar, dropped, robot_retry]
    - [yellow_bar, positioning, collab_finish]
    - [blue_leg, missed, robot_retry]
    - [blue_leg, positioning, collab_finish]
    - [purple_top, unreachable, robot_retry]
    - [purple_top, unreachable, robot_retry]
    - [purple_top, unreachable, robot_retry]
    - [purple_top, unreachable, robot_retry]
  placed: [green_leg, pink_bar, yellow_bar, blue_leg, orange_top]
  given_up: [purple_top]
