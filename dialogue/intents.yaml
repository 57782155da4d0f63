# The intents every dialogue may use, each with the phrases that say it.
#
# A dialogue's transitions trigger on an intent's name (trigger: yes); a
# recogniser hears a phrase and answers with its intent.  `repeat` and
# `wait` are understood by every question: the dialogue machine generates
# their transitions (say the question again; wait, then ask again).
# A dialogue config may add its own intents under `intents:`.
#
# Phrases are lower-case words as a person says them: letters, spaces,
# apostrophes and hyphens only (`hrc dialogue check` refuses the rest).
intents:
  yes:
    - yes
    - yeah
    - yep
    - sure
    - okay
    - of course
    - go ahead
    - please do
    - absolutely
    - yes please
    - do it
    - yes you can
    - all right
    - that's fine
  no:
    - no
    - nope
    - nah
    - no thanks
    - not now
    - please don't
    - don't
    - no thank you
    - not really
    - better not
  repeat:
    - say that again
    - what
    - pardon
    - sorry
    - come again
    - repeat that
    - what did you say
    - could you repeat that
  wait:
    - wait
    - hold on
    - one moment
    - just a second
    - give me a moment
    - hang on
