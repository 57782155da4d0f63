"""Every espeak-ng fixture, replayed through the real endpointer and PocketSphinx."""

from pathlib import Path

import pytest
import yaml

from dialogue.answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES
from speech.asr import YesNoRecognizer
from speech.listener import ReplayListener

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"
MANIFEST = yaml.safe_load((FIXTURES / "manifest.yaml").read_text())["clips"]
EXPECTED = {"yes": {YES}, "no": {NO}, "other": {NOT_UNDERSTOOD, NO_SPEECH}, "silence": {NO_SPEECH}}


@pytest.fixture(scope="module")
def heard():
    with YesNoRecognizer() as recognizer:
        listener = ReplayListener([FIXTURES / c["file"] for c in MANIFEST], recognizer=recognizer)
        yield {c["file"]: listener.listen() for c in MANIFEST}


@pytest.mark.parametrize("clip", [c for c in MANIFEST if c["says"] in ("yes", "no")], ids=lambda c: c["file"])
def test_answers_are_heard_as_their_word(heard, clip):
    answer = heard[clip["file"]]
    assert answer.word in EXPECTED[clip["says"]], (answer.word, answer.heard, answer.timings)
    assert 0.5 <= answer.confidence <= 1.0


def test_other_words_are_mostly_rejected(heard):
    others = [c["file"] for c in MANIFEST if c["says"] == "other"]
    rejected = [f for f in others if heard[f].word in EXPECTED["other"]]
    assert len(rejected) >= len(others) - 1, {f: heard[f].heard for f in others}


@pytest.mark.parametrize("clip", [c for c in MANIFEST if c["says"] == "silence"], ids=lambda c: c["file"])
def test_silence_is_no_speech(heard, clip):
    assert heard[clip["file"]].word == NO_SPEECH


def test_answers_carry_timings_and_where_they_came_from(heard):
    answer = heard["yes_us_150.wav"]
    assert answer.wav_path.endswith("yes_us_150.wav")
    assert answer.timings["ended_by"] == "silence"
    assert 0 < answer.latency_ms < 2000
    assert answer.timings["speech_start_s"] < answer.timings["speech_end_s"] <= answer.audio_s
