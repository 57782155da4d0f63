"""WAV reading, resampling, framing, and the microphone's mute."""

import wave

import numpy as np
import pytest

from kit.errors import InputError
from speech.audio_source import (FRAME_BYTES, MicrophoneSource, frames_of, read_wav, resample, write_wav)


def _write(path, pcm, rate, channels=1, width=2):
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(width)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())


def test_a_22050_hz_tone_is_resampled_to_16k_keeping_its_pitch(tmp_path):
    t = np.arange(22050) / 22050
    _write(tmp_path / "tone.wav", (8000 * np.sin(2 * np.pi * 440 * t)).astype(np.int16), 22050)
    pcm = read_wav(tmp_path / "tone.wav")
    assert abs(len(pcm) - 16000) <= 1
    spectrum = np.abs(np.fft.rfft(pcm.astype(float)))
    assert abs(np.argmax(spectrum) * 16000 / len(pcm) - 440) < 3


def test_resampling_removes_what_16k_cannot_carry():
    t = np.arange(44100) / 44100
    high = (8000 * np.sin(2 * np.pi * 10000 * t)).astype(np.int16)
    assert np.sqrt(np.mean(resample(high, 44100).astype(float) ** 2)) < 0.05 * 8000


def test_frames_are_exactly_30ms_and_cover_the_audio():
    frames = list(frames_of(np.arange(1000, dtype=np.int16)))
    assert all(len(f) == FRAME_BYTES for f in frames) and len(frames) == 3


