"""The issue's dialogue examples, end to end on real parts.

Each answer is a fixture WAV replayed through the real endpointer and
PocketSphinx recogniser (ReplayListener), and each prompt is really
synthesised by espeak-ng into the run's record.
"""

from pathlib import Path

import pytest

from transport.clock import SimClock
from dialogue.answers import NOT_UNDERSTOOD
from speech.asr import YesNoRecognizer
from dialogue.config import DialogueLibrary
from speech.listener import ReplayListener
from dialogue.machine import run_dialogue
from speech.tts import TtsSpeaker, wav_duration

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"
LIBRARY = DialogueLibrary()
YES_WAV, NO_WAV, YEAH_WAV = "yes_us_150.wav", "no_gb_175.wav", "yeah_f2_140.wav"
OTHER_WAV = "banana_gb_150.wav"


@pytest.fixture(scope="module")
def recognizer():
    with YesNoRecognizer() as shared:
        yield shared


def talk(recognizer, tmp_path, issue, object_name, *wavs, clock=None):
    listener = ReplayListener([FIXTURES / w for w in wavs], recognizer=recognizer)
    speaker = TtsSpeaker(out_dir=tmp_path)
    return run_dialogue(LIBRARY.require(issue), object_name, speaker, listener, clock), listener


@pytest.mark.parametrize("issue, obj, wavs, resolution, heard", [
    ("missed", "blue_leg", [YES_WAV], "robot_retry", ["yes"]),
    ("missed", "blue_leg", [NO_WAV, YES_WAV], "human_finish", ["no", "yes"]),
    ("missed", "blue_leg", [NO_WAV, NO_WAV], "robot_retry", ["no", "no"]),
    ("dropped", "pink_bar", [OTHER_WAV, YES_WAV], "robot_retry", [NOT_UNDERSTOOD, "yes"]),
    ("unreachable", "purple_top", [YEAH_WAV], "robot_finish", ["yes"]),
    ("unreachable", "purple_top", [NO_WAV, YES_WAV], "human_finish", ["no", "yes"]),
    ("positioning", "yellow_bar", [], "collab_finish", []),
], ids=["missed-yes", "missed-no-yes", "missed-no-no", "dropped-other-yes", "unreachable-yes", "unreachable-no-yes", "positioning"])
def test_issue_examples_on_replayed_audio(recognizer, tmp_path, issue, obj, wavs, resolution, heard):
    result, listener = talk(recognizer, tmp_path, issue, obj, *wavs)
    assert [t.heard for t in result.turns if t.heard is not None] == heard
    assert result.resolution == resolution
    assert listener.remaining == 0


def test_the_unrecognised_word_got_a_reprompt_naming_the_answers(recognizer, tmp_path):
    result, _ = talk(recognizer, tmp_path, "dropped", "pink_bar", OTHER_WAV, YES_WAV)
    assert result.turns[1].robot.startswith("Sorry, I did not understand.")
    assert "Please answer yes or no" in result.turns[1].robot
    assert result.turns[1].answer_wav.endswith(YES_WAV)


def test_every_prompt_was_synthesised_and_kept_for_the_record(recognizer, tmp_path):
    clock = SimClock()
    result, _ = talk(recognizer, tmp_path, "missed", "blue_leg", NO_WAV, YES_WAV, clock=clock)
    wavs = [w for t in result.turns for w in t.robot_wavs]
    assert len(wavs) == 3 and all(Path(w).parent == tmp_path for w in wavs)
    spoken_s = sum(wav_duration(w) for w in wavs)
    assert spoken_s > 3.0
    assert clock.now > spoken_s  # the answers' audio counts too


def test_silence_then_nothing_ends_in_the_fallback(recognizer, tmp_path):
    result, _ = talk(recognizer, tmp_path, "unreachable", "purple_top", "silence_2s.wav")
    assert [t.heard for t in result.turns if t.heard] == ["no_speech"] * 3
    assert result.final_state == "gave_up" and result.resolution == "robot_retry"
