"""Cut one answer out of a stream of 30 ms frames, with bounded waits.

A fresh ``pocketsphinx.Endpointer`` per answer: its VAD state, like the
decoder's feature state, must not carry one answer's history into the
next.  Both waits are bounded in audio time, because loud noise looks like
speech to the VAD and would otherwise never end (speech notes, pitfall 7).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterable

import numpy as np
import pocketsphinx

from .audio_source import FRAME_BYTES, SAMPLE_RATE

FRAME_S = FRAME_BYTES / 2 / SAMPLE_RATE

ENDED_BY_SILENCE = "silence"          # the VAD heard the speaker stop
ENDED_BY_LIMIT = "limit"              # the utterance ran past max_utterance_s
ENDED_BY_STREAM = "stream_end"        # the source ran out (end of a WAV)


@dataclass
class SpeechSegment:
    pcm: np.ndarray                   # int16 16 kHz, the speech and a little context
    start_s: float                    # stream time the VAD put the start at
    end_s: float                      # stream time of the end of speech
    ended_by: str
    consumed_s: float                 # audio taken from the source, waiting included
    end_wall: float                   # perf_counter() when the end was known


@dataclass
class Endpointing:
    """Bounds and VAD settings; the defaults are the measured good ones."""

    max_wait_s: float = 6.0
    max_utterance_s: float = 3.0
    window_s: float = 0.3             # 1.0 s missed 51 of 60 short answers
    ratio: float = 0.9
    vad_mode: int = 0

    def capture(self, frames: Iterable[bytes]) -> tuple[SpeechSegment | None, float]:
        """The first utterance in ``frames``, or None; and the seconds consumed."""
        endpointer = pocketsphinx.Endpointer(window=self.window_s, ratio=self.ratio, vad_mode=self.vad_mode)
        assert endpointer.frame_bytes == FRAME_BYTES, "the endpointer wants another frame size"
        speech: list[bytes] = []
        consumed = 0.0
        for frame in frames:
            consumed += FRAME_S
            piece = endpointer.process(frame)
            if piece is not None:
                speech.append(piece)
            if speech and not endpointer.in_speech:
                return self._segment(speech, endpointer, ENDED_BY_SILENCE, consumed), consumed
            if speech and consumed - endpointer.speech_start >= self.max_utterance_s:
                return self._segment(speech, endpointer, ENDED_BY_LIMIT, consumed), consumed
            if not speech and consumed >= self.max_wait_s:
                return None, consumed
        return self._at_stream_end(endpointer, speech, consumed), consumed

    def _at_stream_end(self, endpointer, speech: list[bytes], consumed: float) -> SpeechSegment | None:
        tail = endpointer.end_stream(b"\0\0")  # an empty buffer raises IndexError
        if tail:
            speech.append(tail)
        if not speech:
            return None
        return self._segment(speech, endpointer, ENDED_BY_STREAM, consumed)

    @staticmethod
    def _segment(speech: list[bytes], endpointer, ended_by: str, consumed: float) -> SpeechSegment:
        pcm = np.frombuffer(b"".join(speech), dtype="<i2")
        end_s = consumed if ended_by != ENDED_BY_SILENCE else float(endpointer.speech_end)
        return SpeechSegment(pcm, float(endpointer.speech_start), end_s, ended_by, consumed, time.perf_counter())