@pytest.mark.parametrize("make, words", [
    (lambda p: p.write_text("not audio"), "not a readable WAV"),
    (lambda p: _write(p, np.zeros(200, np.int16), 16000, channels=2), "2 channels"),
    (lambda p: _write(p, np.zeros(100, np.uint8), 16000, width=1), "8-bit"),
])
def test_bad_answer_files_are_one_line_input_errors(tmp_path, make, words):
    path = tmp_path / "answer.wav"
    make(path)
    with pytest.raises(InputError, match=words) as err:
        read_wav(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_a_missing_answer_file_is_named(tmp_path):
    with pytest.raises(InputError, match="no such answer file"):
        read_wav(tmp_path / "missing.wav")


def test_write_wav_leaves_no_partial_file(tmp_path):
    write_wav(tmp_path / "out.wav", np.ones(160, np.int16))
    assert [p.name for p in tmp_path.iterdir()] == ["out.wav"]
    assert len(read_wav(tmp_path / "out.wav")) == 160


def test_frames_captured_while_muted_are_dropped_not_zeroed():
    mic = MicrophoneSource(device="FakeDeviceNotOpened")
    loud = np.full(480, 1000, np.int16).tobytes()
    mic._on_audio(loud, 480, None, None)
    with mic.muted():
        for _ in range(10):
            mic._on_audio(loud, 480, None, None)
    after = np.full(480, 7, np.int16).tobytes()
    mic._on_audio(after, 480, None, None)
    assert list(mic._frames) == [after]            # nothing of the muted time, not even zeros
    assert mic.dropped_frames == 10


def test_an_answer_given_before_the_first_question_is_kept_through_the_robot_speaking():
    """hrc talk's "no deaf seconds": what was said after the device opened, the robot's own voice excepted.

    Red if muted() drains the backlog even when keep_backlog() was asked for, or frames() does.
    """
    mic = MicrophoneSource(device="FakeDeviceNotOpened")
    mic.open = lambda: None
    early = np.full(480, 1000, np.int16).tobytes()
    mic.keep_backlog()
    mic._on_audio(early, 480, None, None)          # the human answers while the robot is still starting
    with mic.muted():
        mic._on_audio(np.full(480, 3, np.int16).tobytes(), 480, None, None)   # the robot's question
    frames = mic.frames()
    assert next(frames) == early
    mic._on_audio(early, 480, None, None)
    with mic.muted():
        pass
    assert list(mic._frames) == []                 # kept once only: later listens start fresh


def test_the_backlog_nobody_listens_to_is_bounded():
    mic = MicrophoneSource(device="FakeDeviceNotOpened")
    block = np.zeros(480, np.int16).tobytes()
    for _ in range(int(2 * MicrophoneSource.BACKLOG_S * 16000 / 480)):
        mic._on_audio(block, 480, None, None)
    assert len(mic._frames) * 0.03 == pytest.approx(MicrophoneSource.BACKLOG_S, abs=0.05)


def test_alsa_error_lines_are_counted_not_printed(capfd):
    """A real libasound error (an unknown PCM) reaches the counting handler, not stderr.

    Red if AlsaMessages.install() stops installing the handler (libasound would print "ALSA lib ... Unknown PCM").
    """
    import ctypes

    from speech.microphone import AlsaMessages

    assert AlsaMessages.install()
    before = sum(AlsaMessages.counts.values())
    asound = ctypes.CDLL(ctypes.util.find_library("asound"))
    handle = ctypes.c_void_p()
    assert asound.snd_pcm_open(ctypes.byref(handle), b"hrc_no_such_pcm", 0, 0) < 0
    assert sum(AlsaMessages.counts.values()) > before
    assert "ALSA lib" not in capfd.readouterr().err
    assert "ALSA reported" in AlsaMessages.summary()


class FakeNoSoundCardStream:
    """What PortAudio does with no sound card: every stream fails to open."""

    def __init__(self, *args, **kwargs):
        import sounddevice

        raise sounddevice.PortAudioError("Error querying device -1")


def test_no_sound_card_is_one_line_naming_the_device(monkeypatch):
    import sounddevice

    monkeypatch.setattr(sounddevice, "RawInputStream", FakeNoSoundCardStream)
    with pytest.raises(InputError) as err:
        MicrophoneSource().open()
    message = str(err.value)
    assert "default input device" in message and "-1" in message and "--device" in message
    assert "\n" not in message


def test_hrc_talk_without_any_input_device_exits_2_with_one_line(monkeypatch, capsys):
    import speech.microphone
    from hrc.cli import main

    monkeypatch.setattr(speech.microphone, "input_devices", lambda: [])
    assert main(["talk"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--device" in err and "--list-devices" in err


def _riff(data: bytes, rate: int = 16000, channels: int = 1, bits: int = 16, extensible: bool = False,
          data_size: int | None = None) -> bytes:
    """A WAV file's bytes, built by hand so the header can say what a broken recorder writes."""
    import struct

    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", 0xFFFE if extensible else 1, channels, rate, (rate * block) & 0xFFFFFFFF, block, bits)
    if extensible:  # cbSize, valid bits, channel mask, then the PCM sub-format GUID
        fmt += struct.pack("<HHI", 22, bits, 4) + bytes.fromhex("0100000000001000800000aa00389b71")
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
    body += b"data" + struct.pack("<I", len(data) if data_size is None else data_size) + data
    return b"RIFF" + struct.pack("<I", len(body)) + body


def test_a_16_bit_pcm_wav_in_the_extensible_layout_is_read_like_a_plain_one(tmp_path):
    pcm = (3000 * np.sin(np.arange(1600) / 5)).astype("<i2")
    (tmp_path / "ext.wav").write_bytes(_riff(pcm.tobytes(), extensible=True))
    (tmp_path / "plain.wav").write_bytes(_riff(pcm.tobytes()))
    assert np.array_equal(read_wav(tmp_path / "ext.wav"), pcm)
    assert np.array_equal(read_wav(tmp_path / "plain.wav"), pcm)


@pytest.mark.parametrize("blob, words", [
    (b"", "the file is empty"),
    (_riff(b"\x01\x02\x03"), "ends inside a sample"),
    (_riff(b"\0" * 320, rate=0), "sample rate of 0 Hz"),
    (_riff(b"\0" * 320, rate=1), "sample rate of 1 Hz"),
    (_riff(b"\0" * 320, rate=4_000_000_000), "sample rate of 4000000000 Hz"),
    (_riff(b"\0" * 320, data_size=32000), "truncated: the header promises 32000 bytes of audio, the file holds 320"),
    (_riff(b"\0" * 320)[:30], "no complete format chunk"),
    (_riff(b"\0" * 320, bits=32, extensible=True)[:20] + b"\x03\x00" + _riff(b"\0" * 320)[22:], "not PCM"),
])
def test_broken_wavs_say_what_is_wrong_in_one_line(tmp_path, blob, words):
    path = tmp_path / "answer.wav"
    path.write_bytes(blob)
    with pytest.raises(InputError) as err:
        read_wav(path)
    assert words in str(err.value) and str(path) in str(err.value) and "\n" not in str(err.value)
