# A behaviour's motion failed (no plan, timeout).  "Should I try again?"
# yes -> retry; no -> "will you do it?" yes -> the human finishes.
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
  retry_now:
    say: "All right. I will try again."
    resolution: robot_retry
  will_you:
    say: "Will you place the {part} yourself?"
  thank:
    say: "Thank you. I will leave the {part} to you."
    resolution: human_finish
  later:
    say: "Then I will try again later."
    resolution: robot_retry
  gave_up:
    say: "I did not get a clear answer. I will try again later."
    resolution: robot_retry
transitions:
  - {trigger: yes, source: should_i, dest: retry_now}
  - {trigger: no, source: should_i, dest: will_you}
  - {trigger: yes, source: will_you, dest: thank}
  - {trigger: no, source: will_you, dest: later}
