"""A scenario's text answers are spoken by espeak-ng into WAVs, bounded like the robot's prompts."""

import re
from pathlib import Path

import pytest

from kit.errors import InputError
from hrc.analysis import compare_with_expectations, misheard
from hrc.answers import synthesise
from hrc.scenario import ScenarioError, SpokenAnswer, load_scenario
from speech.tts import wav_duration


def test_a_text_answer_becomes_speech_in_the_named_voice(tmp_path):
    us = synthesise(SpokenAnswer(text="no", voice="en-us", rate=150), tmp_path / "a" / "no_us.wav")
    scot = synthesise(SpokenAnswer(text="no", voice="en-gb-scotland", rate=150), tmp_path / "no_scot.wav")
    assert 0.3 < wav_duration(us) < 2.0 and us.read_bytes() != scot.read_bytes()


def test_an_unknown_voice_is_one_line_naming_it(tmp_path):
    with pytest.raises(InputError, match=r"could not speak 'yes' with voice 'vulcan'.*espeak-ng --voices"):
        synthesise(SpokenAnswer(text="yes", voice="vulcan", rate=150), tmp_path / "yes.wav")
    assert list(tmp_path.iterdir()) == []


# -- spoken phrases with their intent, in a scenario -----------------------------

TREES = Path(__file__).resolve().parents[1] / "data" / "trees"


def scenario_with(tmp_path, answers: str):
    path = tmp_path / "phrases.yaml"
    path.write_text(f"tree: {TREES / 'eket.yaml'}\nanswers:\n{answers}\nexpect:\n  placed: [green_leg]\n")
    return load_scenario(path)


def test_an_answer_may_be_a_phrase_with_its_own_voice_rate_and_meaning(tmp_path):
    scenario = scenario_with(tmp_path, '  - {object: pink_bar, issue: dropped, voice: en-us+f3, say: ["no thanks", '
                                       '{say: "sure, go ahead", voice: en-gb-scotland, rate: 140, means: yes}, "banana"]}')
    thanks, sure, banana = scenario.answers[0].answers
    assert (thanks.text, thanks.voice, thanks.means) == ("no thanks", "en-us+f3", "no")  # a shipped phrase means its intent
    assert (sure.voice, sure.rate, sure.means) == ("en-gb-scotland", 140, "yes")
    assert banana.means is None


@pytest.mark.parametrize("item, expected", [
    ('{say: "sure", means: "Yes!"}', "answers[0].say[0].means: 'Yes!' is not an intent name"),
    ('{say: "sure", voice: vulcan}', "answers[0].say[0].voice: espeak-ng has no voice 'vulcan'"),
    ('{say: "sure", rate: 9}', "answers[0].say[0].rate: 9 is outside 80..450"),
    ('{say: "sure", loud: 1}', "answers[0].say[0].loud: unknown field"),
    ('{say: ""}', "answers[0].say[0].say: must be the words the human says"),
])
def test_a_bad_spoken_answer_is_one_line_naming_it(tmp_path, item, expected):
    with pytest.raises(ScenarioError, match=re.escape(expected)):
        scenario_with(tmp_path, f"  - {{object: pink_bar, issue: dropped, say: [{item}]}}")


def test_an_answer_heard_as_another_intent_is_a_difference(tmp_path):
    """Red if misheard() stops comparing each listened turn with its answer's ``means``."""
    scenario = scenario_with(tmp_path, '  - {object: pink_bar, issue: dropped, say: ["no thanks", {say: "sure, go ahead", means: yes}]}')
    session = {"object": "pink_bar", "issue": "dropped",
               "turns": [{"heard": "no"}, {"heard": "not_understood"}, {"heard": None}]}
    found = misheard([session], scenario.answers)
    assert found == ["pink_bar dropped: 'sure, go ahead' (en-us, 150 wpm) means yes, heard not_understood"]
    summary = {"placed": ["green_leg"], "misheard": found}
    assert compare_with_expectations(summary, scenario.expect)["differences"] == [f"answer {found[0]}"]
    assert misheard([{**session, "turns": [{"heard": "no"}, {"heard": "yes"}]}], scenario.answers) == []
