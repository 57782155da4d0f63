"""Learn the intent model: embed every sample, fit the softmax, choose the threshold out of fold.

Folds group by speaker for real clips and by base voice for synthesised
ones (hash of the name, five folds), so the threshold is chosen on
predictions for people and voices the fold's model never heard.  It is
the one with the most right answers less false accepts in the yes / no
question, among those whose false accepts stay under the cap on real
speakers and on synthesised near-misses alike.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from typing import Callable, Iterable, Mapping

import numpy as np

from dialogue.answers import NO, REPEAT, WAIT, YES
from . import pooling
from .asr import condition
from .asr_params import Calibration
from .embedding import INTENT_WINDOW_S, SpeechEmbedding
from .intent_corpus import REAL, Sample, babble_sources, learning_phrases, real_rows, real_samples, synthetic_samples
from .intent_model import IntentModel, decide, intent_of
from .softmax import OTHER, SoftmaxModel

FOLDS = 5
#: covariance shrinkage of the discriminant analysis (0: none, 1: a diagonal); chosen on held-out voices and speakers
SHRINKAGE = 0.1
#: out-of-fold false accepts allowed, on real non-answers and on synthesised ones; a quarter under the 0.01 goal
MAX_FALSE_ACCEPT = 0.0075
THRESHOLDS = np.round(np.arange(0.30, 0.991, 0.01), 2)
YES_NO_INTENTS = (YES, NO, REPEAT, WAIT)


def fold_of(group: str) -> int:
    return hashlib.sha256(("fold:" + group).encode()).digest()[0] % FOLDS


def embed(samples: list[Sample], embedding: SpeechEmbedding, pools: tuple[str, ...] = pooling.POOLS,
          progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """Each sample's pooled embedding, of its audio conditioned as the recogniser conditions what it hears."""
    rows = []
    for i, sample in enumerate(samples):
        pcm = sample.pcm if sample.source == REAL else condition(sample.pcm)
        rows.append(pooling.pooled(embedding.frames(embedding.preparation.prepare(pcm)), pools))
        if progress:
            progress(i + 1, len(samples))
    return np.array(rows)


def classes_of(samples: list[Sample]) -> list[str]:
    return sorted({s.label for s in samples})


def fit(samples: list[Sample], x: np.ndarray, classes: list[str], shrinkage: float = SHRINKAGE) -> SoftmaxModel:
    return SoftmaxModel.fit_lda(x, [s.label for s in samples], classes, shrinkage)


def out_of_fold(samples: list[Sample], x: np.ndarray, classes: list[str], shrinkage: float = SHRINKAGE) -> np.ndarray:
    """Each sample's class probabilities by a model that never heard its speaker or voice."""
    folds = np.array([fold_of(s.group) for s in samples])
    p = np.zeros((len(samples), len(classes)))
    for k in range(FOLDS):
        held, train = np.flatnonzero(folds == k), np.flatnonzero(folds != k)
        if len(held) == 0:
            continue
        present = sorted({samples[i].label for i in train})
        model = fit([samples[i] for i in train], x[train], present, shrinkage)
        p[np.ix_(held, [classes.index(k) for k in present])] = model.probabilities(x[held])
    return p


def verdicts(classes: list[str], p: np.ndarray, context: Iterable[str], threshold: float) -> list[str]:
    """The decision for each row of probabilities, as IntentModel.decide makes it."""
    context = list(context)
    return [decide(classes, row, context, threshold)[0] for row in p]


def rates(samples: list[Sample], decided: list[str], context: Iterable[str]) -> dict:
    """Right answers among in-context samples, false accepts among the others, per source."""
    context = set(context)
    out = {}
    for source in sorted({s.source for s in samples}):
        pairs = [(s, d) for s, d in zip(samples, decided) if s.source == source]
        inside = [(s, d) for s, d in pairs if s.intent in context]
        outside = [(s, d) for s, d in pairs if s.intent not in context]
        out[source] = {"accuracy": sum(s.intent == d for s, d in inside) / max(len(inside), 1),
                       "false_accept": sum(d != OTHER for _, d in outside) / max(len(outside), 1),
                       "answers": len(inside), "rejects": len(outside)}
    return out


def choose_threshold(samples: list[Sample], classes: list[str], p: np.ndarray,
                     max_false_accept: float = MAX_FALSE_ACCEPT) -> tuple[float, dict]:
    """The threshold with the most accuracy less false accepts (summed over sources) under the cap on each source."""
    context = [i for i in YES_NO_INTENTS if i in {intent_of(k) for k in classes}]
    clean = [i for i, s in enumerate(samples) if s.noise is None]
    kept = [samples[i] for i in clean]
    best, best_gain, best_rates = float(THRESHOLDS[-1]), -np.inf, {}
    for threshold in THRESHOLDS:
        figures = rates(kept, verdicts(classes, p[clean], context, float(threshold)), context)
        if any(f["false_accept"] > max_false_accept for f in figures.values()):
            continue
        gain = sum(f["accuracy"] - f["false_accept"] for f in figures.values())
        if gain > best_gain + 1e-12:
            best, best_gain, best_rates = float(threshold), gain, figures
    if not best_rates:
        best_rates = rates(kept, verdicts(classes, p[clean], context, best), context)
    return best, best_rates


def learn(samples: list[Sample], x: np.ndarray, pools: tuple[str, ...] = pooling.POOLS,
          max_false_accept: float = MAX_FALSE_ACCEPT, shrinkage: float = SHRINKAGE) -> tuple[IntentModel, dict]:
    """The intent model on all samples, with the threshold its out-of-fold verdicts support."""
    classes = classes_of(samples)
    p = out_of_fold(samples, x, classes, shrinkage)
    threshold, figures = choose_threshold(samples, classes, p, max_false_accept)
    model = IntentModel(fit(samples, x, classes, shrinkage), threshold, tuple(pools))
    summary = {"intents": model.intents, "classes": len(classes), "samples": len(samples), "threshold": threshold,
               "out_of_fold": {src: {k: round(v, 4) if isinstance(v, float) else v for k, v in f.items()}
                               for src, f in figures.items()}}
    return model, summary


WINDOW_S = INTENT_WINDOW_S


def calibrate_intents(root, intents: Mapping[str, Iterable[str]], prompts: Iterable[str], calibration: Calibration,
                      quick: bool = False, max_false_accept: float = MAX_FALSE_ACCEPT,
                      progress: Callable[[str], Callable[[int, int], None]] | None = None) -> tuple[Calibration, dict]:
    """The calibration with an intent model over ``intents`` learned from real clips of ``root`` and synthesised speech.

    ``progress(label)`` gives a callback for each long step.  ``quick``
    (for tests) learns from one voice, one take each, and a few clips.
    """
    step = progress or (lambda label: None)
    rows = real_rows(root, quick)
    positives, negatives = learning_phrases(intents, prompts)
    samples = real_samples(rows) + synthetic_samples(positives, negatives, babble_sources(rows), quick,
                                                     progress=step("asr calibrate (synthesising)"))
    preparation = replace(calibration.preparation(), window_s=WINDOW_S)
    x = embed(samples, SpeechEmbedding(preparation), pooling.POOLS, step("asr calibrate (intent embeddings)"))
    model, summary = learn(samples, x, pooling.POOLS, max_false_accept)
    summary["near_misses"] = len(negatives)
    return replace(calibration, intents=model.to_dict(), embedding={"preparation": dict(preparation.__dict__)}), summary
