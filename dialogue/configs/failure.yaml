# A behaviour's motion failed (no plan, timeout).  "Should I try again?"
# yes -> retry; no -> "will you do it?" yes -> the human finishes.
# on_enter names each state's callbacks: say, then listen (a question),
# proceed (go on without an answer) or resolve (a final state).
issue: failure
description: The robot's motion for this part failed.
initial: should_i
max_turns: 12
retry:
  max_tries: 3
  fallback: gave_up
  not_understood: "Sorry, I did not understand. {question} Please answer yes or no."
  no_speech: "I did not hear an answer. {question} Please answer yes or no."
states:
  should_i:
    say: "My motion with the {part} failed. Should I try again?"
    question: "Should I try again?"
    on_enter: [say, listen]
  retry_now:
    say: "All right. I will try again."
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
    say: "Then I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
  gave_up:
    say: "I did not get a clear answer. I will try again later."
    resolution: robot_retry
    on_enter: [say, resolve]
transitions:
  - {trigger: yes, source: should_i, dest: retry_now}
  - {trigger: no, source: should_i, dest: will_you}
  - {trigger: yes, source: will_you, dest: thank}
  - {trigger: no, source: will_you, dest: later}
