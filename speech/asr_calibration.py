"""Learn the recognisers' decision numbers from real recordings.

For each answer word PocketSphinx proposes, a logistic model over its own
scores says how likely it is that the clip really is that word.  The
fused recogniser gets a yes / no / other model over the clip's mean speech
embedding and PocketSphinx's belief, learned from each clip and its noisy
copies.  Every threshold is chosen on out-of-fold predictions (folds by
speaker) so that false accepts stay under a target, not on the fit's own
optimism.  Only the calibration part of the speakers is used here; the
report part stays unseen for ``hrc asr eval --part report`` and the
benchmark.  The intent model, which learns from every speaker and from
synthesised speech, is intent_calibration.py's.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from dialogue.answers import NO, YES
from .asr import Calibration, REJECTING, condition, loudest_frame_dbfs, ps_fused_features
from . import noise
from .asr_adapt import Adapter
from .asr_decoder import DecoderCore, trim_to_speech
from .asr_eval import CALIBRATION, expected_word, labelled_clips, speaker_of
from .asr_params import FEATURE_NAMES, FUSED
from .audio_source import read_wav
from .embedding import INTENT_WINDOW_S, SpeechEmbedding
from .softmax import OTHER, SoftmaxModel

FEATURES = list(FEATURE_NAMES)
FOLDS = 5
GATE_MARGIN_DB = 12.0                 # below the quietest real answer heard in calibration

# Forms of yes/no a person may well say; they must never be garbage.
ANSWER_LIKE = {"yes", "yeah", "no", "nope", "yep", "yup", "yeh", "ya", "yah", "yea", "nah", "naw", "nay",
               "know", "knows", "noes", "noh", "knope", "gnaw"}


def confusable_words(dictionary: str | Path | None = None) -> list[str]:
    """Dictionary words one phone away from an answer form ("go", "guess", "nose").

    These compete with the answers exactly where PocketSphinx confuses
    them; one word per distinct pronunciation keeps the grammar small.
    """
    path = Path(dictionary or dictionary_path())
    pronunciations: dict[str, tuple] = {}
    for line in path.read_text().splitlines():
        word, *phones = line.split()
        if word.isalpha() and word.islower():
            pronunciations.setdefault(word, tuple(phones))
    answers = [pronunciations[w] for w in ("yes", "yeah", "no", "nope")]
    seen, words = set(answers), []
    for word, phones in sorted(pronunciations.items()):
        if word in ANSWER_LIKE or phones in seen or len(phones) < 2:
            continue
        if any(_edit_distance(a, phones) == 1 for a in answers):
            seen.add(phones)
            words.append(word)
    return words


def _edit_distance(a: tuple, b: tuple) -> int:
    row = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        diagonal, row[0] = row[0], i
        for j in range(1, len(b) + 1):
            diagonal, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1]))
    return row[-1]


def clip_features(root: str | Path, base: Calibration, progress: Callable[[int, int], None] | None = None,
                  adapt: bool = True, augment: bool = True, part: str = CALIBRATION) -> tuple[list[dict], Calibration, dict]:
    """Decode every calibration clip once; one row of scores per clip.

    With ``adapt``, the acoustic model is first fitted to the recordings
    (an MLLR transform, asr_adapt.py), and each clip is decoded by a model
    adapted on the other folds' speakers only: the logistic models then
    learn from scores like those of people the transform never heard,
    which is what the robot will meet.  With ``augment``, noisy copies of
    each clip (``noisy_copies``) are decoded too, by the same fold's
    model; their rows say which noise they carry and only the embedding and
    fused models learn from them.  Returns the rows, the calibration with
    the transform learned on all clips, and what adaptation did.
    """
    clips = conditioned_clips(root, part)
    copies = noisy_copies(clips) if augment else [[] for _ in clips]
    rows: list[dict] = []
    total = len(clips) + sum(len(c) for c in copies)
    if not adapt:
        _decode(DecoderCore(base), clips, copies, range(len(clips)), rows, progress, total)
        return rows, base, {"adapted": False}
    with tempfile.TemporaryDirectory(prefix="hrc-adapt-") as work:
        adapter = Adapter(Path(work), dictionary_path())
        ids = [f"clip{i:05d}" for i in range(len(clips))]
        for clip_id, (folder, path, pcm) in zip(ids, clips):
            word = spoken_word(folder, path)
            if word:
                adapter.add(clip_id, trim_to_speech(pcm, base.trim_relative_db, base.trim_margin_s), word)
        adapter.extract()
        folds = [_fold(speaker_of(path)) for _, path, _ in clips]
        for k in range(FOLDS):
            held = [i for i, fold in enumerate(folds) if fold == k]
            if not held:
                continue
            others = [clip_id for clip_id, fold in zip(ids, folds) if fold != k]
            core = DecoderCore(replace(base, mllr_matrix=adapter.transform(f"fold{k}", others)))
            _decode(core, clips, copies, held, rows, progress, total)
        adapted = replace(base, mllr_matrix=adapter.transform("all", ids))
    return rows, adapted, {"adapted": True, "adaptation_words": len(adapter.transcripts)}


def conditioned_clips(root: str | Path, part: str) -> list[tuple[str, Path, np.ndarray]]:
    """(folder, path, samples) of one part's clips, conditioned as the recogniser conditions what it hears."""
    return [(folder, path, condition(read_wav(path))) for folder, paths in labelled_clips(root, part).items()
            for path in paths]


