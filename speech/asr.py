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

Two more recognisers hear far better than PocketSphinx alone (figures in
the README), and the ``recogniser`` argument chooses among the three:

* ``embedding`` (the default): Google's speech-embedding model
  (embedding.py) turns the segment into a sequence of 96-number frames,
  summed up so that their order survives (pooling.py), and the intent
  model (intent_model.py) decides among every intent it learned and
  "other", narrowed to the question's context: speech that means an
  intent the question does not understand is ``not_understood``.
  PocketSphinx only endpoints.
* ``fused``: the same intent model, whose yes or no stands only if a
  yes / no / other model over the mean embedding and PocketSphinx's
  calibrated belief in each answer hears the same (the embedding is
  computed while the PocketSphinx workers decode).
* ``pocketsphinx``: the rejecting PocketSphinx recogniser described
  above; it knows only yes and no.

Whichever decides, the audio is conditioned first (DC offset removed, and
a deterministic +-1 LSB dither so that stretches of exact digital silence,
which raw TTS output is full of, look like the quiet room they stand for)
and the energy gate is the same.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from dialogue.answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES, YES_NO, Answer, Context
from .asr_decoder import (ALL, ANSWER_FORMS, ANSWER_PART, COMPETITOR_PART, PLAIN, REJECTING, competitor_features,
                          nbest_features)
from .asr_params import CALIBRATION_FILE, EMBEDDING, FUSED, Calibration
from .asr_worker import DecodeWorker
from .audio_source import DITHER_SEED, tpdf_dither
from .softmax import OTHER

GRAMMARS = (REJECTING, PLAIN)
POCKETSPHINX = "pocketsphinx"
RECOGNISERS = (FUSED, EMBEDDING, POCKETSPHINX)
DEFAULT_RECOGNISER = EMBEDDING
__all__ = ["YesNoRecognizer", "Calibration", "CALIBRATION_FILE", "ANSWER_FORMS", "GRAMMARS", "RECOGNISERS",
           "DEFAULT_RECOGNISER", "PLAIN", "REJECTING", "loudest_frame_dbfs", "condition"]
def condition(pcm: np.ndarray) -> np.ndarray:
    """DC offset removed and +-1 LSB of seeded triangular dither added: the same audio always gives the same samples."""
    x = np.asarray(pcm, dtype=np.float64)
    if len(x) == 0:
        return np.asarray(pcm, dtype=np.int16)
    dither = tpdf_dither(len(x), np.random.default_rng(DITHER_SEED))
    return np.clip(np.round(x - x.mean()) + dither, -32768, 32767).astype(np.int16)


