"""Yes or no, or neither: PocketSphinx restricted to the answer words.

The paper's grammar is ``yes | no``; it has no way to say "that was not an
answer", so it hears nearly every other word and half the silences as yes
or no.  The rejecting recogniser keeps PocketSphinx as the decider and
adds, all calibrated on real recordings (the numbers live in
``asr_calibration.yaml``, written by ``hrc asr calibrate``, not in code):

* an energy gate: a clip whose loudest 30 ms frame is too quiet is
  ``no_speech`` without decoding;
* the acoustic model moved toward real recordings by an MLLR transform
  (asr_adapt.py), which the paper's plain baseline does without;
* the answer search (``yes | yeah | no | nope``) and a phone-level
  alignment of its result, whose scores show a forced fit;
* a competitor search where the answer forms compete with the dictionary
  words one phone away from them ("go", "guess", "nose"), whose lattice
  posterior and N-best margin say how sure PocketSphinx is of the answer;
* a small logistic model per answer word over those PocketSphinx scores;
  its output is the answer's confidence, and below the calibrated
  threshold the answer is ``not_understood``.

Every decode runs in a worker process behind a watchdog: the PocketSphinx
calls hold the GIL, so a decode that hangs (a looping grammar with
bestpath on can) would freeze every thread of the dialogue, the
microphone's callback included; a process can be killed.  A hung or
crashed decode answers ``not_understood`` and the worker is replaced.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from dialogue.answers import NO_SPEECH, NOT_UNDERSTOOD, Answer
from .asr_decoder import (ALL, ANSWER_FORMS, ANSWER_PART, COMPETITOR_PART, PLAIN, REJECTING, competitor_features,
                          nbest_features)
from .asr_params import CALIBRATION_FILE, Calibration
from .asr_worker import DecodeWorker

GRAMMARS = (REJECTING, PLAIN)
__all__ = ["YesNoRecognizer", "Calibration", "CALIBRATION_FILE", "ANSWER_FORMS", "GRAMMARS",
           "PLAIN", "REJECTING", "loudest_frame_dbfs"]


def loudest_frame_dbfs(pcm: np.ndarray) -> float:
    """Level of the loudest 30 ms frame: the energy gate's measure."""
    x = np.asarray(pcm, dtype=np.float64) / 32768.0
    n = len(x) // 480
    if n == 0:
        return -120.0
    power = np.mean(x[: n * 480].reshape(n, 480) ** 2, axis=1)
    return float(10 * np.log10(power.max() + 1e-12))


class YesNoRecognizer:
    """``decode(pcm)`` -> Answer yes / no / not_understood / no_speech.

    ``grammar='plain'`` is the paper's ``yes | no`` with no rejection at all
    (kept as the baseline the benchmarks compare against).

    The rejecting grammar uses two worker processes, one for the answer
    search and its alignment, one for the competitor search, so that on a
    machine with two cores the decision waits for the slower, not the sum.
    """

    def __init__(self, grammar: str = REJECTING, calibration: Calibration | None = None,
                 timeout_s: float = 2.0) -> None:
        if grammar not in GRAMMARS:
            raise ValueError(f"grammar {grammar!r}: expected one of {', '.join(GRAMMARS)}")
        self.grammar = grammar
        self.calibration = (calibration or Calibration.load()).check()
        rejecting = grammar == REJECTING
        if not rejecting:                      # the paper's baseline: its grammar on the model as shipped
            self.calibration = replace(self.calibration, mllr_matrix=None)
        self.worker = DecodeWorker(self.calibration, timeout_s, parts=ANSWER_PART if rejecting else ALL)
        self.helper = DecodeWorker(self.calibration, timeout_s, parts=COMPETITOR_PART) if rejecting else None
        self._workers = [w for w in (self.worker, self.helper) if w is not None]

    def warm_up(self) -> "YesNoRecognizer":
        """Start the decoder processes now rather than on the first answer."""
        for worker in self._workers:
            worker.launch()
        for worker in self._workers:
            worker.wait_ready()
        return self

    def close(self) -> None:
        for worker in self._workers:
            worker.stop()

    def __enter__(self) -> "YesNoRecognizer":
        return self.warm_up()

    def __exit__(self, *exc) -> None:
        self.close()

    def decode(self, pcm: np.ndarray) -> Answer:
        t0 = time.perf_counter()
        pcm = np.asarray(pcm, dtype=np.int16)
        audio_s = len(pcm) / 16000.0
        level = loudest_frame_dbfs(pcm)
        timings = {"level_dbfs": round(level, 1)}
        if self.grammar == REJECTING and level < self.calibration.energy_gate_dbfs:
            return self._answer(NO_SPEECH, 1.0, "", t0, audio_s, timings, gate="energy")
        if len(pcm) < 480:
            return self._answer(NO_SPEECH, 1.0, "", t0, audio_s, timings, gate="too_short")
        result = self._analyse(pcm.tobytes())
        if result is None:
            return self._answer(NOT_UNDERSTOOD, 0.0, "", t0, audio_s, timings, gate="watchdog")
        timings["decode_ms"] = round(result["decode_ms"], 2)
        if result["word"] is None:             # no match, or the grammar failed
            return self._answer(NOT_UNDERSTOOD, 0.5, result["hyp"] or "", t0, audio_s, timings, gate="no_match")
        if self.grammar == PLAIN:
            return self._answer(result["word"], 1.0, result["hyp"], t0, audio_s, timings)
        features = dict(result["features"], level=level)
        p = self.calibration.probability(result["word"], features)
        timings["features"] = {k: round(v, 3) for k, v in features.items()}
        if p < self.calibration.threshold:
            return self._answer(NOT_UNDERSTOOD, 1.0 - p, result["hyp"], t0, audio_s, timings, gate="confidence")
        return self._answer(result["word"], p, result["hyp"], t0, audio_s, timings)

    def _analyse(self, pcm: bytes) -> dict | None:
        """Both searches at once; None if either worker hung or died."""
        sent = [w.submit(("decode", pcm, self.grammar)) for w in self._workers]
        replies = [w.collect() if ok else None for w, ok in zip(self._workers, sent)]
        if any(r is None for r in replies):
            return None
        result = replies[0]
        if self.helper is not None and result["word"] is not None:
            competitor = replies[1]
            result["features"].update(competitor_features(result["word"], competitor["garbage_hyp"],
                                                          competitor["posterior"]))
            result["features"].update(nbest_features(result["word"], competitor["nbest"],
                                                     competitor["competitor_frames"]))
            result["garbage_hyp"] = competitor["garbage_hyp"]
            result["decode_ms"] = max(result["decode_ms"], competitor["decode_ms"])
        return result

    @staticmethod
    def _answer(word, confidence, heard, t0, audio_s, timings, gate=None) -> Answer:
        timings["recognise_ms"] = round(1000 * (time.perf_counter() - t0), 2)
        if gate:
            timings["rejected_by"] = gate
        return Answer(word=word, confidence=float(confidence), heard=heard or "", audio_s=audio_s, timings=timings)
