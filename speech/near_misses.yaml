# Speech that is no answer, which the intent model learns as "other" (besides the robot's own
# prompts, read from the dialogue configs, and the real recordings' other words).
# A phrase that some dialogue gives to an intent is left out of "other" automatically.
#
# words that begin like an answer: the mean of the embeddings confused them with it
begins_like_an_answer:
  - yesterday
  - yesterday's
  - yesteryear
  - yellow
  - yet
  - year
  - yell
  - yeast
  - yes and no
  - nobody
  - notice
  - nose
  - knowledge
  - noble
  - nothing
  - nowhere
  - noon
  - north
  - note
  - notion
  - okra
  - sir
  - whatever
# speech that is not an answer
non_answers:
  - i don't know
  - maybe
  - perhaps
  - i'm not sure
  - let me think
  - hmm
  - hello
  - thank you
  - good morning
  - who knows
  - it depends
  - i guess
  - what do you mean
  - the table
  - the robot
  - over there
# the scene's part names and colours
scene:
  - pink
  - yellow
  - green
  - blue
  - purple
  - orange
  - red
  - bar
  - leg
  - top
  - the pink bar
  - the yellow bar
  - the green leg
  - the blue top
