"""Judge the recogniser on phrases spoken by text-to-speech: each with the intent it means, or "reject".

A phrase set names the context asked in (its intents), the voices, and
for each phrase what a person saying it means: an intent of the context,
or ``reject`` (an intent outside the context, a near-miss, no answer).
``hrc asr eval --phrases FILE`` reads one from YAML::

    context: [yes, no]                 # repeat and wait are added
    voices: [en-US, en-GB-scotland+f3, flite:slt]   # default: every espeak-ng and flite voice
    phrases:
      sure: yes
      not now: no
      yesterday: reject

and ``--sweep`` generates one: every phrase of the context's intents,
every other intent's phrases and the near-misses, in every voice.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

from dialogue.answers import NO, NOT_UNDERSTOOD, NO_SPEECH, YES, Context, context, normal_phrase
from kit.errors import InputError
from kit.yaml_lines import read_yaml
from . import synthetic
from .intent_corpus import near_misses

REJECT = "reject"
OPPOSITES = {YES: NO, NO: YES}


@dataclass(frozen=True)
class PhraseCase:
    take: synthetic.Take
    expected: str                     # an intent of the context, or REJECT


def default_voices() -> tuple[str, ...]:
    return synthetic.espeak_voices() + synthetic.flite_voices()


def sweep_cases(asked: Mapping[str, tuple[str, ...]], intents: Mapping[str, tuple[str, ...]],
                voices: tuple[str, ...] | None = None) -> list[PhraseCase]:
    """Every phrase of the asked intents (meaning its intent), every other phrase and near-miss (reject), each voice."""
    voices = voices or default_voices()
    meant = {p: intent for intent, phrases in asked.items() for p in phrases}
    others = [p for phrases in intents.values() for p in phrases if p not in meant]
    texts = list(meant) + list(dict.fromkeys(others + [p for p in near_misses() if p not in meant]))
    return [PhraseCase(synthetic.Take(text, voice), meant.get(text, REJECT)) for text in texts for voice in voices]


def read_phrase_set(path: str | Path, intents: Mapping[str, tuple[str, ...]]) -> tuple[Context, list[PhraseCase]]:
    """A phrase-set file's context and cases; a bad file is one line naming the field."""
    path = Path(path)
    data = read_yaml(path, "phrase set", InputError, yes_no_words=True)       # yes / no stay words, not booleans
    if not isinstance(data, dict) or not isinstance(data.get("phrases"), dict) or not data["phrases"]:
        raise InputError(f"{path}: needs 'phrases:' mapping each phrase to the intent it means or 'reject'")
    wanted = data.get("context") or [YES, NO]
    if not isinstance(wanted, list) or any(name not in intents for name in wanted):
        raise InputError(f"{path}: context {wanted!r}: give a list of known intents ({', '.join(sorted(intents))})")
    asked = context(path.stem, {name: intents[name] for name in wanted})
    voices = data.get("voices") or list(default_voices())
    if not isinstance(voices, list) or not all(isinstance(v, str) for v in voices):
        raise InputError(f"{path}: voices: give a list of voice names (espeak-ng --voices=en; flite:NAME)")
    cases = []
    for text, meaning in data["phrases"].items():
        if meaning != REJECT and meaning not in asked.intents:
            raise InputError(f"{path}: phrase {text!r} means {meaning!r}: give an intent of the context "
                             f"({', '.join(asked.intents)}) or '{REJECT}'")
        cases += [PhraseCase(synthetic.Take(normal_phrase(text), voice), meaning) for voice in voices]
    return asked, cases


def judge(recognizer, asked: Context, cases: list[PhraseCase],
          progress: Callable[[int, int], None] | None = None) -> dict:
    """Speak every case (each in its own seeded room), decode it in ``asked``, and count."""
    audio = synthetic.spoken_all([c.take for c in cases])
    heard = []
    for i, (case, pcm) in enumerate(zip(cases, audio)):
        heard.append(recognizer.decode(pcm, asked).intent)
        if progress:
            progress(i + 1, len(cases))
    return tally(cases, heard, asked.name)


def tally(cases: list[PhraseCase], heard: list[str], name: str = "") -> dict:
    """In-context phrases understood, out-of-context ones rejected, answers heard as their opposite."""
    inside = [(c, h) for c, h in zip(cases, heard) if c.expected != REJECT]
    outside = [(c, h) for c, h in zip(cases, heard) if c.expected == REJECT]
    rejected = {NOT_UNDERSTOOD, NO_SPEECH}
    wrong = Counter(f"{c.take.text!r} -> {h}" for c, h in inside if h != c.expected)
    accepted = Counter(f"{c.take.text!r} -> {h}" for c, h in outside if h not in rejected)
    return {"context": name, "voices": len({c.take.voice for c in cases}),
            "in_context": len(inside), "understood": sum(h == c.expected for c, h in inside),
            "out_of_context": len(outside), "rejected": sum(h in rejected for _, h in outside),
            "opposite": sum(OPPOSITES.get(c.expected) == h for c, h in inside),
            "missed": dict(wrong.most_common()), "accepted": dict(accepted.most_common())}


def format_phrase_report(report: dict) -> str:
    lines = [f"context {report['context']}, {report['voices']} voices: "
             f"{report['understood']}/{report['in_context']} in-context phrases understood "
             f"({report['understood'] / max(report['in_context'], 1):.1%}), "
             f"{report['rejected']}/{report['out_of_context']} others rejected "
             f"({report['rejected'] / max(report['out_of_context'], 1):.1%}), {report['opposite']} as the opposite answer"]
    for title, key in (("missed", "missed"), ("accepted though not in the context", "accepted")):
        if report[key]:
            lines.append(f"  {title}: " + ", ".join(f"{k} x{v}" for k, v in list(report[key].items())[:20]))
    return "\n".join(lines)
