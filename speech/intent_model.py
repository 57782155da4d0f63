"""Speech to intent: one model over every known intent and "other", narrowed to a question's context.

The model is a softmax over the order-aware summary of the speech
embedding (pooling.py), learned by ``hrc asr calibrate`` over every intent
the shipped and given dialogues use, plus ``other`` (near-misses, the
robot's own prompts, other words, silence).  Its classes are phrases, not
intents, named ``intent:phrase`` (``yes:sure``, ``other:yesterday``): an
intent is many unlike sounds ("yes", "sure", "go ahead"), which no linear
boundary keeps together, while one phrase in many voices is one cloud.  An
intent's probability is the sum of its phrases'.  On voices held out from
learning, intent classes understood 53 % of the in-context phrases, phrase
classes 89 % (the same features, one fold; the benchmark has the figures).  A question understands only
some intents (its :class:`~dialogue.answers.Context`): at decode time the
probability of every intent outside the context is added to ``other``, so
speech outside the context is ``not_understood``, as Picovoice Rhino
returns nothing for an expression outside its context file.

The commonest answer a person gives is one word, "yes" or "no", and on
real speakers the phrase model alone missed some that a small model of
those two words hears (out of fold, 0.960 against 0.987): its shared
covariance is mostly synthesised speech, and a real "yes" on a phone
looked to it like espeak-ng's "get" or "yet".  So the model also holds a
word model: yes / no / other over the mean pool, learned from the real
recordings only.  Where it is surer than the phrase model that the speech
is the word "yes" (or "no"), the phrase class ``yes:yes`` (``no:no``) is
raised to its belief, and every class is renormalised.  It only ever
raises the single words, so the phrases ("sure", "no thanks") and the
near-misses keep the phrase model's verdict.  The answer
is the likeliest intent in the context if it beats ``other`` and reaches
the threshold calibration chose out of fold for that context (a question
whose context calibration never saw gets the yes / no question's).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from kit.errors import InputError
from . import pooling
from .softmax import OTHER, SoftmaxModel

CALIBRATE_HINT = "hrc asr calibrate --dialogues DIR"


def class_name(intent: str, phrase: str) -> str:
    return f"{intent}:{phrase}"


def intent_of(name: str) -> str:
    return name.split(":", 1)[0]


def context_key(intents: Iterable[str]) -> str:
    """A context as the thresholds are stored: its intents, sorted, comma-separated."""
    return ",".join(sorted(set(intents)))


@dataclass
class IntentModel:
    softmax: SoftmaxModel            # classes: "intent:phrase", "other:phrase"
    threshold: float                 # the yes / no question's, and any context calibration never saw
    pools: tuple[str, ...] = pooling.POOLS
    thresholds: dict[str, float] = field(default_factory=dict)     # context_key -> its own threshold
    words: SoftmaxModel | None = None    # yes / no / other over the mean pool, learned from real recordings

    def threshold_for(self, context: Iterable[str]) -> float:
        return self.thresholds.get(context_key(context), self.threshold)

    @property
    def intents(self) -> list[str]:
        return sorted({intent_of(c) for c in self.softmax.classes} - {OTHER})

    @property
    def phrases(self) -> dict[str, list[str]]:
        """Each intent's phrases (and other's) as learned."""
        out: dict[str, list[str]] = {}
        for name in self.softmax.classes:
            out.setdefault(intent_of(name), []).append(name.split(":", 1)[1])
        return out

    def require(self, intents: Iterable[str]) -> None:
        """One line naming the first intent this model was never taught, and how to teach it."""
        known = set(self.intents)
        for intent in intents:
            if intent not in known:
                raise InputError(f"intent {intent!r}: the recogniser has no model for it (it knows "
                                 f"{', '.join(sorted(known))}); learn it with '{CALIBRATE_HINT}' "
                                 "(DIR: the folder of the dialogue that uses it)")

    def scores(self, frames: np.ndarray) -> np.ndarray:
        """The probability of every class, for one segment's embedding frames."""
        return self.probabilities(pooling.pooled(frames, self.pools))[0]

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        """(n, features) pooled as ``pools`` -> each row's class probabilities, the single words raised to the word
        model's belief in them."""
        p = self.softmax.probabilities(x)
        if self.words is None:
            return p
        return raised(self.softmax.classes, p, self.words.classes,
                      self.words.probabilities(np.atleast_2d(x)[:, pooling.columns(self.pools, pooling.MEAN)]))

    def decide(self, p: np.ndarray, context: Iterable[str]) -> tuple[str, float, str]:
        """(intent, probability, likeliest phrase), or OTHER with its probability once the intents outside the
        context are other."""
        context = list(context)
        intent, probability = decide(self.softmax.classes, p, context, self.threshold_for(context))
        phrase = max((k for k in range(len(p)) if intent_of(self.softmax.classes[k]) == intent), key=lambda k: p[k])
        return intent, probability, self.softmax.classes[phrase].split(":", 1)[1]

    def to_dict(self) -> dict:
        out = {"pools": list(self.pools), "threshold": self.threshold, "thresholds": dict(self.thresholds),
               "model": self.softmax.to_dict(packed=True)}
        if self.words is not None:
            out["words"] = self.words.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "IntentModel":
        """Raise ValueError naming what is wrong with a stored intent model."""
        if not isinstance(data, dict):
            raise ValueError("needs pools, threshold and model")
        pools = tuple(data.get("pools") or ())
        try:
            features = pooling.size(pools)
        except ValueError as err:
            raise ValueError(f"pools: {err}") from None
        softmax = SoftmaxModel.from_dict(data.get("model") or {}, features)
        names = softmax.classes
        if len(set(names)) != len(names) or not all(":" in n for n in names) or OTHER not in map(intent_of, names):
            raise ValueError(f"model classes must be distinct 'intent:phrase' names, some of them {OTHER!r}")
        threshold = data.get("threshold")
        if not _probability(threshold):
            raise ValueError(f"threshold {threshold!r}: give a probability between 0 and 1")
        thresholds = data.get("thresholds") or {}
        if not isinstance(thresholds, dict):
            raise ValueError("thresholds: give a mapping of context (its intents, comma-separated) to a threshold")
        for key, value in thresholds.items():
            if not _probability(value):
                raise ValueError(f"thresholds.{key}: {value!r}: give a probability between 0 and 1")
        words = None
        if data.get("words") is not None:
            if pooling.MEAN not in pools:
                raise ValueError(f"words: the word model reads the {pooling.MEAN!r} pool, which pools lacks")
            try:
                words = SoftmaxModel.from_dict(data["words"], pooling.SIZES[pooling.MEAN])
            except ValueError as err:
                raise ValueError(f"words: {err}") from None
            if not set(words.classes) <= set(WORDS) | {OTHER}:
                raise ValueError(f"words: classes {words.classes}: give some of {', '.join(WORDS)} and {OTHER}")
        return cls(softmax, float(threshold), pools, {str(k): float(v) for k, v in thresholds.items()}, words)


