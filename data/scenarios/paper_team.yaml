# The paper's scenario with two robots (sim/scenes/eket_team.yaml): robot A
# where the paper's PR2 stands, robot B across the table.  The same faults
# where the same robot meets them; a robot asks its teammate before the human.
#   green_leg   A, no fault
#   pink_bar    A, dropped on the way to the place; B cannot reach it ->
#               the human: "should I?" no, "will you?" yes -> human_finish
#   yellow_bar  B, in parallel with pink_bar (the AND): dropped just after the grasp;
#               A cannot reach it -> the human: "should I?" yes -> robot_retry
#   yellow_bar  B again: positioning at step 5; A cannot hold it -> collab_finish
#   blue_leg    A, missed just before the grasp; B cannot reach it -> "should I?" yes -> robot_retry
#   blue_leg    A again: positioning at step 5 -> collab_finish
#   purple_top  beyond A's reach: B bids for it and takes it, no fault, no human turn;
#               orange_top never moves
name: paper_team
description: The paper's EKET scenario with two PR2s; each asks the other before the human.
tree: ../trees/eket.yaml
scene: ../../sim/scenes/eket_team.yaml
robot_voice: en-us
robot_voices: {A: en-us, B: en-gb}
needs_human: [yellow_bar, blue_leg]
human:
  - {when: {object: pink_bar, event: step, step: 5}, do: take_from_gripper}
  - {when: {object: pink_bar, event: resolution, resolution: human_finish}, do: place}
  - {when: {object: yellow_bar, event: step, step: 4}, do: take_from_gripper, xyz: [0.95, 0.45]}
  - {when: {object: yellow_bar, event: issue, issue: dropped}, do: put_back}
  - {when: {object: yellow_bar, event: issue, issue: positioning}, do: hold}
  - {when: {object: blue_leg, event: step, step: 2}, do: move_part, xyz: [0.58, 0.12]}
  - {when: {object: blue_leg, event: issue, issue: missed}, do: put_back}
  - {when: {object: blue_leg, event: issue, issue: positioning}, do: hold}
answers:
  - {object: pink_bar, issue: dropped, wav: [../../audio_fixtures/no_us_150.wav, ../../audio_fixtures/yes_f3_130.wav]}
  - {object: yellow_bar, issue: dropped, wav: [../../audio_fixtures/yes_us_150.wav]}
  - {object: blue_leg, issue: missed, wav: [../../audio_fixtures/yeah_us_150.wav]}
