"""What the intent model learns from: every intent's phrases spoken by many voices, near-misses, real clips.

Positives are the phrases of every intent, synthesised (synthetic.py)
in each espeak-ng English voice with seeded variants, rates, pitches and
rooms, and the real recordings of "yes" and "no".  Negatives ("other")
are the real recordings' other words and silences, and, synthesised the
same way, the near-misses of ``near_misses.yaml`` (words that begin like
an answer, non-answers, the scene's names) and the robot's own prompts,
whole and word by word.  A phrase some intent owns is never a negative.
Half of the synthesised takes also get a noisy copy (white or babble at
5-20 dB SNR), as the real clips do.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np
import yaml

from dialogue.answers import normal_phrase
from . import noise, synthetic
from .asr_eval import expected_word, speaker_of
from .intent_model import class_name, intent_of
from .softmax import OTHER

NEAR_MISSES_FILE = Path(__file__).with_name("near_misses.yaml")
REAL, SYNTHETIC = "real", "synthetic"
#: takes per espeak-ng voice of each phrase (the first is the voice as it is), and in the quick mode
TAKES_PER_VOICE, QUICK_TAKES_PER_VOICE = 3, 1
QUICK_VOICES = 1
SYNTHETIC_NOISE = (("white", 5.0, 20.0), ("babble", 5.0, 20.0))
NOISY_WEIGHT = 0.5
#: the share of synthesised takes that also get a noisy copy
NOISY_SHARE = 0.35
RENDER_BATCH = 500


@dataclass
class Sample:
    label: str                         # the class: "intent:phrase" or "other:phrase" (intent_model.py)
    group: str                         # the speaker (real) or the base voice (synthetic): a fold never splits one
    source: str                        # real or synthetic
    text: str                          # the phrase, or the real clip's folder
    pcm: np.ndarray
    noise: str | None = None
    weight: float = 1.0
    voice: str = ""

    @property
    def intent(self) -> str:
        return intent_of(self.label)


def near_misses(path: str | Path = NEAR_MISSES_FILE) -> list[str]:
    data = yaml.safe_load(Path(path).read_text()) or {}
    return [normal_phrase(p) for group in data.values() for p in group]


def prompt_phrases(prompts: Iterable[str]) -> list[str]:
    """The robot's prompts as the intent model hears them: each sentence whole, and each of its words."""
    out = []
    for prompt in prompts:
        for sentence in re.split(r"[.?!]+", prompt):
            words = re.findall(r"[a-z']+", sentence.lower())
            if words:
                out.append(" ".join(words))
                out.extend(words)
    return out


def learning_phrases(intents: Mapping[str, Iterable[str]], prompts: Iterable[str] = ()) -> tuple[dict, list[str]]:
    """(intent -> its phrases, the phrases that are "other"), each list in order, without repeats."""
    positives = {intent: list(dict.fromkeys(normal_phrase(p) for p in phrases)) for intent, phrases in intents.items()}
    owned = {p for phrases in positives.values() for p in phrases}
    negatives = [p for p in dict.fromkeys(near_misses() + prompt_phrases(prompts)) if p not in owned]
    return positives, negatives


def synthetic_samples(positives: Mapping[str, list[str]], negatives: list[str], babble_sources: list[np.ndarray],
                      quick: bool = False, voices: tuple[str, ...] | None = None,
                      progress: Callable[[int, int], None] | None = None) -> list[Sample]:
    """Every phrase in every voice (``quick``: one voice, one take each), with seeded noisy copies."""
    voices = voices or synthetic.espeak_voices()[: QUICK_VOICES if quick else None]
    per_voice = QUICK_TAKES_PER_VOICE if quick else TAKES_PER_VOICE
    labelled = [(intent, p) for intent, phrases in positives.items() for p in phrases] + [(OTHER, p) for p in negatives]
    takes = [(class_name(intent, phrase), take) for intent, phrase in labelled
             for take in synthetic.takes_of(phrase, voices, per_voice)]
    audio = render_all([take for _, take in takes], progress)
    samples = []
    for (label, take), pcm in zip(takes, audio):
        group = take.base_voice
        samples.append(Sample(label, group, SYNTHETIC, take.text, pcm, voice=take.voice))
        rng = np.random.default_rng(take.seed("noise"))
        if babble_sources and rng.random() < NOISY_SHARE:
            kind, low, high = SYNTHETIC_NOISE[int(rng.integers(len(SYNTHETIC_NOISE)))]
            sound = noise.white(len(pcm), rng) if kind == "white" else noise.babble(babble_sources, len(pcm), rng)
            samples.append(Sample(label, group, SYNTHETIC, take.text, noise.mix(pcm, sound, float(rng.uniform(low, high))),
                                  kind, NOISY_WEIGHT, take.voice))
    return samples


def render_all(takes: list[synthetic.Take], progress: Callable[[int, int], None] | None = None) -> list[np.ndarray]:
    """Each take spoken in its room, in order, in batches of ``RENDER_BATCH`` (progress after each)."""
    out: list[np.ndarray] = []
    for start in range(0, len(takes), RENDER_BATCH):
        out.extend(synthetic.spoken_all(takes[start:start + RENDER_BATCH]))
        if progress:
            progress(len(out), len(takes))
    return out


#: real clips per folder in the quick mode (sorted by name, so always the same ones)
QUICK_CLIPS_PER_FOLDER = 6


def real_rows(root: str | Path, quick: bool = False) -> list[dict]:
    """Every real clip of ``root`` (all speakers) and its noisy copies, as calibration's rows (``quick``: a few clips
    of each folder, no copies)."""
    from .asr_calibration import conditioned_clips, noisy_copies
    from .asr_eval import ALL

    clips = conditioned_clips(root, ALL)
    if quick:
        per_folder: dict[str, int] = {}
        clips = [c for c in clips if per_folder.setdefault(c[0], 0) < QUICK_CLIPS_PER_FOLDER
                 and not per_folder.update({c[0]: per_folder[c[0]] + 1})]
    copies = [[] for _ in clips] if quick else noisy_copies(clips)
    return [{"folder": folder, "path": path, "speaker": speaker_of(path), "noise": kind, "pcm": audio}
            for (folder, path, pcm), extra in zip(clips, copies) for kind, audio in [(None, pcm)] + extra]


def real_samples(rows: list[dict]) -> list[Sample]:
    """Calibration's rows of real clips (and their noisy copies) as samples: "yes:yes", "no:no", or other with the
    clip's own word ("other:down") or "other:silence"."""
    from .asr_calibration import row_weights

    return [Sample(real_class(r), r["speaker"], REAL, r["folder"], r["pcm"], r.get("noise"), float(w))
            for r, w in zip(rows, row_weights(rows))]


def real_class(row: dict) -> str:
    from .asr_calibration import spoken_word

    word = expected_word(row["folder"])
    if word:
        return class_name(word, word)
    return class_name(OTHER, spoken_word(row["folder"], Path(row["path"])) or row["folder"])


def babble_sources(rows: list[dict]) -> list[np.ndarray]:
    """Real speech that is no answer, to make babble of."""
    return [r["pcm"] for r in rows if r.get("noise") is None and r["folder"] != "silence" and not expected_word(r["folder"])]


def speakers(samples: list[Sample]) -> list[str]:
    return sorted({s.group for s in samples})


__all__ = ["Sample", "learning_phrases", "synthetic_samples", "real_samples", "near_misses", "prompt_phrases",
           "speaker_of", "babble_sources"]
