# The part needs a human to align it (step 5).  A minor fault: the robot
# asks for help, thanks, and both act at once; nobody has to answer.
# on_enter names each state's callbacks: say, then listen (a question),
# proceed (go on without an answer) or resolve (a final state).
issue: positioning
description: The part must be aligned by hand while the robot places it.
initial: ask_help
max_turns: 4
retry:
  max_tries: 1
  fallback: thank
  not_understood: "Sorry, I did not understand. {question}"
  no_speech: "{question}"
states:
  ask_help:
    say: "The {part} needs careful alignment. Please hold it in place while I put it down."
    on_enter: [say, proceed]
  thank:
    say: "Thank you for your help."
    resolution: collab_finish
    on_enter: [say, resolve]
transitions:
  - {trigger: next, source: ask_help, dest: thank}