#: the single-word answers the word model knows, each raising its own phrase class ("yes:yes")
WORDS = ("yes", "no")


def raised(classes: list[str], p: np.ndarray, word_classes: list[str], q: np.ndarray) -> np.ndarray:
    """Each word's phrase class raised to the word model's probability where that is higher, rows renormalised."""
    p = np.array(p, dtype=np.float64)
    for k, word in enumerate(word_classes):
        name = class_name(word, word)
        if word in WORDS and name in classes:
            j = classes.index(name)
            p[:, j] = np.maximum(p[:, j], q[:, k])
    return p / p.sum(axis=1, keepdims=True)


def _probability(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0 < value < 1


def narrow(classes: list[str], p: np.ndarray, context: Iterable[str]) -> dict[str, float]:
    """Intent -> probability (its phrases' summed) with every intent outside ``context`` counted as other."""
    wanted = set(context)
    out = {OTHER: 0.0}
    for c, v in zip(classes, p):
        intent = intent_of(c)
        key = intent if intent in wanted else OTHER
        out[key] = out.get(key, 0.0) + float(v)
    return out


def decide(classes: list[str], p: np.ndarray, context: Iterable[str], threshold: float) -> tuple[str, float]:
    """The likeliest intent of the context if it beats other and reaches ``threshold``; else OTHER."""
    narrowed = narrow(classes, p, context)
    best = max((c for c in narrowed if c != OTHER), key=narrowed.get, default=OTHER)
    if best == OTHER or narrowed[best] < max(threshold, narrowed[OTHER]):
        return OTHER, narrowed[OTHER]
    return best, narrowed[best]
