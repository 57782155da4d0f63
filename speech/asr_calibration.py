"""Learn the recogniser's decision numbers from real recordings.

For each answer word the decoder proposes, a logistic model over
PocketSphinx's own scores says how likely it is that the clip really is
that word; the threshold is chosen on out-of-fold predictions (folds by
speaker) so that false accepts stay under a target, not on the fit's own
optimism.  Only the calibration part of the speakers is used; the report
part stays unseen for ``hrc asr eval --part report`` and the benchmark.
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
from .asr import Calibration, REJECTING, loudest_frame_dbfs
from .asr_params import FEATURE_NAMES
from .asr_adapt import Adapter
from .asr_decoder import DecoderCore, trim_to_speech
from .asr_eval import CALIBRATION, expected_word, labelled_clips, speaker_of
from .audio_source import read_wav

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
                  adapt: bool = True) -> tuple[list[dict], Calibration, dict]:
    """Decode every calibration clip once; one row of scores per clip.

    With ``adapt``, the acoustic model is first fitted to the recordings
    (an MLLR transform, asr_adapt.py), and each clip is decoded by a model
    adapted on the other folds' speakers only: the logistic models then
    learn from scores like those of people the transform never heard,
    which is what the robot will meet.  Returns the rows, the calibration
    with the transform learned on all clips, and what adaptation did.
    """
    clips = [(folder, path, read_wav(path)) for folder, paths in labelled_clips(root, CALIBRATION).items()
             for path in paths]
    rows: list[dict] = []
    if not adapt:
        _decode(DecoderCore(base), clips, range(len(clips)), rows, progress)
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
            _decode(core, clips, held, rows, progress)
        adapted = replace(base, mllr_matrix=adapter.transform("all", ids))
    return rows, adapted, {"adapted": True, "adaptation_words": len(adapter.transcripts)}


def spoken_word(folder: str, path: Path) -> str | None:
    """What a clip says: its folder's answer word, or for a clip to reject the
    word a Speech Commands file name starts with ("down_0a2b_nohash_0.wav")."""
    if expected_word(folder):
        return folder
    word = path.name.split("_")[0].lower()
    return word if word.isalpha() and "_nohash_" in path.name else None


def _decode(core: DecoderCore, clips: list, indices, rows: list[dict], progress) -> None:
    """Append one row of scores per chosen clip, reporting progress over all clips."""
    for i in indices:
        folder, path, pcm = clips[i]
        row = {"folder": folder, "speaker": speaker_of(path), "level": loudest_frame_dbfs(pcm)}
        result = core.analyse(pcm.tobytes(), REJECTING)        # no gate yet: it is learned here too
        row["word"] = result["word"]
        row.update(result.get("features", {}))
        rows.append(row)
        if progress:
            progress(len(rows), len(clips))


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


def out_of_fold(rows: list[dict], l2: float) -> list[float | None]:
    """Each clip scored by models that never saw its speaker."""
    scores: list[float | None] = [None] * len(rows)
    for k in range(FOLDS):
        train = [r for r in rows if _fold(r["speaker"]) != k]
        models = _models(train, l2)
        for i, r in enumerate(rows):
            if _fold(r["speaker"]) == k and r["word"] is not None:
                scores[i] = _probability(models[r["word"]], r)
    return scores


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


def choose_threshold(rows: list[dict], scores: list, max_false_accept: float) -> float:
    """The threshold with the most accuracy less false accepts, among those under the cap.

    A missed answer and a false accept weigh alike, and where a run of
    thresholds scores the same the middle one is taken: out-of-fold rates
    move in steps of single clips, so the run's ends are where one more
    clip would flip, and its middle is furthest from both.
    """
    grid = np.round(np.arange(0.05, 0.96, 0.01), 2)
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
