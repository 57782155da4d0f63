"""What one spoken answer came to, and the two speech ports a dialogue uses.

The dialogue machines see only :class:`Answer` values, so the same machine
runs on a live microphone, on replayed WAV files or on a text fake.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

YES = "yes"
NO = "no"
NOT_UNDERSTOOD = "not_understood"
NO_SPEECH = "no_speech"
ANSWER_WORDS = (YES, NO, NOT_UNDERSTOOD, NO_SPEECH)


@dataclass
class Answer:
    word: str                     # one of ANSWER_WORDS
    confidence: float = 0.0       # 0..1
    heard: str = ""               # the decoder's raw hypothesis, if any
    latency_ms: float = 0.0       # wall ms from end of speech to decision
    audio_s: float = 0.0          # seconds of audio consumed (simulated time)
    wav_path: str | None = None   # where the answer's audio was kept, if it was
    timings: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.word not in ANSWER_WORDS:
            raise ValueError(f"answer word {self.word!r} is not one of {ANSWER_WORDS}")


@dataclass
class Utterance:
    text: str
    wav_path: str | None = None
    duration_s: float = 0.0


class SpeechFailed(RuntimeError):
    """The speaker or the listener broke in the middle of a dialogue (a prompt
    that could not be rendered or played, a microphone that vanished).

    Not the user's input: the dialogue manager still frees the node with the
    dialogue's fallback, but reports the dialogue as failed, never as talked
    through.
    """


class Speaker(Protocol):
    def say(self, text: str) -> Utterance: ...


class Listener(Protocol):
    def listen(self) -> Answer: ...