#: the noisy copies each calibration clip adds: (noise, lowest and highest SNR in dB)
AUGMENTATION = (("white", 5.0, 20.0), ("babble", 5.0, 20.0))
#: and each silence clip, a crowd talking over its background, as loud as an answer or louder (SNR against one)
CROWD_COPIES, CROWD_SNR_DB = 2, (-5.0, 10.0)
AUGMENT_SEED = 7


def noisy_copies(clips: list[tuple[str, Path, np.ndarray]]) -> list[list[tuple[str, np.ndarray]]]:
    """For each clip, one copy per AUGMENTATION at a random SNR, seeded: the same clips give the same copies.

    Babble is made of other speakers' words that are not answers (the
    clips to reject), so it never carries a "yes" or a "no" of its own;
    silence clips get noise at the level of a typical answer, and also
    ``CROWD_COPIES`` copies with only a crowd in them: without those, a
    model that learned answers in babble took some crowds alone for "no".
    """
    rng = np.random.default_rng(AUGMENT_SEED)
    talk = [(speaker_of(path), pcm) for folder, path, pcm in clips if folder != "silence" and not expected_word(folder)]
    answer_power = float(np.median([noise.power(pcm) for folder, _, pcm in clips if expected_word(folder)]))
    copies = []
    for folder, path, pcm in clips:
        speaker = speaker_of(path)
        others = [p for s, p in talk if s != speaker]
        reference = answer_power if folder == "silence" else None
        row = []
        for kind, low, high in AUGMENTATION:
            sound = noise.white(len(pcm), rng) if kind == "white" else noise.babble(others, len(pcm), rng)
            row.append((kind, noise.mix(pcm, sound, float(rng.uniform(low, high)), reference)))
        if folder == "silence":
            row += [("crowd", noise.mix(pcm, noise.babble(others, len(pcm), rng), float(rng.uniform(*CROWD_SNR_DB)),
                                        answer_power)) for _ in range(CROWD_COPIES)]
        copies.append(row)
    return copies


def spoken_word(folder: str, path: Path) -> str | None:
    """What a clip says: its folder's answer word, or for a clip to reject the
    word a Speech Commands file name starts with ("down_0a2b_nohash_0.wav")."""
    if expected_word(folder):
        return folder
    word = path.name.split("_")[0].lower()
    return word if word.isalpha() and "_nohash_" in path.name else None


