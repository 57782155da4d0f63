"""The live microphone: sounddevice, 16 kHz mono int16, in 30 ms frames.

No numpy here: ``hrc talk`` opens the microphone before anything heavy
has loaded, so that an answer given a second after the command starts is
heard (speech/audio_source.py has the WAV side and re-exports these names).
"""

from __future__ import annotations

import collections
import ctypes
import ctypes.util
import threading
import time
from contextlib import contextmanager
from typing import Iterator

from kit.errors import InputError

SAMPLE_RATE = 16000
FRAME_SAMPLES = 480                   # 30 ms: what pocketsphinx.Endpointer wants
FRAME_BYTES = FRAME_SAMPLES * 2


class AudioDeviceError(InputError):
    """A microphone that cannot be opened; the message names the device."""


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
