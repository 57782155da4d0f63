"""Where the human's voice comes from: a WAV file or the live microphone.

Both sources hand out the same thing, 30 ms frames of 16 kHz mono int16
bytes, so the endpointer and the recogniser cannot tell them apart: a
replayed answer goes through exactly the code a spoken one does.  The live
microphone is speech/microphone.py (no numpy, so it opens before the rest
has loaded); its names are importable from here too.
"""

from __future__ import annotations

import wave
from pathlib import Path
from typing import Iterator

import numpy as np

from kit.errors import InputError
from kit.outputs import write_atomically

from .microphone import (FRAME_BYTES, FRAME_SAMPLES, SAMPLE_RATE, AlsaMessages, AudioDeviceError,  # noqa: F401
                         MicrophoneSource, describe_missing_device, input_devices)


class AudioFileError(InputError):
    """A WAV answer that cannot be read; the message names the file."""


def resample(pcm: np.ndarray, from_rate: int, to_rate: int = SAMPLE_RATE) -> np.ndarray:
    """Band-limit then interpolate: pyttsx3 writes 22,050 Hz, the model wants 16 kHz."""
    if from_rate == to_rate or len(pcm) == 0:
        return pcm.astype(np.int16, copy=False)
    x = pcm.astype(np.float64)
    if to_rate < from_rate:
        x = np.convolve(x, _lowpass(0.5 * to_rate / from_rate), mode="same")
    n_out = int(round(len(x) * to_rate / from_rate))
    t_out = np.arange(n_out) * (from_rate / to_rate)
    y = np.interp(t_out, np.arange(len(x)), x)
    return np.clip(np.round(y), -32768, 32767).astype(np.int16)


def _lowpass(cutoff: float, taps: int = 63) -> np.ndarray:
    """Windowed-sinc FIR with cutoff as a fraction of the input rate."""
    n = np.arange(taps) - (taps - 1) / 2
    h = 2 * cutoff * np.sinc(2 * cutoff * n) * np.hamming(taps)
    return h / h.sum()


#: sample rates an answer may have (telephone to studio); anything else is a broken header
RATE_RANGE = (8000, 96000)
WAVE_FORMAT_PCM, WAVE_FORMAT_EXTENSIBLE = 0x0001, 0xFFFE
MAX_WAV_BYTES = 200_000_000  # about an hour and a half at 16 kHz; an answer is seconds


