"""A scenario's text answers are spoken by espeak-ng into WAVs, bounded like the robot's prompts."""

import pytest

from kit.errors import InputError
from hrc.answers import synthesise
from hrc.scenario import SpokenAnswer
from speech.tts import wav_duration


def test_a_text_answer_becomes_speech_in_the_named_voice(tmp_path):
    us = synthesise(SpokenAnswer(text="no", voice="en-us", rate=150), tmp_path / "a" / "no_us.wav")
    scot = synthesise(SpokenAnswer(text="no", voice="en-gb-scotland", rate=150), tmp_path / "no_scot.wav")
    assert 0.3 < wav_duration(us) < 2.0 and us.read_bytes() != scot.read_bytes()


def test_an_unknown_voice_is_one_line_naming_it(tmp_path):
    with pytest.raises(InputError, match=r"could not speak 'yes' with voice 'vulcan'.*espeak-ng --voices"):
        synthesise(SpokenAnswer(text="yes", voice="vulcan", rate=150), tmp_path / "yes.wav")
    assert list(tmp_path.iterdir()) == []