def ps_fused_features(word: str | None, probability: float) -> list[float]:
    """PocketSphinx's part of the fused model's input: its belief in yes and in no."""
    return [probability if word == YES else 0.0, probability if word == NO else 0.0]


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
                 timeout_s: float = 2.0, recogniser: str | None = None) -> None:
        if grammar not in GRAMMARS:
            raise ValueError(f"grammar {grammar!r}: expected one of {', '.join(GRAMMARS)}")
        recogniser = recogniser or (POCKETSPHINX if grammar == PLAIN else DEFAULT_RECOGNISER)
        if recogniser not in RECOGNISERS:
            raise ValueError(f"recogniser {recogniser!r}: expected one of {', '.join(RECOGNISERS)}")
        if grammar == PLAIN and recogniser != POCKETSPHINX:
            raise ValueError(f"grammar plain is PocketSphinx's own: it cannot go with recogniser {recogniser}")
        self.grammar = grammar
        self.recogniser = recogniser
        self.calibration = (calibration or Calibration.load()).check()
        rejecting = grammar == REJECTING
        if not rejecting:                      # the paper's baseline: its grammar on the model as shipped
            self.calibration = replace(self.calibration, mllr_matrix=None)
        self.embedding = self.answer_model = self.intent_model = None
        if recogniser in (EMBEDDING, FUSED):
            from .embedding import SpeechEmbedding

            self.intent_model = self.calibration.intent_model()
            if recogniser == FUSED:
                self.answer_model, self.answer_threshold = self.calibration.answer_model(FUSED)
            self.embedding = SpeechEmbedding(self.calibration.preparation())
        self.worker = self.helper = None
        if recogniser != EMBEDDING:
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

    def intents(self) -> list[str]:
        """The intents this recogniser can hear (PocketSphinx: yes and no)."""
        return self.intent_model.intents if self.intent_model else [YES, NO]

    def require(self, context: Context | None) -> tuple[str, ...]:
        """The context's intents; an intent the model was never taught is one line naming it (InputError)."""
        intents = tuple((context or YES_NO).intents)
        if self.intent_model is not None:
            self.intent_model.require(intents)
        return intents

    def decode(self, pcm: np.ndarray, context: Context | None = None) -> Answer:
        """What ``pcm`` says among the intents of ``context`` (None: the yes / no question)."""
        t0 = time.perf_counter()
        intents = self.require(context)
        pcm = np.asarray(pcm, dtype=np.int16)
        if self.grammar == REJECTING:
            pcm = condition(pcm)
        audio_s = len(pcm) / 16000.0
        level = loudest_frame_dbfs(pcm)
        timings = {"level_dbfs": round(level, 1), "recogniser": self.recogniser,
                   "context": context.name if context else YES_NO.name}
        if self.grammar == REJECTING and level < self.calibration.energy_gate_dbfs:
            return self._answer(NO_SPEECH, 1.0, "", t0, audio_s, timings, gate="energy")
        if len(pcm) < 480:
            return self._answer(NO_SPEECH, 1.0, "", t0, audio_s, timings, gate="too_short")
        if self.recogniser == EMBEDDING:
            return self._decide_intent(self._frames(pcm), intents, "", t0, audio_s, timings)
        sent = self._submit(pcm.tobytes())
        frames = self._frames(pcm) if self.recogniser == FUSED else None   # while the workers decode
        result = self._collect(sent)
        if result is None:
            return self._answer(NOT_UNDERSTOOD, 0.0, "", t0, audio_s, timings, gate="watchdog")
        timings["decode_ms"] = round(result["decode_ms"], 2)
        if self.grammar == PLAIN:
            if result["word"] is None:
                return self._answer(NOT_UNDERSTOOD, 0.5, result["hyp"] or "", t0, audio_s, timings, gate="no_match")
            return self._answer(result["word"], 1.0, result["hyp"], t0, audio_s, timings)
        p = 0.0
        if result["word"] is not None:
            features = dict(result["features"], level=level)
            p = self.calibration.probability(result["word"], features)
            timings["features"] = {k: round(v, 3) for k, v in features.items()}
        if self.recogniser == FUSED:
            timings["pocketsphinx"] = {"word": result["word"], "confidence": round(p, 3)}
            return self._decide_fused(frames, ps_fused_features(result["word"], p), intents, result["hyp"] or "",
                                      t0, audio_s, timings)
        if result["word"] is None:             # no match, or the grammar failed
            return self._answer(NOT_UNDERSTOOD, 0.5, result["hyp"] or "", t0, audio_s, timings, gate="no_match")
        if p < self.calibration.threshold:
            return self._answer(NOT_UNDERSTOOD, 1.0 - p, result["hyp"], t0, audio_s, timings, gate="confidence")
        if result["word"] not in intents:
            return self._answer(NOT_UNDERSTOOD, p, result["hyp"], t0, audio_s, timings, gate="context")
        return self._answer(result["word"], p, result["hyp"], t0, audio_s, timings)

    def _frames(self, pcm: np.ndarray) -> np.ndarray:
        return self.embedding.frames(self.embedding.preparation.prepare(pcm))

    def _decide_intent(self, frames: np.ndarray, intents: tuple[str, ...], heard: str, t0: float, audio_s: float,
                       timings: dict) -> Answer:
        """The intent model's verdict in the context: an intent only if it beats other and is sure enough."""
        intent, p, phrase = self.intent_model.decide(self.intent_model.scores(frames), intents)
        timings["model"] = {"class": intent, "probability": round(p, 3), "phrase": phrase}
        if intent == OTHER:
            return self._answer(NOT_UNDERSTOOD, p, heard or phrase, t0, audio_s, timings, gate="other")
        return self._answer(intent, p, heard or phrase, t0, audio_s, timings)

    def _decide_fused(self, frames: np.ndarray, ps: list[float], intents: tuple[str, ...], heard: str, t0: float,
                      audio_s: float, timings: dict) -> Answer:
        """The intent model's verdict, a yes or a no only if the fused yes / no / other model hears the same."""
        intent, p, phrase = self.intent_model.decide(self.intent_model.scores(frames), intents)
        timings["intent_model"] = {"class": intent, "probability": round(p, 3), "phrase": phrase}
        if intent == OTHER:
            return self._answer(NOT_UNDERSTOOD, p, heard or phrase, t0, audio_s, timings, gate="other")
        if intent not in (YES, NO):
            return self._answer(intent, p, heard or phrase, t0, audio_s, timings)
        word, q = self.answer_model.decide(np.r_[frames.mean(axis=0), ps])
        timings["model"] = {"class": word, "probability": round(q, 3)}
        if word != intent or q < self.answer_threshold:
            return self._answer(NOT_UNDERSTOOD, 1.0 - q if word == intent else q, heard or phrase, t0, audio_s,
                                timings, gate="fused")
        return self._answer(intent, min(p, q), heard or phrase, t0, audio_s, timings)

    def _submit(self, pcm: bytes) -> list[bool]:
        """Both searches start at once, one per worker process."""
        return [w.submit(("decode", pcm, self.grammar)) for w in self._workers]

    def _collect(self, sent: list[bool]) -> dict | None:
        """The searches' combined result; None if either worker hung or died."""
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
        return Answer(intent=word, confidence=float(confidence), heard=heard or "", audio_s=audio_s, timings=timings)
