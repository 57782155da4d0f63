"""The answer contract between dialogue and speech: intents, contexts, the shipped intents file."""

import pytest

from dialogue.answers import (NO, NO_SPEECH, REPEAT, SHIPPED_INTENTS, WAIT, YES, YES_NO, Answer, Context, context)


def test_an_answer_is_an_intent_and_word_still_reads_it():
    answer = Answer("pink", 0.8)
    assert answer.intent == answer.word == "pink"
    with pytest.raises(AttributeError):
        answer.word = "yes"  # read-only: only intent is written


@pytest.mark.parametrize("bad", ["", "Yes", "go ahead", "2nd", None])
def test_an_answer_refuses_what_is_no_intent_name(bad):
    with pytest.raises(ValueError):
        Answer(bad)


def test_the_yes_no_context_is_the_shipped_intents_file():
    """Red if YES_NO stops reading yes / no / repeat / wait from dialogue/intents.yaml."""
    assert set(YES_NO.intents) == {YES, NO, REPEAT, WAIT}
    assert YES_NO.intents[YES] == SHIPPED_INTENTS[YES] and "go ahead" in YES_NO.intents[YES]
    assert YES_NO.answers == (YES, NO)
    assert YES_NO.intent_of("  Go   Ahead ") == YES and YES_NO.intent_of("yellow") is None


def test_every_context_understands_repeat_and_wait():
    with pytest.raises(ValueError, match="repeat"):
        Context("bare", {"pink": ("the pink one",)})
    built = context("which_part", {"pink": ["The pink one", "pink"]})
    assert set(built.intents) == {"pink", REPEAT, WAIT} and built.intents["pink"] == ("the pink one", "pink")


def test_a_context_is_frozen_and_hashable():
    """A recogniser may cache one model per context."""
    again = context("yes_no", {YES: SHIPPED_INTENTS[YES], NO: SHIPPED_INTENTS[NO]})
    assert again == YES_NO and hash(again) == hash(YES_NO)
    with pytest.raises(TypeError):
        YES_NO.intents[YES] = ("nope",)
    with pytest.raises(ValueError):
        context("bad", {NO_SPEECH: ("silence",)})
