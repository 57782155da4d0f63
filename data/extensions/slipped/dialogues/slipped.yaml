# The dialogue of the "slipped" fault (faults.yaml beside this folder), as
# data: yes -> the human puts the part back and the robot tries again;
# no -> "will you place it?" yes -> the human does; no -> the robot gives
# the part up (give_up: the leaf is never chosen again).
issue: slipped
description: The part slipped out of the gripper as the robot put it down.
initial: should_i
max_turns: 12
retry:
  max_tries: 3
  fallback: unclear
states:
  should_i:
    say: "The {part} slipped out of my gripper as I put it down. Should I try again?"
    question: "Should I try again with the {part}?"
    on_enter: [say, listen]
  put_back:
    say: "Please put the {part} back where I can reach it. I will try again."
    resolution: robot_retry
    on_enter: [say, resolve]
  will_you:
    say: "Will you place the {part} yourself?"
    on_enter: [say, listen]
  thank:
    say: "Thank you. I will leave the {part} to you."
    resolution: human_finish
    on_enter: [say, resolve]
  leave_it:
    say: "All right. I will do without the {part}."
    resolution: give_up
    on_enter: [say, resolve]
  unclear:
    say: "I did not get a clear answer. I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
transitions:
  - {trigger: yes, source: should_i, dest: put_back}
  - {trigger: no, source: should_i, dest: will_you}
  - {trigger: yes, source: will_you, dest: thank}
  - {trigger: no, source: will_you, dest: leave_it}
