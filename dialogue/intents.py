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
from typing import Iterable, Mapping

MAX_PHRASE_WORDS = 8
VOICE = "en-us"
ESPEAK_TIMEOUT_S = 30.0
_JOINERS = " '-"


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
