# A robot of a team dropped a part (steps 4-5): it asks a teammate
# first.  The teammate's answer is its reply on the bus (can it reach the
# part and its place, is its arm free), not speech.  Yes: the teammate takes
# the leaf.  No: the next teammate, then the human (ask_human).
issue: dropped
description: Ask a teammate to pick up a part this robot dropped.
initial: ask
max_turns: 2
retry:
  max_tries: 1
  fallback: human
states:
  ask:
    say: "I dropped the {part}. Can you pick it up and place it?"
    question: "Can you pick up the {part} and place it?"
    on_enter: [say, listen]
  take:
    say: "Thank you. The {part} is yours."
    resolution: teammate_finish
    on_enter: [say, resolve]
  human:
    say: "Then I will ask the human."
    resolution: ask_human
    on_enter: [say, resolve]
transitions:
  - {trigger: yes, source: ask, dest: take}
  - {trigger: no, source: ask, dest: human}
