"""Where the human's voice comes from: a WAV file or the live microphone.

Both sources hand out the same thing, 30 ms frames of 16 kHz mono int16
bytes, so the endpointer and the recogniser cannot tell them apart: a
replayed answer goes through exactly the code a spoken one does.
"""

from __future__ import annotations

import collections
import ctypes
import ctypes.util
import threading
import time
import wave
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from kit.errors import InputError
from kit.outputs import write_atomically

SAMPLE_RATE = 16000
FRAME_SAMPLES = 480                   # 30 ms: what pocketsphinx.Endpointer wants
FRAME_BYTES = FRAME_SAMPLES * 2


class AudioFileError(InputError):
    """A WAV answer that cannot be read; the message names the file."""


class AudioDeviceError(InputError):
    """A microphone that cannot be opened; the message names the device."""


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


class AlsaMessages:
    """ALSA's own error lines ("underrun occurred"), counted instead of printed.

    PortAudio's ALSA back end lets libasound write straight to the process's
    stderr: one 48 s ``--mic`` run on a busy machine printed 590 underrun
    lines between the robot's prompts.  libasound takes one process-wide
    error handler (``snd_lib_error_set_handler``); this one counts each
    message by the function that reported it, and :meth:`summary` says it
    once.  Without libasound (no ALSA at all) nothing is installed.
    """

    _HANDLER_TYPE = ctypes.CFUNCTYPE(None, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p)
    counts: collections.Counter = collections.Counter()
    _handler = None

    @classmethod
    def install(cls) -> bool:
        if cls._handler is not None:
            return True
        name = ctypes.util.find_library("asound")
        if name is None:
            return False
        try:
            library = ctypes.CDLL(name)
        except OSError:
            return False
        cls._handler = cls._HANDLER_TYPE(cls._count)  # kept referenced: libasound calls it for the life of the process
        library.snd_lib_error_set_handler(cls._handler)
        return True

    @classmethod
    def _count(cls, file, line, function, err, fmt) -> None:
        cls.counts[(function or b"?").decode(errors="replace")] += 1

    @classmethod
    def summary(cls) -> str | None:
        """One line for what ALSA reported, e.g. ``ALSA reported 590 messages (590 snd_pcm_recover: under/overruns)``."""
        total = sum(cls.counts.values())
        if not total:
            return None
        parts = ", ".join(f"{n} {function}" + (": under/overruns" if function == "snd_pcm_recover" else "")
                          for function, n in cls.counts.most_common())
        return f"ALSA reported {total} message{'s' if total > 1 else ''} ({parts}); not printed, the audio went on"


class MicrophoneSource:
    """The live microphone through sounddevice, 16 kHz mono int16.

    Frames captured while :meth:`muted` is active are dropped, not zeroed:
    digital silence inside a stream makes the VAD mistake the background
    that follows for speech (see the speech notes), and the robot must not
    hear its own voice.  What is heard outside a listen waits in a bounded
    backlog (:data:`BACKLOG_S`), which the next listen discards, unless
    :meth:`keep_backlog` asked to keep it once: then an answer given before
    the first question was even asked is heard.
    """

    #: seconds of audio kept while nobody listens; older frames are dropped
    BACKLOG_S = 15.0

    def __init__(self, device: str | int | None = None, frame_timeout_s: float = 2.0,
                 start_timeout_s: float = 8.0) -> None:
        self.device = device
        self.frame_timeout_s = frame_timeout_s
        self.start_timeout_s = start_timeout_s
        self._frames: collections.deque[bytes] = collections.deque(maxlen=int(self.BACKLOG_S * SAMPLE_RATE / FRAME_SAMPLES))
        self._arrived = threading.Condition()
        self._muted = threading.Event()
        self._started = threading.Event()
        self._keep_backlog = False
        self._stream = None
        self.dropped_frames = 0
        self.opened_at: float | None = None      # perf_counter() when the first audio arrived

    def keep_backlog(self) -> None:
        """The next listen hears what was said since the device opened (up to BACKLOG_S), robot's voice excepted."""
        self._keep_backlog = True

    def open(self) -> None:
        if self._stream is not None:
            return
        AlsaMessages.install()
        import sounddevice

        try:
            self._stream = sounddevice.RawInputStream(
                samplerate=SAMPLE_RATE, channels=1, dtype="int16", blocksize=FRAME_SAMPLES,
                device=self.device, callback=self._on_audio)
            self._stream.start()
        except (sounddevice.PortAudioError, ValueError) as err:
            self._stream = None
            raise AudioDeviceError(describe_missing_device(self.device, err)) from None
        self._wait_for_first_audio()
        self.opened_at = time.perf_counter()

    def _wait_for_first_audio(self) -> None:
        """A sound server can take seconds to deliver a new stream's first block (seen: 2.4 s
        under load); the device is only ready, and a question only asked, once it has."""
        if not self._started.wait(self.start_timeout_s):
            self.close()
            raise AudioDeviceError(
                f"input device {self.device or 'default'}: opened but gave no audio for {self.start_timeout_s:g} s; "
                "check the device with 'hrc talk --list-devices'")

    def close(self) -> None:
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()
            self._stream = None

    def _on_audio(self, indata, frames, time_info, status) -> None:
        self._started.set()
        if self._muted.is_set():
            self.dropped_frames += 1
            return
        with self._arrived:
            self._frames.append(bytes(indata))
            self._arrived.notify()

    @contextmanager
    def muted(self):
        """While the robot speaks: its own voice never reaches the recogniser."""
        self._muted.set()
        try:
            yield self
        finally:
            if not self._keep_backlog:
                self.drain()
            self._muted.clear()

    def drain(self) -> None:
        """Forget what was heard so far."""
        with self._arrived:
            self._frames.clear()

    def _next_block(self) -> bytes:
        with self._arrived:
            if not self._frames and not self._arrived.wait_for(lambda: self._frames, self.frame_timeout_s):
                raise AudioDeviceError(
                    f"input device {self.device or 'default'}: no audio for {self.frame_timeout_s:g} s; "
                    "check the device with 'hrc talk --list-devices'")
            return self._frames.popleft()

    def frames(self) -> Iterator[bytes]:
        """Frames from now on (what was heard before the question is discarded, unless :meth:`keep_backlog`)."""
        self.open()
        if not self._keep_backlog:
            self.drain()
        self._keep_backlog = False
        pending = b""
        while True:
            pending += self._next_block()
            while len(pending) >= FRAME_BYTES:
                yield pending[:FRAME_BYTES]
                pending = pending[FRAME_BYTES:]


def describe_missing_device(device, err: Exception) -> str:
    name = "the default input device" if device is None else f"input device {device!r}"
    return (f"{name} cannot be opened ({err}); choose an input device with --device "
            "(see 'hrc talk --list-devices'; scripts/null_sink.sh start provides 'pulse' without a sound card)")


def input_devices() -> list[dict]:
    """The devices sounddevice can record from (empty with no sound card)."""
    import sounddevice

    try:
        devices = sounddevice.query_devices()
    except sounddevice.PortAudioError:
        return []
    return [dict(d) | {"index": i} for i, d in enumerate(devices) if d["max_input_channels"] > 0]
