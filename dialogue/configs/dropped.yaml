# The part's blob was lost while carrying it (steps 4-5).  Figure 3:
# "should I do it?" yes -> the human puts the part back, the robot retries.
# on_enter names each state's callbacks: say, then listen (a question),
# proceed (go on without an answer) or resolve (a final state).
issue: dropped
description: The part fell out of the gripper on the way to its place.
initial: should_i
max_turns: 12
retry:
  max_tries: 3
  fallback: gave_up
  not_understood: "Sorry, I did not understand. {question} Please answer yes or no."
  no_speech: "I did not hear an answer. {question} Please answer yes or no."
states:
  should_i:
    say: "I dropped the {part}. Should I try again?"
    question: "Should I try again with the {part}?"
    on_enter: [say, listen]
  put_back:
    say: "Please put the {part} back on the table where I can reach it. I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
  will_you:
    say: "Will you place the {part} yourself?"
    on_enter: [say, listen]
  thank:
    say: "Thank you. I will leave the {part} to you."
    resolution: human_finish
    on_enter: [say, resolve]
  later:
    say: "All right. I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
  gave_up:
    say: "I did not get a clear answer. I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
transitions:
  - {trigger: yes, source: should_i, dest: put_back}
  - {trigger: no, source: should_i, dest: will_you}
  - {trigger: yes, source: will_you, dest: thank}
  - {trigger: no, source: will_you, dest: later}