def read_wav(path: str | Path) -> np.ndarray:
    """A mono 16-bit PCM WAV at any sensible rate, as 16 kHz int16 samples.

    Read chunk by chunk rather than with the ``wave`` module, which refuses
    the WAVE_FORMAT_EXTENSIBLE layout many recorders write and says "()"
    about an empty file: every refusal here names what is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise AudioFileError(f"{path}: no such answer file; give an existing WAV path")
    if path.stat().st_size > MAX_WAV_BYTES:
        raise AudioFileError(f"{path}: {path.stat().st_size} bytes is too long for an answer; give a clip of seconds")
    try:
        channels, width, rate, data = _riff_pcm(path.read_bytes())
    except ValueError as err:
        raise AudioFileError(f"{path}: not a readable WAV file ({err}); give a 16-bit PCM WAV") from None
    if channels != 1:
        raise AudioFileError(f"{path}: has {channels} channels; answers must be mono (one-channel) WAV")
    if width != 2:
        raise AudioFileError(f"{path}: {8 * width}-bit samples; answers must be 16-bit PCM WAV")
    if not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
        raise AudioFileError(f"{path}: a sample rate of {rate} Hz; answers must be recorded at "
                             f"{RATE_RANGE[0]}-{RATE_RANGE[1]} Hz (16000 is best)")
    if len(data) % 2:
        raise AudioFileError(f"{path}: truncated: the audio ends inside a sample ({len(data)} bytes of 16-bit audio); "
                             "re-export the WAV")
    return resample(np.frombuffer(data, dtype="<i2"), rate)


def _riff_pcm(blob: bytes) -> tuple[int, int, int, bytes]:
    """(channels, bytes per sample, rate, audio bytes) of a PCM RIFF/WAVE file; ValueError says why not."""
    if not blob:
        raise ValueError("the file is empty")
    if len(blob) < 12 or blob[:4] != b"RIFF" or blob[8:12] != b"WAVE":
        raise ValueError("no RIFF/WAVE header")
    fmt = data = None
    at = 12
    while at + 8 <= len(blob):
        chunk, size = blob[at:at + 4], int.from_bytes(blob[at + 4:at + 8], "little")
        body = blob[at + 8:at + 8 + size]
        if chunk == b"fmt ":
            fmt = body
        elif chunk == b"data":
            if fmt is None:
                raise ValueError("the audio comes before its format chunk")
            if len(body) < size:
                raise ValueError(f"truncated: the header promises {size} bytes of audio, the file holds {len(body)}")
            data = body
            break
        at += 8 + size + (size & 1)
    if fmt is None or len(fmt) < 16:
        raise ValueError("no complete format chunk")
    kind, channels, rate = int.from_bytes(fmt[0:2], "little"), int.from_bytes(fmt[2:4], "little"), int.from_bytes(fmt[4:8], "little")
    bits = int.from_bytes(fmt[14:16], "little")
    if kind == WAVE_FORMAT_EXTENSIBLE and len(fmt) >= 26:
        kind = int.from_bytes(fmt[24:26], "little")  # the sub-format GUID starts with the plain format code
    if kind != WAVE_FORMAT_PCM:
        raise ValueError(f"format code {kind:#06x} is not PCM (compressed or float audio)")
    if data is None:
        raise ValueError("no audio data chunk (truncated?)")
    if channels < 1 or bits % 8 or bits == 0:
        raise ValueError(f"{channels} channels of {bits}-bit samples")
    return channels, bits // 8, rate, data


def write_wav(path: str | Path, pcm: np.ndarray, rate: int = SAMPLE_RATE) -> None:
    """Write to a temporary name, then rename: never a half-written WAV."""
    def write(temporary: Path) -> None:
        with wave.open(str(temporary), "wb") as wav:
            wav.setnchannels(1)
            wav.setsampwidth(2)
            wav.setframerate(rate)
            wav.writeframes(np.asarray(pcm, dtype="<i2").tobytes())

    write_atomically(path, write)


def frames_of(pcm: np.ndarray) -> Iterator[bytes]:
    """Exact 30 ms frames; the last partial one is zero-padded (under 30 ms)."""
    data = np.asarray(pcm, dtype="<i2").tobytes()
    for start in range(0, len(data), FRAME_BYTES):
        frame = data[start:start + FRAME_BYTES]
        yield frame.ljust(FRAME_BYTES, b"\0")


DITHER_SEED = 20261215


def dithered(frames: Iterator[bytes], seed: int = DITHER_SEED) -> Iterator[bytes]:
    """Frames with +-1 LSB of seeded triangular dither.

    Exact digital silence (raw TTS output, a null sink with nothing
    playing) is a sound no room makes; PocketSphinx's VAD and features
    misjudge it, so the same answer is heard or not depending on whether
    its pauses hold zeros or the faintest noise.  Dither makes them alike,
    and the seed keeps a replay deterministic.
    """
    rng = np.random.default_rng(seed)
    for frame in frames:
        x = np.frombuffer(frame, dtype="<i2").astype(np.int32) + tpdf_dither(len(frame) // 2, rng)
        yield np.clip(x, -32768, 32767).astype("<i2").tobytes()


def tpdf_dither(n: int, rng: np.random.Generator) -> np.ndarray:
    """n samples of triangular dither of +-1 LSB."""
    return rng.integers(0, 2, n) - rng.integers(0, 2, n)


class WavSource:
    """One WAV answer, frame by frame, then the end of the stream."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.pcm = read_wav(self.path)

    def frames(self) -> Iterator[bytes]:
        return frames_of(self.pcm)
