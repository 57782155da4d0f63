"""A listener hears one answer: source -> endpointer -> recogniser.

:class:`ReplayListener` and :class:`MicrophoneListener` differ only in the
source of frames; endpointing and decoding are the same code
(:meth:`FrameListener.hear`), so a replayed WAV tests the path a spoken
answer takes.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator, TextIO

from dialogue.answers import NO_SPEECH, YES_NO, Answer, Context
from .asr import YesNoRecognizer
from .audio_source import AlsaMessages, MicrophoneSource, WavSource, dithered, read_wav, write_wav
from .endpoint import Endpointing


class FrameListener:
    """Endpoint one utterance out of a frame stream and decode it."""

    def __init__(self, recognizer: YesNoRecognizer | None = None, endpointing: Endpointing | None = None,
                 record_dir: str | Path | None = None) -> None:
        self.recognizer = recognizer or YesNoRecognizer()
        self.endpointing = endpointing or Endpointing()
        self.record_dir = Path(record_dir) if record_dir else None
        self._owns_recognizer = recognizer is None
        self._heard = 0

    def hear(self, frames: Iterable[bytes], context: Context | None = None) -> Answer:
        """One answer out of ``frames``; ``context`` is what the question understands (None: yes/no)."""
        self.recognizer.require(context)       # an intent with no model is refused before anyone speaks
        self.recognizer.warm_up()              # decoder start-up is not answer latency
        segment, consumed = self.endpointing.capture(dithered(frames))
        if segment is None:
            return Answer(intent=NO_SPEECH, confidence=1.0, audio_s=consumed,
                          timings={"rejected_by": "no_speech_in_time", "waited_s": round(consumed, 3)})
        answer = self.recognizer.decode(segment.pcm, context)
        answer.latency_ms = 1000 * (time.perf_counter() - segment.end_wall)
        answer.audio_s = consumed
        answer.timings.update(speech_start_s=round(segment.start_s, 3), speech_end_s=round(segment.end_s, 3),
                              ended_by=segment.ended_by)
        if self.record_dir is not None:
            answer.wav_path = str(self._record(segment.pcm))
        return answer

    def _record(self, pcm) -> Path:
        """Keep what was heard for the run's record (answer_001.wav, ...)."""
        self._heard += 1
        self.record_dir.mkdir(parents=True, exist_ok=True)
        path = self.record_dir / f"answer_{self._heard:03d}.wav"
        write_wav(path, pcm)
        return path

    def close(self) -> None:
        if self._owns_recognizer:
            self.recognizer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def muted(self) -> Iterator[None]:
        """Nothing to mute on a replay; the microphone listener overrides this."""
        yield


class ReplayListener(FrameListener):
    """Each :meth:`listen` replays the next WAV as if it were spoken now.

    The files are checked when the listener is built, so a bad answer file
    is reported before the dialogue starts, not halfway through it.
    """

    def __init__(self, wav_paths: Iterable[str | Path], recognizer: YesNoRecognizer | None = None,
                 endpointing: Endpointing | None = None) -> None:
        super().__init__(recognizer, endpointing)
        self.wav_paths = [Path(p) for p in wav_paths]
        for path in self.wav_paths:
            read_wav(path)
        self._next = 0

    @property
    def remaining(self) -> int:
        return len(self.wav_paths) - self._next

    def listen(self, context: Context | None = None) -> Answer:
        if self._next >= len(self.wav_paths):
            return Answer(intent=NO_SPEECH, confidence=1.0, timings={"rejected_by": "no_more_answers"})
        path = self.wav_paths[self._next]
        self._next += 1
        answer = self.hear(WavSource(path).frames(), context)
        answer.wav_path = str(path)
        return answer


class MicrophoneListener(FrameListener):
    """Answers spoken at the microphone (sounddevice, 16 kHz mono).

    With a ``cue`` stream, each time listening starts a line there says so
    and what the question understands, so a person can see when to speak;
    on closing, one line says what ALSA reported (counted, not printed).
    """

    def __init__(self, device: str | int | None = None, recognizer: YesNoRecognizer | None = None,
                 endpointing: Endpointing | None = None, source: MicrophoneSource | None = None,
                 record_dir: str | Path | None = None, cue: TextIO | None = None) -> None:
        super().__init__(recognizer, endpointing, record_dir)
        self.source = source or MicrophoneSource(device)
        self.cue = cue

    def open(self, hear_from_now: bool = False) -> "MicrophoneListener":
        """Open the device and start the decoder now: errors surface before any question.

        ``hear_from_now``: the first answer may be given from this moment on,
        before the question is asked or while the decoder starts (``hrc
        talk``): the device opens first and what it hears is kept.
        """
        self.source.open()
        if hear_from_now:
            self.source.keep_backlog()
        self.recognizer.warm_up()
        return self

    def listen(self, context: Context | None = None) -> Answer:
        if self.cue is not None:
            answers = " / ".join((context or YES_NO).answers)
            print(f"[listening: say {answers}; or 'say that again', 'wait']", file=self.cue, flush=True)
        return self.hear(self.source.frames(), context)

    def pause(self, seconds: float) -> None:
        """Let a wait the human asked for pass in wall time; what is said meanwhile is not an answer."""
        time.sleep(seconds)
        self.source.drain()

    def muted(self):
        return self.source.muted()

    def close(self) -> None:
        self.source.close()
        super().close()
        if self.cue is not None and AlsaMessages.summary():
            print(f"note: {AlsaMessages.summary()}", file=self.cue, flush=True)
            AlsaMessages.counts.clear()

