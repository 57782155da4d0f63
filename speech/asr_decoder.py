"""The PocketSphinx side of the recogniser: searches, scores, features.

Runs inside the decode worker process (see asr_worker.py); it never sees
a microphone or a dialogue, only 16 kHz int16 bytes in and a dict out.
"""

from __future__ import annotations

import itertools
import math
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from dialogue.answers import NO, YES
from .asr_params import Calibration

ANSWER_FORMS = {"yes": YES, "yeah": YES, "no": NO, "nope": NO}
PLAIN = "plain"
REJECTING = "rejecting"
ALL, ANSWER_PART, COMPETITOR_PART = "all", "answer", "competitor"
NBEST_DEPTH = 20                       # competitor hypotheses looked at (costs ~0.1 ms)


def competitor_features(word: str, competitor_hyp: str | None, posterior: float) -> dict:
    """How sure the competitor lattice is of ``word`` when other words may win instead."""
    posterior = min(max(posterior, 1e-4), 1 - 1e-4)
    logit = math.log(posterior / (1 - posterior))
    same = ANSWER_FORMS.get(competitor_hyp or "") == word
    return {"competitor_logit": logit if same else -logit, "competitor_won": 0.0 if same else 1.0}


def nbest_features(word: str, nbest: list, frames: int, depth_penalty: float = 100.0) -> dict:
    """How far ``word`` is from the best other hypothesis in the competitor's N-best list.

    The lattice posterior only speaks of the winner: when an odd dictionary
    word ("knop", "mau") beats a real "no" by a hair, the answer is still
    second and the margin says so, where a "go" leaves "no" far behind or
    out of the list.  A class missing from the list counts as
    ``depth_penalty`` below its last entry.  Per frame, clipped to +-5.
    """
    scores = [score for _, score in nbest]
    floor = min(scores, default=0.0) - depth_penalty
    same = [score for hyp, score in nbest if ANSWER_FORMS.get(hyp) == word]
    other = [score for hyp, score in nbest if ANSWER_FORMS.get(hyp) != word]
    margin = ((same[0] if same else floor) - (other[0] if other else floor)) / max(frames, 1)
    return {"nbest_margin": float(min(5.0, max(-5.0, margin))), "nbest_has": 1.0 if same else 0.0}


def trim_to_speech(pcm: np.ndarray, relative_db: float, margin_s: float) -> np.ndarray:
    """Keep the loud part and a margin around it.

    Less audio is faster, and on the calibration speakers it was also more
    accurate: out-of-fold accuracy at 2 % false accepts 0.88 with a 0.2 s
    margin against 0.83 untrimmed and 0.81 with 0.4 s (the live cepstral
    mean then sees mostly speech, and garbage has less room).
    """
    n = len(pcm) // 160
    if n == 0:
        return pcm
    power = np.mean(pcm[: n * 160].astype(np.float64).reshape(n, 160) ** 2, axis=1)
    level = 10 * np.log10(power + 1.0)
    loud = np.flatnonzero(level >= level.max() - relative_db)
    margin = int(margin_s * 100)
    start, stop = max(0, loud[0] - margin), min(n, loud[-1] + 1 + margin)
    return pcm[start * 160: stop * 160]


def _new_decoder(bestpath: bool, options: dict):
    import pocketsphinx

    model = pocketsphinx.get_model_path()
    return pocketsphinx.Decoder(hmm=f"{model}/en-us/en-us", dict=f"{model}/en-us/cmudict-en-us.dict",
                                lm=None, logfn="/dev/null", bestpath=bestpath, **options)


@contextmanager
def decoder_options(calibration: Calibration):
    """The calibration's decoder options, its MLLR transform given as the file PocketSphinx reads once."""
    options = dict(calibration.decoder_options)
    if calibration.mllr_matrix is None:
        yield options
        return
    with tempfile.TemporaryDirectory(prefix="hrc-mllr-") as folder:
        path = Path(folder) / "mllr"
        path.write_text(calibration.mllr_matrix)
        yield {**options, "mllr": str(path)}


