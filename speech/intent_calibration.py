"""Learn the intent model: embed every sample, fit the softmax, choose the threshold out of fold.

Folds group by speaker for real clips and by base voice for synthesised
ones (hash of the name, five folds), so the threshold is chosen on
predictions for people and voices the fold's model never heard.  Each
question's context gets its own: the one with the most right answers
less false accepts in that context, among those whose false accepts stay
under the cap (the 0.01 goal) on real speakers and on synthesised
near-misses alike.  The yes / no question's is also the default, for a
context calibration never saw.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np

from dialogue.answers import NO, REPEAT, WAIT, YES
from . import pooling
from .asr import condition
from .asr_params import Calibration
from .embedding import INTENT_WINDOW_S, SpeechEmbedding
from .intent_corpus import REAL, SYNTHETIC, Sample, babble_sources, learning_phrases, real_rows, real_samples, synthetic_samples
from .intent_model import WORDS, IntentModel, context_key, intent_of
from .softmax import OTHER, SoftmaxModel

FOLDS = 5
#: covariance shrinkage of the discriminant analysis (0: none, 1: a diagonal); chosen on held-out voices and speakers
SHRINKAGE = 0.1
#: out-of-fold false accepts allowed on real non-answers: the 0.01 goal for real speakers (a 0.0075 cap, on
#: synthesised near-misses too, was met only at the grid's top, 0.99, which rejected many single-word answers)
MAX_FALSE_ACCEPT = 0.01
#: and on synthesised non-answers and near-misses: the held-out voices' goal, 97 % rejected
SYNTHETIC_MAX_FALSE_ACCEPT = 0.03
THRESHOLDS = np.round(np.arange(0.30, 0.991, 0.01), 2)
YES_NO_INTENTS = (YES, NO, REPEAT, WAIT)


def fold_of(group: str) -> int:
    return hashlib.sha256(("fold:" + group).encode()).digest()[0] % FOLDS


def embed(samples: list[Sample], embedding: SpeechEmbedding, pools: tuple[str, ...] = pooling.POOLS,
          progress: Callable[[int, int], None] | None = None, cache: Path | None = None) -> np.ndarray:
    """Each sample's pooled embedding, of its audio conditioned as the recogniser conditions what it hears.

    With ``cache`` (a folder), each vector is kept there, in a subfolder
    named by the preparation and the pools, under a digest of the audio and
    its source (real clips are not conditioned again), and read back the
    next time: a second calibration of the same corpus skips the model.
    """
    folder = cache / recipe_key(embedding, pools) if cache else None
    if folder:
        folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for i, sample in enumerate(samples):
        path = folder / f"{sample_key(sample)}.npy" if folder else None
        if path is not None and path.exists():
            rows.append(np.load(path))
        else:
            pcm = sample.pcm if sample.source == REAL else condition(sample.pcm)
            rows.append(pooling.pooled(embedding.frames(embedding.preparation.prepare(pcm)), pools))
            if path is not None:
                np.save(path, rows[-1])
        if progress:
            progress(i + 1, len(samples))
    return np.array(rows)


def recipe_key(embedding: SpeechEmbedding, pools: tuple[str, ...]) -> str:
    """What a pooled vector depends on besides its audio: the preparation and the pools."""
    return hashlib.sha256(f"{sorted(embedding.preparation.__dict__.items())}|{list(pools)}".encode()).hexdigest()[:16]


def sample_key(sample: Sample) -> str:
    return hashlib.sha256(sample.pcm.tobytes() + sample.source.encode()).hexdigest()[:24]


def classes_of(samples: list[Sample]) -> list[str]:
    return sorted({s.label for s in samples})


def fit(samples: list[Sample], x: np.ndarray, classes: list[str], shrinkage: float = SHRINKAGE,
        pools: tuple[str, ...] = pooling.POOLS) -> IntentModel:
    """The phrase softmax over all samples and the word model of their real recordings, as one model (its threshold
    is calibration's to choose)."""
    phrases = SoftmaxModel.fit_lda(x, [s.label for s in samples], classes, shrinkage)
    return IntentModel(phrases, UNCHOSEN, tuple(pools), words=fit_words(samples, x, pools))


UNCHOSEN = 0.5
#: the word model's L2 penalty on standardised features, as the fused recogniser's yes / no / other model's
WORD_L2 = 10.0


def fit_words(samples: list[Sample], x: np.ndarray, pools: tuple[str, ...] = pooling.POOLS) -> SoftmaxModel | None:
    """Yes / no / other over the mean pool, from the real recordings only (each at its weight: a noisy copy counts
    half); None without real recordings of both words."""
    real = [i for i, s in enumerate(samples) if s.source == REAL]
    labels = [samples[i].intent if samples[i].intent in WORDS else OTHER for i in real]
    if not set(WORDS) <= set(labels):
        return None
    weights = np.array([samples[i].weight for i in real])
    return SoftmaxModel.fit(x[real][:, pooling.columns(tuple(pools), pooling.MEAN)], labels, [*WORDS, OTHER], WORD_L2,
                            weights)


def out_of_fold(samples: list[Sample], x: np.ndarray, classes: list[str], shrinkage: float = SHRINKAGE,
                pools: tuple[str, ...] = pooling.POOLS) -> np.ndarray:
    """Each sample's class probabilities by a model that never heard its speaker or voice."""
    folds = np.array([fold_of(s.group) for s in samples])
    p = np.zeros((len(samples), len(classes)))
    for k in range(FOLDS):
        held, train = np.flatnonzero(folds == k), np.flatnonzero(folds != k)
        if len(held) == 0:
            continue
        present = sorted({samples[i].label for i in train})
        model = fit([samples[i] for i in train], x[train], present, shrinkage, pools)
        p[np.ix_(held, [classes.index(k) for k in present])] = model.probabilities(x[held])
    return p


def verdicts(classes: list[str], p: np.ndarray, context: Iterable[str], threshold: float) -> list[str]:
    """The decision for each row of probabilities, as IntentModel.decide makes it (all rows at once)."""
    wanted = set(context)
    present = list(dict.fromkeys(intent_of(c) for c in classes if intent_of(c) in wanted))
    if not present or len(p) == 0:
        return [OTHER] * len(p)
    columns = [present.index(intent_of(c)) if intent_of(c) in wanted else len(present) for c in classes]
    narrowed = np.asarray(p, dtype=np.float64) @ np.eye(len(present) + 1)[columns]
    best = narrowed[:, :-1].argmax(axis=1)
    chosen = narrowed[np.arange(len(p)), best]
    heard = chosen >= np.maximum(threshold, narrowed[:, -1])
    return [present[b] if ok else OTHER for b, ok in zip(best, heard)]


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


def caps(max_false_accept: float = MAX_FALSE_ACCEPT) -> dict[str, float]:
    """Each source's false-accept cap: ``max_false_accept`` on real speakers, the voices' goal on synthesised speech."""
    return {REAL: max_false_accept, SYNTHETIC: SYNTHETIC_MAX_FALSE_ACCEPT}


def choose_threshold(samples: list[Sample], classes: list[str], p: np.ndarray,
                     max_false_accept: float | Mapping[str, float] | None = None,
                     context: Iterable[str] = YES_NO_INTENTS) -> tuple[float, dict]:
    """The threshold with the most accuracy less false accepts in ``context`` (summed over sources), under each
    source's cap (one number: the same for every source; default ``caps()``); the grid's top if none is under them."""
    limit = caps() if max_false_accept is None else max_false_accept
    cap = (lambda source: limit[source]) if isinstance(limit, Mapping) else (lambda source: limit)
    known = {intent_of(k) for k in classes}
    context = [i for i in context if i in known]
    clean = [i for i, s in enumerate(samples) if s.noise is None]
    kept = [samples[i] for i in clean]
    best, best_gain, best_rates = float(THRESHOLDS[-1]), -np.inf, {}
    for threshold in THRESHOLDS:
        figures = rates(kept, verdicts(classes, p[clean], context, float(threshold)), context)
        if any(f["false_accept"] > cap(source) for source, f in figures.items()):
            continue
        gain = sum(f["accuracy"] - f["false_accept"] for f in figures.values())
        if gain > best_gain + 1e-12:
            best, best_gain, best_rates = float(threshold), gain, figures
    if not best_rates:
        best_rates = rates(kept, verdicts(classes, p[clean], context, best), context)
    return best, best_rates


def learn(samples: list[Sample], x: np.ndarray, pools: tuple[str, ...] = pooling.POOLS,
          max_false_accept: float = MAX_FALSE_ACCEPT, shrinkage: float = SHRINKAGE,
          contexts: Iterable[Iterable[str]] = ()) -> tuple[IntentModel, dict]:
    """The intent model on all samples, with the threshold its out-of-fold verdicts support in the yes / no question
    and one for each of ``contexts`` (each question's intents) that differs from it; ``max_false_accept`` caps real
    speakers' false accepts (synthesised speech's: SYNTHETIC_MAX_FALSE_ACCEPT)."""
    classes = classes_of(samples)
    p = out_of_fold(samples, x, classes, shrinkage, pools)
    threshold, figures = choose_threshold(samples, classes, p, caps(max_false_accept))
    thresholds, by_context = {}, {}
    for intents in dict.fromkeys(context_key(c) for c in contexts):
        if intents == context_key(YES_NO_INTENTS) or not set(intents.split(",")) <= {intent_of(k) for k in classes}:
            continue
        chosen, found = choose_threshold(samples, classes, p, caps(max_false_accept), intents.split(","))
        thresholds[intents], by_context[intents] = chosen, {"threshold": chosen, "out_of_fold": _rounded(found)}
    model = replace(fit(samples, x, classes, shrinkage, pools), threshold=threshold, thresholds=thresholds)
    summary = {"intents": model.intents, "classes": len(classes), "samples": len(samples), "threshold": threshold,
               "out_of_fold": _rounded(figures), "contexts": by_context}
    return model, summary


def _rounded(figures: dict) -> dict:
    return {src: {k: round(v, 4) if isinstance(v, float) else v for k, v in f.items()} for src, f in figures.items()}


WINDOW_S = INTENT_WINDOW_S


def calibrate_intents(root, intents: Mapping[str, Iterable[str]], prompts: Iterable[str], calibration: Calibration,
                      contexts: Iterable[Iterable[str]] = (), quick: bool = False, max_false_accept: float = MAX_FALSE_ACCEPT,
                      progress: Callable[[str], Callable[[int, int], None]] | None = None,
                      cache: Path | None = None) -> tuple[Calibration, dict]:
    """The calibration with an intent model over ``intents`` learned from real clips of ``root`` and synthesised speech.

    ``progress(label)`` gives a callback for each long step.  ``quick``
    (for tests) learns from one voice, one take each, and a few clips.
    ``contexts``: each question's intents, to choose a threshold for.
    ``cache``: a folder to keep the pooled embeddings in (``embed``).
    """
    step = progress or (lambda label: None)
    rows = real_rows(root, quick)
    positives, negatives = learning_phrases(intents, prompts)
    samples = real_samples(rows) + synthetic_samples(positives, negatives, babble_sources(rows), quick,
                                                     progress=step("asr calibrate (synthesising)"))
    preparation = replace(calibration.preparation(), window_s=WINDOW_S)
    x = embed(samples, SpeechEmbedding(preparation), pooling.POOLS, step("asr calibrate (intent embeddings)"), cache)
    model, summary = learn(samples, x, pooling.POOLS, max_false_accept, contexts=contexts)
    summary["near_misses"] = len(negatives)
    return replace(calibration, intents=model.to_dict(), embedding={"preparation": dict(preparation.__dict__)}), summary
