"""The endpointer's bounds and the replay listener, on real audio."""

import subprocess
import wave
from pathlib import Path

import numpy as np
import pytest

from dialogue.answers import NO_SPEECH, YES
from speech.asr import YesNoRecognizer
from speech.audio_source import frames_of, read_wav, write_wav
from speech.endpoint import ENDED_BY_LIMIT, ENDED_BY_SILENCE, Endpointing
from speech.listener import ReplayListener

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"


@pytest.fixture(scope="module")
def recognizer():
    with YesNoRecognizer() as r:
        yield r


def test_speech_then_room_noise_ends_by_silence_around_the_word():
    pcm = read_wav(FIXTURES / "no_us_150.wav")
    segment, consumed = Endpointing().capture(frames_of(pcm))
    assert segment.ended_by == ENDED_BY_SILENCE
    assert 0.2 < segment.start_s < 0.5 < segment.end_s < len(pcm) / 16000
    assert consumed < len(pcm) / 16000                 # it did not need the whole tail


def test_endless_loud_noise_is_cut_at_the_utterance_bound():
    noise = np.random.default_rng(3).normal(0, 6000, 16000 * 8).astype(np.int16)
    segment, consumed = Endpointing(max_utterance_s=3.0).capture(frames_of(noise))
    assert segment is not None and segment.ended_by == ENDED_BY_LIMIT
    assert 2.9 <= consumed - segment.start_s <= 3.1


def test_nobody_speaking_gives_up_after_the_wait():
    quiet = np.random.default_rng(4).normal(0, 20, 16000 * 10).astype(np.int16)
    segment, consumed = Endpointing(max_wait_s=6.0).capture(frames_of(quiet))
    assert segment is None and 5.9 <= consumed <= 6.1


def test_each_answer_gets_a_fresh_endpointer():
    pcm = read_wav(FIXTURES / "yes_gb_175.wav")
    first, _ = Endpointing().capture(frames_of(pcm))
    second, _ = Endpointing().capture(frames_of(pcm))
    assert (first.start_s, first.end_s, len(first.pcm)) == (second.start_s, second.end_s, len(second.pcm))


def test_replay_consumes_one_wav_per_answer_then_reports_no_speech(recognizer):
    listener = ReplayListener([FIXTURES / "yes_us_150.wav", FIXTURES / "silence_2s.wav"], recognizer=recognizer)
    assert listener.listen().word == YES
    assert listener.listen().word == NO_SPEECH
    assert listener.remaining == 0
    exhausted = listener.listen()
    assert exhausted.word == NO_SPEECH and exhausted.timings["rejected_by"] == "no_more_answers"


def test_replay_of_a_22050_hz_espeak_wav_is_resampled_and_heard(tmp_path, recognizer):
    wav = tmp_path / "yes_22k.wav"
    subprocess.run(["espeak-ng", "-v", "en-us", "-s", "150", "-w", str(wav), "yes"], check=True)
    with wave.open(str(wav), "rb") as raw:
        rate, pcm = raw.getframerate(), np.frombuffer(raw.readframes(raw.getnframes()), dtype="<i2")
    assert rate == 22050
    padded = tmp_path / "yes_22k_padded.wav"   # 0.4 s of silence before, 0.8 s after, still at 22,050 Hz
    write_wav(padded, np.concatenate([np.zeros(int(0.4 * rate)), pcm, np.zeros(int(0.8 * rate))]), rate)
    answer = ReplayListener([padded], recognizer=recognizer).listen()
    assert answer.word == YES, (answer.heard, answer.timings)


def test_a_bad_answer_file_is_reported_before_the_dialogue_starts(tmp_path):
    from kit.errors import InputError

    (tmp_path / "stereo.wav").write_bytes(b"RIFF0000WAVEjunk")
    with pytest.raises(InputError, match="stereo.wav"):
        ReplayListener([FIXTURES / "yes_us_150.wav", tmp_path / "stereo.wav"])
