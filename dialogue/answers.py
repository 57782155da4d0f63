"""What one spoken answer came to, what a question understands, and the two speech ports a dialogue uses.

An answer is an *intent*: a name such as ``yes``, ``no``, ``repeat`` or a
dialogue's own ``pink``, which many phrases can say ("sure", "go ahead").
A :class:`Context` is what the current question understands: each intent's
phrases.  The dialogue machines see only :class:`Answer` values, so the
same machine runs on a live microphone, on replayed WAV files or on a text
fake; a listener is told the context and may use it to restrict what it
hears (speech outside the context is ``not_understood``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Protocol

from pydantic import Field, model_validator

from dialogue.intents import IntentPhrases, normal_phrase
from kit.schema import Problem, Schema, load

YES = "yes"
NO = "no"
#: understood by every question: say the question again (not counted as a try)
REPEAT = "repeat"
#: understood by every question: wait a bounded time, then ask again
WAIT = "wait"
NOT_UNDERSTOOD = "not_understood"
NO_SPEECH = "no_speech"
#: what the machine generates for every question; a config never writes these
COMMON_INTENTS = (REPEAT, WAIT)
#: answers that are no intent: the retry policy handles them
NON_ANSWERS = (NOT_UNDERSTOOD, NO_SPEECH)
#: kept for callers of the yes/no era
ANSWER_WORDS = (YES, NO, NOT_UNDERSTOOD, NO_SPEECH)

INTENT_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
SHIPPED_INTENTS_FILE = Path(__file__).with_name("intents.yaml")


def is_intent_name(name: object) -> bool:
    return isinstance(name, str) and bool(INTENT_NAME.match(name))


@dataclass
class Answer:
    intent: str                   # an intent name, or not_understood / no_speech
    confidence: float = 0.0       # 0..1
    heard: str = ""               # the decoder's raw hypothesis, if any
    latency_ms: float = 0.0       # wall ms from end of speech to decision
    audio_s: float = 0.0          # seconds of audio consumed (simulated time)
    wav_path: str | None = None   # where the answer's audio was kept, if it was
    timings: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not is_intent_name(self.intent):
            raise ValueError(f"answer intent {self.intent!r} is not an intent name (lower-case letters, digits, _)")

    @property
    def word(self) -> str:
        """The yes/no era's name for :attr:`intent`; read-only, to be removed."""
        return self.intent


@dataclass(frozen=True)
class Context:
    """The intents one question understands: intent name -> its phrases.

    Always includes ``repeat`` and ``wait``; build one with :func:`context`
    to have them added from the shipped intents.
    """

    name: str
    intents: Mapping[str, tuple[str, ...]]

    def __post_init__(self) -> None:
        frozen = {}
        for intent, phrases in self.intents.items():
            if not is_intent_name(intent) or intent in NON_ANSWERS:
                raise ValueError(f"context {self.name!r}: {intent!r} is not an intent name")
            frozen[intent] = tuple(normal_phrase(p) for p in phrases)
            if not frozen[intent]:
                raise ValueError(f"context {self.name!r}: intent {intent!r} has no phrases")
        missing = [intent for intent in COMMON_INTENTS if intent not in frozen]
        if missing:
            raise ValueError(f"context {self.name!r}: lacks {', '.join(missing)}; every question understands them")
        object.__setattr__(self, "intents", MappingProxyType(frozen))

    def __hash__(self) -> int:
        return hash((self.name, tuple(sorted(self.intents.items()))))

    @property
    def answers(self) -> tuple[str, ...]:
        """The intents that move the dialogue on: all but repeat and wait."""
        return tuple(i for i in self.intents if i not in COMMON_INTENTS)

    def intent_of(self, phrase: str) -> str | None:
        """The intent a phrase says in this context, if it is one of its phrases."""
        wanted = normal_phrase(phrase)
        return next((intent for intent, phrases in self.intents.items() if wanted in phrases), None)


class IntentPhrasesFile(Schema):
    """The intents every dialogue may use (`dialogue/intents.yaml`), each with the phrases that say it."""

    intents: IntentPhrases = Field(description="intent name -> the phrases a person says for it (lower-case words, "
                                   "letters, spaces, ' and - only; a phrase says one intent only); `yes`, `no`, "
                                   "`repeat` and `wait` are required")

    @model_validator(mode="after")
    def _every_question_understands_these(self) -> "IntentPhrasesFile":
        missing = [name for name in (YES, NO) + COMMON_INTENTS if name not in self.intents]
        if missing:
            raise Problem(("intents",), f"lacks {', '.join(missing)}; every yes / no question understands yes and no, "
                          f"and every question repeat and wait, so give each its phrases")
        return self


def read_intents(path: str | Path, sayable: bool = False) -> dict[str, tuple[str, ...]]:
    """An intents file (``intents: {name: [phrase, ...]}``) as intent -> phrases, checked against its schema
    (``sayable``: and by espeak-ng)."""
    intents = load(IntentPhrasesFile, path, "intents file", context={"sayable": sayable}, yes_no_words=True).intents
    return {name: tuple(phrases) for name, phrases in intents.items()}


#: the shipped intents (yes, no, repeat, wait), read once
SHIPPED_INTENTS: Mapping[str, tuple[str, ...]] = MappingProxyType(read_intents(SHIPPED_INTENTS_FILE))


def context(name: str, intents: Mapping[str, tuple[str, ...]]) -> Context:
    """A context of ``intents`` plus the shipped repeat and wait."""
    return Context(name, {**intents, **{i: SHIPPED_INTENTS[i] for i in COMMON_INTENTS if i not in intents}})


#: what a question understands when nobody says otherwise: yes, no, repeat, wait
YES_NO = context("yes_no", {YES: SHIPPED_INTENTS[YES], NO: SHIPPED_INTENTS[NO]})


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
    def listen(self, context: Context | None = None) -> Answer:
        """One answer, restricted to ``context`` (None: :data:`YES_NO`)."""
        ...