class DecoderCore:
    """The PocketSphinx decoders and their searches; lives in the worker process.

    Two decoders, because the two jobs want opposite settings:
    ``decoder`` (bestpath off, so it cannot hang in a lattice search) finds
    the best answer word and aligns its phones; ``competitor`` (bestpath on,
    no loops in its grammar) lets the answer words compete with common
    English words and gives the answer's lattice posterior and N-best list.  Scores are only
    compared within one search: PocketSphinx normalises them per frame by
    the best active senone, so two searches' scores are not on one scale.

    ``parts`` says which job this core does: both (``all``, in-process
    calibration), or one of them, so that two worker processes can run the
    answer and competitor searches of one clip on two cores at once.
    """

    def __init__(self, calibration: Calibration, parts: str = ALL) -> None:
        self.calibration = calibration
        self.parts = parts
        with decoder_options(calibration) as options:
            self._build(options)

    def _build(self, options: dict) -> None:
        calibration, parts = self.calibration, self.parts
        if parts in (ALL, ANSWER_PART):
            self.decoder = _new_decoder(False, options)
            self.logmath = self.decoder.get_logmath()
            self._add_search(self.decoder, PLAIN, [(0, 1, 0.5, "yes"), (0, 1, 0.5, "no")])
            self._add_search(self.decoder, "answers", self._answer_transitions(1.0))
        if parts in (ALL, COMPETITOR_PART):
            self.competitor = _new_decoder(True, options)
            self.logmath = self.competitor.get_logmath()
            self.garbage_words = [w for w in calibration.garbage_words
                                  if w not in ANSWER_FORMS and self.competitor.lookup_word(w)]
            self._add_search(self.competitor, "garbage", self._garbage_transitions(calibration))
            self.competitor.activate_search("garbage")

    @staticmethod
    def _add_search(decoder, name: str, transitions: list) -> None:
        decoder.add_fsg(name, decoder.create_fsg(name, 0, 1, transitions))

    @staticmethod
    def _answer_transitions(mass: float) -> list:
        share = {"yes": 0.3, "yeah": 0.2, "no": 0.3, "nope": 0.2}
        return [(0, 1, mass * p, word) for word, p in share.items()]

    def _garbage_transitions(self, cal: Calibration) -> list:
        """The answer forms beside common words, each word with a small prior."""
        words = self.garbage_words
        t = self._answer_transitions(1.0 - cal.garbage_word_prob * len(words))
        return t + [(0, 1, cal.garbage_word_prob, w) for w in words]

    @staticmethod
    def _decode(d, pcm: bytes) -> None:
        """One whole utterance from a fresh feature state (no history leaks in)."""
        d.reinit_feat()
        d.start_utt()
        d.process_raw(pcm, full_utt=True)
        d.end_utt()

    def _run(self, search: str, pcm: bytes, decoder=None) -> tuple:
        d = decoder or self.decoder
        if decoder is None:
            d.activate_search(search)
        self._decode(d, pcm)
        hyp = d.hyp()
        if hyp is None:
            return None, None, d.n_frames(), []
        segs = [(s.word, s.start_frame, s.end_frame, self._log(s.ascore)) for s in d.seg()]
        return hyp.hypstr, self._log(hyp.score), d.n_frames(), segs

    def _log(self, value: float) -> float:
        return float(self.logmath.log(value)) if value > 0 else -1e9

    def analyse(self, pcm: bytes, grammar: str, part: str | None = None) -> dict:
        """Scores for one clip: the answer part, the competitor part, or both combined."""
        t0 = time.perf_counter()
        part = part or self.parts
        if grammar == PLAIN:
            hyp, _, n, _ = self._run(PLAIN, pcm)
            return {"hyp": hyp, "word": ANSWER_FORMS.get(hyp or ""), "frames": n,
                    "decode_ms": 1000 * (time.perf_counter() - t0)}
        cal = self.calibration
        pcm = trim_to_speech(np.frombuffer(pcm, dtype=np.int16), cal.trim_relative_db, cal.trim_margin_s).tobytes()
        result: dict = {}
        if part in (ALL, COMPETITOR_PART):
            result.update(self._competitor(pcm))
        if part in (ALL, ANSWER_PART):
            result.update(self._answer(pcm))
        if part == ALL and result["word"] is not None:
            result["features"].update(competitor_features(result["word"], result["garbage_hyp"], result["posterior"]))
            result["features"].update(nbest_features(result["word"], result["nbest"], result["competitor_frames"]))
        result["decode_ms"] = 1000 * (time.perf_counter() - t0)
        return result

    def _answer(self, pcm: bytes) -> dict:
        hyp, score, n, segs = self._run("answers", pcm)
        result = {"hyp": hyp, "word": ANSWER_FORMS.get(hyp or ""), "frames": n}
        if result["word"] is not None:
            result["features"] = self._word_features(segs, score, n)
            result["features"].update(self._phone_features(pcm))
        return result

    def _competitor(self, pcm: bytes) -> dict:
        hyp, _, n, _ = self._run("garbage", pcm, decoder=self.competitor)
        nbest = []
        if hyp is not None:
            top = itertools.islice(self.competitor.nbest(), NBEST_DEPTH)
            nbest = [(h.hypstr, self._log(h.score)) for h in top if h is not None]
        return {"garbage_hyp": hyp, "posterior": self.competitor.hyp().prob if hyp else 0.5,
                "nbest": nbest, "competitor_frames": n}

    @staticmethod
    def _word_features(segs: list, score: float, n: int) -> dict:
        word = next(s for s in segs if s[0] in ANSWER_FORMS)
        frames = word[2] - word[1] + 1
        return {"word_ascore": word[3] / frames, "word_frames": frames / 100.0, "utt_score": score / max(n, 1)}

    def _phone_features(self, pcm: bytes) -> dict:
        """A second, phone-level alignment of the answer: a forced fit shows as
        a phone squeezed to its minimum length or scoring far below the rest
        ("go" aligned as "no" gives N three frames)."""
        d = self.decoder
        try:
            d.set_alignment()
            self._decode(d, pcm)               # hyp() in alignment mode crashes: not asked
            phones = [ph for word in d.get_alignment() if word.name in ANSWER_FORMS for ph in word]
        except RuntimeError:                   # the alignment pass can fail to end
            phones = []
        if not phones:
            return {"first_phone_frames": 0.0, "first_phone_score": -100.0, "worst_phone_score": -100.0,
                    "shortest_phone_frames": 0.0, "aligned": 0.0}
        per_frame = [ph.score / max(ph.duration, 1) for ph in phones]
        return {"first_phone_frames": phones[0].duration / 100.0, "first_phone_score": per_frame[0],
                "worst_phone_score": min(per_frame), "shortest_phone_frames": min(ph.duration for ph in phones) / 100.0,
                "aligned": 1.0}
