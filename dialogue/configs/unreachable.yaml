# The part is out of the robot's reach (before step 1).  Figure 3:
# "should I do it?" yes -> the human hands it over, the robot finishes.
# on_enter names each state's callbacks: say, then listen (a question),
# proceed (go on without an answer) or resolve (a final state).
issue: unreachable
description: The part lies beyond the arm's reach.
initial: should_i
max_turns: 12
retry:
  max_tries: 3
  fallback: gave_up
  not_understood: "Sorry, I did not understand. {question} Please answer yes or no."
  no_speech: "I did not hear an answer. {question} Please answer yes or no."
states:
  should_i:
    say: "I cannot reach the {part}. Should I place it if you hand it to me?"
    question: "Should I place the {part} if you hand it to me?"
    on_enter: [say, listen]
  hand_over:
    say: "Please hand me the {part}. I will place it."
    resolution: robot_finish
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
  - {trigger: yes, source: should_i, dest: hand_over}
  - {trigger: no, source: should_i, dest: will_you}
  - {trigger: yes, source: will_you, dest: thank}
  - {trigger: no, source: will_you, dest: later}