def _decode(core: DecoderCore, clips: list, copies: list, indices, rows: list[dict], progress, total: int) -> None:
    """Append one row of scores per chosen clip and per noisy copy of it, reporting progress over all."""
    for i in indices:
        folder, path, pcm = clips[i]
        for noise_kind, audio in [(None, pcm)] + copies[i]:
            row = {"folder": folder, "path": path, "speaker": speaker_of(path), "level": loudest_frame_dbfs(audio),
                   "noise": noise_kind, "pcm": audio}
            result = core.analyse(audio.tobytes(), REJECTING)        # no gate yet: it is learned here too
            row["word"] = result["word"]
            row.update(result.get("features", {}))
            rows.append(row)
            if progress:
                progress(len(rows), total)


def dictionary_path() -> Path:
    """The pronouncing dictionary that ships with PocketSphinx."""
    import pocketsphinx

    return Path(pocketsphinx.get_model_path()) / "en-us" / "cmudict-en-us.dict"


def fit_logistic(x: np.ndarray, y: np.ndarray, l2: float = 1.0) -> tuple[np.ndarray, float]:
    """Newton's method on standardised features; weights returned in raw units."""
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = np.c_[(x - mean) / scale, np.ones(len(x))]
    w = np.zeros(z.shape[1])
    penalty = l2 * np.diag(np.r_[np.ones(z.shape[1] - 1), 0.0])
    for _ in range(100):
        p = 1 / (1 + np.exp(-np.clip(z @ w, -50, 50)))
        gradient = z.T @ (p - y) + penalty @ w
        hessian = (z * (p * (1 - p))[:, None]).T @ z + penalty + 1e-9 * np.eye(len(w))
        step = np.linalg.solve(hessian, gradient)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    weights = w[:-1] / scale
    return weights, float(w[-1] - np.sum(w[:-1] * mean / scale))


def _fold(speaker: str) -> int:
    return hashlib.sha256(("fold:" + speaker).encode()).digest()[0] % FOLDS


def _models(rows: list[dict], l2: float) -> dict:
    models = {}
    for word in (YES, NO):
        chosen = [r for r in rows if r["word"] == word]
        x = np.array([[r[f] for f in FEATURES] for r in chosen])
        y = np.array([1.0 if r["folder"] == word else 0.0 for r in chosen])
        models[word] = fit_logistic(x, y, l2)
    return models


def _probability(model: tuple, row: dict) -> float:
    weights, bias = model
    z = bias + float(np.dot(weights, [row[f] for f in FEATURES]))
    return 1 / (1 + math.exp(-max(-50.0, min(50.0, z))))


def out_of_fold(rows: list[dict], l2: float, apply_to: list[dict] | None = None) -> list[float | None]:
    """Each clip scored by models that never saw its speaker.

    The models learn from ``rows``; they score ``apply_to`` (default the same rows).
    """
    targets = rows if apply_to is None else apply_to
    scores: list[float | None] = [None] * len(targets)
    for k in range(FOLDS):
        train = [r for r in rows if _fold(r["speaker"]) != k]
        models = _models(train, l2)
        for i, r in enumerate(targets):
            if _fold(r["speaker"]) == k and r["word"] is not None:
                scores[i] = _probability(models[r["word"]], r)
    return scores


def clean(rows: list[dict]) -> list[dict]:
    """The rows of the recordings as they are, not of their noisy copies."""
    return [r for r in rows if r.get("noise") is None]


def rates(rows: list[dict], scores: list, threshold: float) -> tuple[float, float]:
    """(accuracy on answer clips, false accepts on the others) at a threshold."""
    right = n_answers = accepted = n_rejects = 0
    for r, s in zip(rows, scores):
        hit = s is not None and s >= threshold
        if expected_word(r["folder"]):
            n_answers += 1
            right += hit and r["word"] == r["folder"]
        else:
            n_rejects += 1
            accepted += hit
    return right / max(n_answers, 1), accepted / max(n_rejects, 1)


