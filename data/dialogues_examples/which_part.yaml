# A dialogue with its own intents, and no code: the robot asks which of two
# parts to take.  The phrases under `intents:` are what a person may say for
# each; the transitions trigger on the intents' names.  Every question also
# understands "say that again" (repeat) and "hold on" (wait); the machine
# adds those, tuned by `repeat:` and `wait:` below.
#
#   hrc dialogue check data/dialogues_examples/which_part.yaml
#   hrc dialogue draw data/dialogues_examples/which_part.yaml --out which_part.png
#   hrc dialogue run data/dialogues_examples/which_part.yaml --object pink_bar --text-only --answers A.wav,B.wav
issue: which_part
description: Two parts could go next; the human says which one the robot takes.
initial: which
max_turns: 12
intents:
  pink: ["the pink one", "pink", "the pink bar", "pink bar", "take the pink one"]
  yellow: ["the yellow one", "yellow", "the yellow bar", "yellow bar", "take the yellow one"]
  either: ["either", "either one", "you choose", "any of them", "i don't mind"]
repeat:
  max: 3
  say: "{prompt}"
wait:
  seconds: 5
  max: 2
  say: "All right, take your time."
  again: "Are you ready? {question}"
retry:
  max_tries: 3
  fallback: gave_up
  not_understood: "Sorry, I did not understand. {question}"
  no_speech: "I did not hear an answer. {question}"
states:
  which:
    say: "Which one should I take, the pink bar or the yellow bar?"
    question: "The pink bar or the yellow bar?"
    on_enter: [say, listen]
  take_pink:
    say: "I will take the pink bar."
    resolution: robot_finish
    on_enter: [say, resolve]
  take_yellow:
    say: "I will take the yellow bar."
    resolution: robot_finish
    on_enter: [say, resolve]
  sure:
    say: "Then I will take the closer one. Is that all right?"
    on_enter: [say, listen]
  closer:
    say: "Good. I will take the closer one."
    resolution: robot_finish
    on_enter: [say, resolve]
  you_take:
    say: "Then please take the one you want, and I will go on with the rest."
    resolution: human_finish
    on_enter: [say, resolve]
  gave_up:
    say: "I did not get a clear answer. I will choose later."
    resolution: robot_retry
    on_enter: [say, resolve]
transitions:
  - {trigger: pink, source: which, dest: take_pink}
  - {trigger: yellow, source: which, dest: take_yellow}
  - {trigger: either, source: which, dest: sure}
  - {trigger: yes, source: sure, dest: closer}
  - {trigger: no, source: sure, dest: you_take}
