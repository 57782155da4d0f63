"""The robot's voice: real espeak-ng synthesis through pyttsx3."""

import io
import wave

import numpy as np
import pytest

from architecture.errors import InputError
from speech.asr import YesNoRecognizer
from speech.listener import ReplayListener
from speech.tts import TtsError, TtsSpeaker, estimate_duration, find_voice, list_voices, wav_duration


def rms(path):
    with wave.open(str(path), "rb") as wav:
        samples = np.frombuffer(wav.readframes(wav.getnframes()), dtype=np.int16).astype(float)
    return float(np.sqrt(np.mean(samples ** 2)))


def test_each_prompt_becomes_a_kept_wav_whose_length_is_the_speaking_time(tmp_path, capsys):
    speaker = TtsSpeaker(out_dir=tmp_path)
    short = speaker.say("Thank you.")
    long = speaker.say("Please put the pink bar back on the table where I can reach it.")
    assert [p.name for p in sorted(tmp_path.iterdir())] == ["prompt_001.wav", "prompt_002.wav"]
    with wave.open(long.wav_path, "rb") as wav:
        assert (wav.getnchannels(), wav.getsampwidth(), wav.getframerate()) == (1, 2, 22050)
    assert long.duration_s == pytest.approx(wav_duration(long.wav_path))
    assert long.duration_s > 2 * short.duration_s > 0.5
    assert rms(long.wav_path) > 300  # speech, not silence
    assert capsys.readouterr().out == ""  # pyttsx3's "Audio saved to" chatter is swallowed


def test_a_second_speaker_on_the_same_folder_keeps_the_first_ones_record(tmp_path):
    first = TtsSpeaker(out_dir=tmp_path).say("One.")
    second = TtsSpeaker(out_dir=tmp_path).say("Two.")
    assert first.wav_path != second.wav_path and second.wav_path.endswith("prompt_002.wav")


def test_the_synthesised_voice_is_understood_by_the_recogniser(tmp_path):
    utterance = TtsSpeaker(voice="en-us", rate=150, out_dir=tmp_path).say("yes")
    with YesNoRecognizer() as recognizer:
        assert ReplayListener([utterance.wav_path], recognizer=recognizer).listen().word == "yes"


def test_rate_and_voice_change_the_audio(tmp_path):
    # alternating, because espeak used to apply a rate change one prompt late
    durations = [TtsSpeaker(rate=rate, out_dir=tmp_path / f"r{i}").say("Should I try again?").duration_s
                 for i, rate in enumerate([100, 300, 100, 300])]
    assert durations[0] > 1.8 * durations[1] and durations[2] > 1.8 * durations[3]
    us = TtsSpeaker(voice="en-us", out_dir=tmp_path / "us").say("Should I try again?")
    gb = TtsSpeaker(voice="English (Great Britain)", out_dir=tmp_path / "gb").say("Should I try again?")
    assert open(us.wav_path, "rb").read() != open(gb.wav_path, "rb").read()


def test_voices_are_found_by_id_name_or_language():
    assert find_voice("gmw/en-us") == find_voice("en-us") == find_voice("English (America)")
    assert len(list_voices()) > 50


def test_unknown_voice_names_it_and_how_to_list_voices():
    with pytest.raises(TtsError, match=r"unknown TTS voice 'vulcan_x'.*hrc dialogue voices") as caught:
        TtsSpeaker(voice="vulcan_x")
    assert isinstance(caught.value, InputError)


def test_out_of_range_rate_is_refused():
    with pytest.raises(TtsError, match="rate 5 is out of range"):
        TtsSpeaker(rate=5)


def test_text_only_prints_and_estimates_from_words(tmp_path):
    stream = io.StringIO()
    speaker = TtsSpeaker(text_only=True, out_dir=tmp_path, stream=stream)
    utterance = speaker.say("Will you place the pink bar yourself?")
    assert stream.getvalue() == "robot: Will you place the pink bar yourself?\n"
    assert utterance.wav_path is None and list(tmp_path.iterdir()) == []
    assert utterance.duration_s == pytest.approx(estimate_duration(utterance.text)) and utterance.duration_s > 1.5


def test_empty_text_returns_at_once(tmp_path):
    assert TtsSpeaker(out_dir=tmp_path).say("  ").duration_s == 0.0


def test_live_playback_on_a_missing_device_is_one_line_naming_it(tmp_path):
    entered = []

    class FakeMute:
        def __enter__(self):
            entered.append(True)

        def __exit__(self, *exc):
            return False

    speaker = TtsSpeaker(out_dir=tmp_path, live=True, device="no_such_speaker", mute=FakeMute)
    with pytest.raises(TtsError, match="no_such_speaker.*--device"):
        speaker.say("Hello.")
    assert entered == [True]  # the microphone was muted around the attempt
