# A part needs holding while this robot places it (step 5, minor): it asks
# a teammate first.  The teammate's answer is its reply on the bus; no robot
# of this build holds parts for another yet, so every teammate says no and
# the human is asked (ask_human) - the exchange still shows in the transcript.
issue: positioning
description: Ask a teammate to hold a part while this robot places it.
initial: ask
max_turns: 2
retry:
  max_tries: 1
  fallback: human
states:
  ask:
    say: "I need the {part} held while I place it. Can you hold it?"
    question: "Can you hold the {part}?"
    on_enter: [say, listen]
  human:
    say: "Then I will ask the human."
    resolution: ask_human
    on_enter: [say, resolve]
transitions:
  - {trigger: no, source: ask, dest: human}
  - {trigger: yes, source: ask, dest: human}
