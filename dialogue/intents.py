"""Phrases a person may say for an intent: which are allowed, and which espeak-ng can say.

A recogniser learns each intent from its phrases spoken by espeak-ng, so a
phrase must be words as a person says them, in a form espeak-ng reads as
words.  The rule, in two parts:

1. **Characters** (checked whenever a dialogue loads): Latin letters
   (accents allowed), spaces, apostrophes and hyphens; at most
   :data:`MAX_PHRASE_WORDS` words.  Digits are refused (write "two", not
   "2": espeak-ng would read "42" as "forty-two", the recogniser would
   learn that, and nobody reads the config the same way), as are symbols
   ("&") and punctuation, and other scripts (an English voice spells
   "привет" letter by letter).
2. **espeak-ng** (``hrc dialogue check``, :func:`unsayable`): the en-us
   voice must turn the phrase into phonemes (``espeak-ng -q -x``), and must
   not spell a word of it letter by letter (``-X`` traces "Unpronouncable?"
   for a word it doubts, then either "Translate" when it reads it after all,
   as for "thanks", or the letters' names, as for "tv", "shh" or "zzz");
   write such a word as it is said ("tee vee", "shush").
"""

from __future__ import annotations

import shutil
import subprocess
import unicodedata
from typing import Annotated, Any, Iterable, Mapping

from pydantic import AfterValidator, BeforeValidator, Field, ValidationInfo

from kit.schema import Problem, shown

MAX_PHRASE_WORDS = 8
MAX_PHRASE_CHARS = 100
#: phrases per intent, and intents per file
MAX_PHRASES = 50
MAX_INTENTS = 50
VOICE = "en-us"
ESPEAK_TIMEOUT_S = 30.0
_JOINERS = " '-"
_LOWER = "abcdefghijklmnopqrstuvwxyz"


def normal_phrase(text: str) -> str:
    """A phrase as compared and spoken: lower case, single spaces."""
    return " ".join(str(text).lower().split())


def phrase_problem(phrase: str) -> str | None:
    """What is wrong with a phrase's characters, or None; ``phrase`` is normalised (lower case, single spaces)."""
    if not phrase:
        return "is empty; write the words a person says"
    for char in phrase:
        if char.isdigit():
            return f"has the digit {char!r}; write numbers as words ('two', not '2')"
        if char in _JOINERS:
            continue
        if not char.isalpha():
            return f"has {char!r}, which is not a letter; write only words (letters, spaces, ' and -)"
        if not unicodedata.name(char, "").startswith("LATIN"):
            return f"has {char!r}, which is not a Latin letter; the English voice would spell it letter by letter"
    if not any(char.isalpha() for char in phrase):
        return "has no letters; write the words a person says"
    if len(phrase.split()) > MAX_PHRASE_WORDS:
        return f"has {len(phrase.split())} words; a spoken answer here is at most {MAX_PHRASE_WORDS}"
    return None


def unsayable(phrases: Iterable[str], voice: str = VOICE) -> dict[str, str]:
    """Phrase -> why espeak-ng cannot say it, for each phrase it cannot say (phrases must pass :func:`phrase_problem`)."""
    phrases = sorted(set(phrases))
    if not phrases:
        return {}
    phonemes = _espeak(phrases, voice, "-x").splitlines()
    if len(phonemes) != len(phrases):  # espeak-ng joined or dropped a line: ask about each phrase alone
        phonemes = [_espeak([p], voice, "-x").strip() for p in phrases]
    trace = _espeak(phrases, voice, "-X")
    spelt = _quoted(trace, "Unpronouncable? '") - _quoted(trace, "Translate '")  # doubted, and then not read as a word
    problems = {}
    for phrase, spoken in zip(phrases, phonemes):
        words = [w for w in phrase.replace("-", " ").split() if w.strip("'") in spelt or w in spelt]
        if not spoken.strip():
            problems[phrase] = f"espeak-ng ({voice}) turns it into no sound; write words it can say"
        elif words:
            problems[phrase] = (f"espeak-ng ({voice}) would spell {words[0]!r} letter by letter; "
                                f"write it as it is said")
    return problems


