"""The robot's voice: real espeak-ng synthesis."""

import io
import os
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest

from kit.errors import InputError
from speech.asr import YesNoRecognizer
from speech.listener import ReplayListener
from dialogue.answers import SpeechFailed
from speech import tts
from speech.tts import PromptFailed, TtsError, TtsSpeaker, estimate_duration, find_voice, list_voices, wav_duration

ROOT = Path(__file__).resolve().parents[1]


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
    assert capsys.readouterr().out == ""  # nothing printed: --json output stays clean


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


# -- rendering is deterministic and bounded (issue 11, section 3) ----------------

RENDER_ONE = """
import sys
from speech.tts import TtsSpeaker
for i in range(int(sys.argv[2])):
    text = f"The yellow bar needs careful alignment. Please hold it in place while I put it down, number {i}."
    print(TtsSpeaker(out_dir=sys.argv[1]).say(text).wav_path, flush=True)
"""


def speak_in_fresh_processes(folders, prompts=1):
    """Each folder gets a new Python process that renders ``prompts`` prompts into it; all run at once."""
    processes = [subprocess.Popen([sys.executable, "-c", RENDER_ONE, str(folder), str(prompts)], cwd=ROOT,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for folder in folders]
    return [(p.wait(timeout=120), *p.communicate()) for p in processes]


def test_the_first_prompt_of_every_fresh_process_is_on_disk_when_say_returns(tmp_path):
    # pyttsx3's runAndWait returned before the WAV of a two-sentence prompt existed
    # in about one fresh process in five here (one of these eight, most of the time)
    folders = [tmp_path / f"p{i}" for i in range(8)]
    results = speak_in_fresh_processes(folders)
    assert [rc for rc, _, _ in results] == [0] * 8, [err[-300:] for _, _, err in results]
    for folder, (_, out, _) in zip(folders, results):
        assert out.split() == [str(folder / "prompt_001.wav")]
        assert wav_duration(folder / "prompt_001.wav") > 1.0
        assert sorted(p.name for p in folder.iterdir()) == ["prompt_001.wav"]  # no partial file left


def test_the_same_prompt_renders_to_the_same_bytes(tmp_path):
    first = TtsSpeaker(voice="en-us", rate=170, out_dir=tmp_path / "a").say("Should I try again?")
    second = TtsSpeaker(voice="en-us", rate=170, out_dir=tmp_path / "b").say("Should I try again?")
    assert open(first.wav_path, "rb").read() == open(second.wav_path, "rb").read()


def fake_espeak(tmp_path, monkeypatch, body):
    """A stand-in espeak-ng program on PATH (the boundary under test is what the speaker does when it misbehaves)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    program = bin_dir / "espeak-ng"
    program.write_text(f"#!/bin/sh\n{body}\n")
    program.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")


def test_a_hung_renderer_is_killed_and_the_prompt_fails(tmp_path, monkeypatch):
    fake_espeak(tmp_path, monkeypatch, "exec sleep 60")
    monkeypatch.setattr(tts, "RENDER_TIMEOUT_S", 1.0)
    record = tmp_path / "record"
    started = time.monotonic()
    with pytest.raises(PromptFailed, match="did not render 'Hello.' within 1 s") as caught:
        TtsSpeaker(out_dir=record).say("Hello.")
    assert time.monotonic() - started < 5
    assert isinstance(caught.value, SpeechFailed) and not isinstance(caught.value, InputError)
    assert list(record.iterdir()) == []  # neither the reserved name nor a partial file is left


def test_a_renderer_that_writes_nothing_fails_the_prompt(tmp_path, monkeypatch):
    fake_espeak(tmp_path, monkeypatch, "echo 'out of memory' >&2; exit 0")
    with pytest.raises(PromptFailed, match="could not render 'Hello.': out of memory"):
        TtsSpeaker(out_dir=tmp_path / "record").say("Hello.")


def test_two_speakers_on_one_folder_reserve_different_names_before_either_writes(tmp_path):
    first, second = TtsSpeaker(out_dir=tmp_path), TtsSpeaker(out_dir=tmp_path)
    assert first._reserve_prompt_path() != second._reserve_prompt_path()


def test_two_processes_recording_into_one_folder_overwrite_nothing(tmp_path):
    results = speak_in_fresh_processes([tmp_path, tmp_path], prompts=8)
    assert [rc for rc, _, _ in results] == [0, 0], [err[-300:] for _, _, err in results]
    paths = [line for _, out, _ in results for line in out.split()]
    assert len(set(paths)) == 16
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"prompt_{i:03d}.wav" for i in range(1, 17)]
    assert all(wav_duration(path) > 1.0 for path in paths)


class FakeStuckOutput:
    """Stands in for sounddevice with an output device whose stream never finishes."""

    PortAudioError = OSError

    def __init__(self):
        self.stopped = False

    def play(self, samples, rate, device=None, blocking=False):
        assert not blocking, "a blocking play has no bound"

    def get_stream(self):
        return type("Stream", (), {"active": not self.stopped})()

    def stop(self):
        self.stopped = True


def test_playback_that_never_finishes_is_stopped_and_the_prompt_fails(tmp_path, monkeypatch):
    device = FakeStuckOutput()
    monkeypatch.setitem(sys.modules, "sounddevice", device)
    monkeypatch.setattr(tts, "PLAY_MARGIN_S", 0.5)
    speaker = TtsSpeaker(out_dir=tmp_path, live=True, device="stuck")
    started = time.monotonic()
    with pytest.raises(PromptFailed, match="stuck did not finish playing prompt_001.wav"):
        speaker.say("Hi.")
    assert device.stopped and time.monotonic() - started < wav_duration(tmp_path / "prompt_001.wav") + 3