ANSWER_GRID = np.round(np.arange(0.34, 0.996, 0.005), 3)   # a three-way verdict is at least 1/3 sure


def choose_threshold(rows: list[dict], scores: list, max_false_accept: float, grid: np.ndarray | None = None) -> float:
    """The threshold with the most accuracy less false accepts, among those under the cap.

    A missed answer and a false accept weigh alike, and where a run of
    thresholds scores the same the middle one is taken: out-of-fold rates
    move in steps of single clips, so the run's ends are where one more
    clip would flip, and its middle is furthest from both.
    """
    grid = np.round(np.arange(0.05, 0.96, 0.01), 2) if grid is None else grid
    gains = []
    for threshold in grid:
        accuracy, false_accept = rates(rows, scores, threshold)
        gains.append(accuracy - false_accept if false_accept <= max_false_accept else -np.inf)
    best = int(np.argmax(gains))
    if gains[best] == -np.inf:
        return float(grid[-1])
    end = best
    while end + 1 < len(grid) and abs(gains[end + 1] - gains[best]) < 1e-12:
        end += 1
    return float(grid[(best + end) // 2])


# Out-of-fold false accepts ran 2-3 points under those of unseen speakers,
# so the default cap sits that far under the 0.05 goal.
DEFAULT_MAX_FALSE_ACCEPT = 0.03


def calibrate(rows: list[dict], base: Calibration, max_false_accept: float = DEFAULT_MAX_FALSE_ACCEPT, l2: float = 3.0,
              source: str = "") -> tuple[Calibration, dict]:
    """PocketSphinx's logistic models and threshold, from the clean rows (its recogniser never learned noise)."""
    rows = clean(rows)
    scores = out_of_fold(rows, l2)
    threshold = choose_threshold(rows, scores, max_false_accept)
    accuracy, false_accept = rates(rows, scores, threshold)
    models = _models(rows, l2)
    quietest = min(r["level"] for r in rows if expected_word(r["folder"]))
    calibration = replace(
        base, features=list(FEATURES), threshold=threshold, source=source,
        energy_gate_dbfs=round(float(quietest - GATE_MARGIN_DB), 1),
        models={w: {"weights": [round(float(v), 6) for v in m[0]], "bias": round(m[1], 6)} for w, m in models.items()})
    return calibration, {"out_of_fold_accuracy": round(accuracy, 4), "out_of_fold_false_accept": round(false_accept, 4),
                         "threshold": threshold, "clips": len(rows)}


# The embedding and fused recognisers' cap.  The goal is 0.01 on unseen speakers; out-of-fold
# rates move in steps of single clips and ran under the held-out ones, so the cap sits a quarter under it.
ANSWER_MAX_FALSE_ACCEPT = 0.0075
ANSWER_L2 = 10.0
ANSWER_CLASSES = [YES, NO, OTHER]
#: how much a noisy copy, and a crowd alone, counts beside a recording as it is: they teach the
#: model what noise does without outweighing the real speakers (at full weight, clean false accepts rose)
NOISY_WEIGHT, CROWD_WEIGHT = 0.5, 0.25


def row_weights(rows: list[dict]) -> np.ndarray:
    return np.array([1.0 if r.get("noise") is None else CROWD_WEIGHT if r["noise"] == "crowd" else NOISY_WEIGHT
                     for r in rows])


def embedding_vectors(rows: list[dict], embedding: SpeechEmbedding,
                      progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """Each row's embedding, of the audio PocketSphinx decoded for it (conditioned as the recogniser conditions)."""
    vectors = []
    for i, row in enumerate(rows):
        vectors.append(embedding.vector(row["pcm"]))
        if progress:
            progress(i + 1, len(rows))
    return np.array(vectors)


def fused_inputs(rows: list[dict], vectors: np.ndarray, ps_scores: list) -> np.ndarray:
    """The embedding beside PocketSphinx's belief in each answer (out of fold, as for an unseen speaker)."""
    ps = [ps_fused_features(r["word"], s or 0.0) for r, s in zip(rows, ps_scores)]
    return np.c_[vectors, np.array(ps)]


def answer_label(row: dict) -> str:
    return expected_word(row["folder"]) or OTHER


def answer_out_of_fold(rows: list[dict], x: np.ndarray, l2: float = ANSWER_L2) -> list[tuple[str, float]]:
    """Each row's (class, probability) by a yes / no / other model that never saw its speaker."""
    labels = [answer_label(r) for r in rows]
    weights = row_weights(rows)
    folds = np.array([_fold(r["speaker"]) for r in rows])
    verdicts: list[tuple[str, float]] = [(OTHER, 1.0)] * len(rows)
    for k in range(FOLDS):
        held = np.flatnonzero(folds == k)
        train = np.flatnonzero(folds != k)
        if len(held) == 0:
            continue
        model = SoftmaxModel.fit(x[train], [labels[i] for i in train], ANSWER_CLASSES, l2, weights[train])
        for i, p in zip(held, model.probabilities(x[held])):
            best = int(np.argmax(p))
            verdicts[i] = (ANSWER_CLASSES[best], float(p[best]))
    return verdicts


def as_scored(rows: list[dict], verdicts: list[tuple[str, float]]) -> tuple[list[dict], list[float | None]]:
    """Three-way verdicts in the shape ``rates`` and ``choose_threshold`` read: an answer word and its
    probability, or no word (and no score) where the verdict is "other"."""
    decoded = [{"folder": r["folder"], "word": None if c == OTHER else c} for r, (c, _) in zip(rows, verdicts)]
    return decoded, [None if c == OTHER else p for c, p in verdicts]


def answer_model(rows: list[dict], x: np.ndarray, max_false_accept: float = ANSWER_MAX_FALSE_ACCEPT,
                 l2: float = ANSWER_L2) -> tuple[dict, dict]:
    """A yes / no / other model on all rows, and the threshold its out-of-fold verdicts on clean rows support.

    Noisy copies teach the model, but the threshold is held to the
    recordings as they are: the false-accept cap is about real speakers.
    """
    verdicts = answer_out_of_fold(rows, x, l2)
    kept = [(r, v) for r, v in zip(rows, verdicts) if r.get("noise") is None]
    as_decoded, scores = as_scored([r for r, _ in kept], [v for _, v in kept])
    threshold = choose_threshold(as_decoded, scores, max_false_accept, grid=ANSWER_GRID)
    accuracy, false_accept = rates(as_decoded, scores, threshold)
    model = SoftmaxModel.fit(x, [answer_label(r) for r in rows], ANSWER_CLASSES, l2, row_weights(rows))
    return ({"model": model.to_dict(), "threshold": threshold},
            {"out_of_fold_accuracy": round(accuracy, 4), "out_of_fold_false_accept": round(false_accept, 4),
             "threshold": threshold, "rows": len(rows)})


def calibrate_answer_models(rows: list[dict], calibration: Calibration, max_false_accept: float = ANSWER_MAX_FALSE_ACCEPT,
                            progress: Callable[[int, int], None] | None = None,
                            l2: float = 3.0) -> tuple[Calibration, dict]:
    """The fused recogniser's yes / no / other model, learned on the same rows as PocketSphinx's and their noisy copies.

    Its embedding half is the mean of the frames, prepared as the intent
    model prepares them.  ``l2`` is PocketSphinx's logistic penalty, for its
    out-of-fold scores.
    """
    preparation = replace(calibration.preparation(), window_s=INTENT_WINDOW_S)
    vectors = embedding_vectors(rows, SpeechEmbedding(preparation), progress)
    ps_scores = out_of_fold(clean(rows), l2, apply_to=rows)
    fused, fused_summary = answer_model(rows, fused_inputs(rows, vectors, ps_scores), max_false_accept)
    return (replace(calibration, embedding={"preparation": dict(preparation.__dict__)}, fused=fused),
            {FUSED: fused_summary})