def _quoted(trace: str, prefix: str) -> set[str]:
    return {line[len(prefix):].rsplit("'", 1)[0] for line in trace.splitlines() if line.startswith(prefix)}


def _espeak(phrases: list[str], voice: str, mode: str) -> str:
    program = shutil.which("espeak-ng")
    if program is None:
        from kit.errors import InputError
        raise InputError("espeak-ng is not installed, so phrases cannot be checked; run scripts/install.sh")
    done = subprocess.run([program, "-q", mode, "-v", voice], input="\n".join(phrases) + "\n", capture_output=True,
                          text=True, timeout=ESPEAK_TIMEOUT_S, check=False)
    return done.stdout


def phrase_owners(sources: Iterable[tuple[str, Mapping[str, tuple[str, ...]]]]) -> tuple[dict[str, tuple[str, str]], tuple | None]:
    """Each phrase's (intent, source), and the first clash: (phrase, first (intent, source), second (intent, source)).

    ``sources`` are (where, intent -> phrases) pairs, e.g. the shipped file
    then a dialogue; a phrase may belong to one intent only, once.
    """
    owners: dict[str, tuple[str, str]] = {}
    for where, intents in sources:
        for intent, phrases in intents.items():
            for phrase in phrases:
                if phrase in owners:
                    return owners, (phrase, owners[phrase], (intent, where))
                owners[phrase] = (intent, where)
    return owners, None


# -- as a schema: the intents of dialogue/intents.yaml and of a dialogue's intents: ---------------------

def _lower_name(value: Any) -> str:
    if not isinstance(value, str) or not value or value[0] not in _LOWER or \
            any(c not in _LOWER + "0123456789_" for c in value) or len(value) > 64:
        raise ValueError(f"{value!r} is not a lower-case name (letters, digits, _; at most 64)")
    return value


def _phrase(value: Any) -> str:
    if not isinstance(value, str):
        raise ValueError(f"phrase {shown(value)} is not text; write the words in quotes")
    if len(value) > MAX_PHRASE_CHARS:
        raise ValueError(f"a phrase of {len(value)} characters; a spoken answer is under {MAX_PHRASE_CHARS}")
    problem = phrase_problem(normal_phrase(value))
    if problem:
        raise ValueError(f"phrase {value!r} {problem}")
    return normal_phrase(value)


def _one_intent_per_phrase(intents: dict[str, list[str]], info: ValidationInfo) -> dict[str, list[str]]:
    """Each phrase says one intent, once; with ``sayable`` in the context, espeak-ng can say each."""
    _, clash = phrase_owners([("", intents)])
    if clash:
        phrase, (first, _), (second, _) = clash
        owner = "listed twice" if first == second else f"also a phrase of intent {first!r}"
        raise Problem((second, len(intents[second]) - 1 - intents[second][::-1].index(phrase)),
                      f"phrase {phrase!r} is {owner}; a phrase may say one intent only")
    if (info.context or {}).get("sayable"):
        problems = unsayable(p for phrases in intents.values() for p in phrases)
        for name, phrases in intents.items():
            for index, phrase in enumerate(phrases):
                if phrase in problems:
                    raise Problem((name, index), f"phrase {phrase!r}: {problems[phrase]}")
    return intents


LOWER_NAME_PATTERN = r"^[a-z][a-z0-9_]*$"
LowerName = Annotated[str, BeforeValidator(_lower_name), Field(pattern=LOWER_NAME_PATTERN)]
#: words a person says for an intent, normalised (lower case, single spaces)
Phrase = Annotated[str, BeforeValidator(_phrase), Field(max_length=MAX_PHRASE_CHARS)]
#: intent name -> its phrases; a phrase says one intent only
IntentPhrases = Annotated[dict[LowerName, Annotated[list[Phrase], Field(min_length=1, max_length=MAX_PHRASES)]],
                          Field(max_length=MAX_INTENTS), AfterValidator(_one_intent_per_phrase)]
