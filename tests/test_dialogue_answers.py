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


# -- dialogue/intents.yaml has a schema of its own (#16) -----------------------------------------------------------

SHIPPED_TEXT = "intents:\n  yes: [yes, sure]\n  no: [no, nope]\n  repeat: [pardon]\n  wait: [hold on]\n"


@pytest.mark.parametrize("old, new, expected", [
    ("nope]", "nope, sure]", "i.yaml:3: intents.no[2]: phrase 'sure' is also a phrase of intent 'yes'; a phrase may say one intent only"),
    ("nope]", "nope, nope]", "i.yaml:3: intents.no[2]: phrase 'nope' is listed twice"),
    ("  wait: [hold on]\n", "", "i.yaml:1: intents: lacks wait; every yes / no question understands yes and no"),
    ("  wait:", "  Wait:", "i.yaml:5: intents.Wait: 'Wait' is not a lower-case name"),
    ("[pardon]", "[pardon, 2 times]", "i.yaml:4: intents.repeat[1]: phrase '2 times' has the digit '2'"),
    ("[pardon]", "[]", "i.yaml:4: intents.repeat: [] has too few items"),
    ("intents:", "intent:", "i.yaml:1: intent: unknown field; allowed: intents"),
])
def test_an_intents_file_is_checked_by_its_schema_in_one_line(tmp_path, old, new, expected):
    """Red if read_intents goes back to shape checks only (a phrase of two intents, a missing wait, digits passed)."""
    from dialogue.answers import read_intents
    from kit.errors import InputError

    assert old in SHIPPED_TEXT
    path = tmp_path / "i.yaml"
    path.write_text(SHIPPED_TEXT.replace(old, new))
    with pytest.raises(InputError) as err:
        read_intents(path)
    assert str(err.value).startswith(str(tmp_path)) and expected in str(err.value) and "\n" not in str(err.value)


def test_the_shipped_intents_pass_their_schema_and_phrases_are_normalised(tmp_path):
    from dialogue.answers import SHIPPED_INTENTS_FILE, read_intents

    assert read_intents(SHIPPED_INTENTS_FILE) == dict(SHIPPED_INTENTS)
    path = tmp_path / "i.yaml"
    path.write_text(SHIPPED_TEXT.replace("[pardon]", "['  Say   THAT again ']"))
    assert read_intents(path)["repeat"] == ("say that again",)
