"""Yes or no, or neither: PocketSphinx restricted to the answer words.

The paper's grammar is ``yes | no``; it has no way to say "that was not an
answer", so it hears most other words and a quarter of silences as yes or
no.  The rejecting recogniser here keeps PocketSphinx as the decider and
adds three things, all calibrated on real recordings (the numbers live in
``asr_calibration.yaml``, not in code):

* an energy gate: a clip whose loudest 30 ms frame is too quiet is
  ``no_speech`` without decoding;
* a grammar where the answer words compete with garbage (common English
  words and a phone loop with a tiny entry probability), so a clearly
  different word loses to garbage;
* a confidence from PocketSphinx's own scores (per-frame acoustic score of
  the answer word against the best senone, the answer-vs-garbage score
  margin, durations), combined by a small logistic model whose output is
  the answer's confidence; below the threshold it is ``not_understood``.

Every decode runs in a worker process behind a watchdog: the PocketSphinx
calls hold the GIL, so a decode that hangs (a looping grammar with
bestpath on can) would freeze every thread of the dialogue; a process can
be killed.  A hung or crashed decode answers ``not_understood``.
"""

from __future__ import annotations

import math
import os
import pickle
import select
import struct
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES, Answer

CALIBRATION_FILE = Path(__file__).with_name("asr_calibration.yaml")
ANSWER_FORMS = {"yes": YES, "yeah": YES, "no": NO, "nope": NO}
PLAIN = "plain"
REJECTING = "rejecting"
GRAMMARS = (REJECTING, PLAIN)


@dataclass
class Calibration:
    """What was learned on the calibration speakers; see asr_calibration.yaml."""

    energy_gate_dbfs: float = -45.0
    trim_relative_db: float = 35.0
    trim_margin_s: float = 0.2
    decoder_options: dict = field(default_factory=dict)
    garbage_words: list[str] = field(default_factory=list)
    garbage_word_prob: float = 1e-6
    features: list[str] = field(default_factory=lambda: ["word_ascore"])
    models: dict = field(default_factory=lambda: {w: {"weights": [0.3], "bias": 7.5} for w in (YES, NO)})
    threshold: float = 0.5
    source: str = "defaults"

    @classmethod
    def load(cls, path: str | Path = CALIBRATION_FILE) -> "Calibration":
        data = yaml.safe_load(Path(path).read_text()) or {}
        known = {k: v for k, v in data.items() if k in cls.__dataclass_fields__}
        return cls(**known)

    def save(self, path: str | Path = CALIBRATION_FILE) -> None:
        path = Path(path)
        tmp = path.with_name(path.name + ".part")
        header = "# Written by 'hrc asr calibrate'; the numbers YesNoRecognizer decides with.\n"
        tmp.write_text(header + yaml.safe_dump(self.__dict__, sort_keys=False, width=100))
        tmp.replace(path)

    def probability(self, word: str, features: dict) -> float:
        """How likely the clip really is ``word``, from the decoder's scores."""
        model = self.models[word]
        z = model["bias"] + sum(w * features[name] for name, w in zip(self.features, model["weights"]))
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))


def loudest_frame_dbfs(pcm: np.ndarray) -> float:
    """Level of the loudest 30 ms frame: the energy gate's measure."""
    x = np.asarray(pcm, dtype=np.float64) / 32768.0
    n = len(x) // 480
    if n == 0:
        return -120.0
    power = np.mean(x[: n * 480].reshape(n, 480) ** 2, axis=1)
    return float(10 * np.log10(power.max() + 1e-12))


# ---------------------------------------------------------------- in the worker

def trim_to_speech(pcm: np.ndarray, relative_db: float, margin_s: float) -> np.ndarray:
    """Keep the loud part and a margin: decoding silence costs time, not accuracy."""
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


class DecoderCore:
    """The PocketSphinx decoders and their searches; lives in the worker process.

    Two decoders, because the two jobs want opposite settings:
    ``decoder`` (bestpath off, so it cannot hang in a lattice search) finds
    the best answer word and aligns its phones; ``competitor`` (bestpath on,
    no loops in its grammar) lets the answer words compete with common
    English words and gives the answer's lattice posterior.  Scores are only
    compared within one search: PocketSphinx normalises them per frame by
    the best active senone, so two searches' scores are not on one scale.
    """

    def __init__(self, calibration: Calibration) -> None:
        self.calibration = calibration
        self.decoder = _new_decoder(False, calibration.decoder_options)
        self.competitor = _new_decoder(True, calibration.decoder_options)
        self.logmath = self.decoder.get_logmath()
        self.garbage_words = [w for w in calibration.garbage_words
                              if w not in ANSWER_FORMS and self.competitor.lookup_word(w)]
        self._add_search(self.decoder, PLAIN, [(0, 1, 0.5, "yes"), (0, 1, 0.5, "no")])
        self._add_search(self.decoder, "answers", self._answer_transitions(1.0))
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

    def analyse(self, pcm: bytes, grammar: str) -> dict:
        t0 = time.perf_counter()
        if grammar == PLAIN:
            hyp, _, n, _ = self._run(PLAIN, pcm)
            return {"hyp": hyp, "word": ANSWER_FORMS.get(hyp or ""), "frames": n,
                    "decode_ms": 1000 * (time.perf_counter() - t0)}
        cal = self.calibration
        pcm = trim_to_speech(np.frombuffer(pcm, dtype=np.int16), cal.trim_relative_db, cal.trim_margin_s).tobytes()
        hyp, score, n, segs = self._run("answers", pcm)
        result = {"hyp": hyp, "word": ANSWER_FORMS.get(hyp or ""), "frames": n}
        if result["word"] is not None:
            features = self._word_features(segs, score, n)
            features.update(self._phone_features(pcm))
            features.update(self._competitor_features(pcm, result))
            result["features"] = features
        result["decode_ms"] = 1000 * (time.perf_counter() - t0)
        return result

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

    def _competitor_features(self, pcm: bytes, result: dict) -> dict:
        """How sure the lattice is of this answer when common words may win instead."""
        hyp, _, _, _ = self._run("garbage", pcm, decoder=self.competitor)
        posterior = self.competitor.hyp().prob if hyp else 0.5
        posterior = min(max(posterior, 1e-4), 1 - 1e-4)
        logit = math.log(posterior / (1 - posterior))
        same = ANSWER_FORMS.get(hyp or "") == result["word"]
        result["garbage_hyp"] = hyp
        return {"competitor_logit": logit if same else -logit, "competitor_won": 0.0 if same else 1.0}


def serve(reader, writer) -> None:
    """The worker's loop: pickled requests in, pickled replies out."""
    core = DecoderCore(Calibration(**_read_message(reader)))
    _write_message(writer, "ready")
    while True:
        try:
            request = _read_message(reader)
        except EOFError:
            return
        kind = request[0]
        if kind == "decode":
            _write_message(writer, core.analyse(request[1], request[2]))
        elif kind == "stall":                  # only the watchdog test asks for this
            time.sleep(request[1])
            _write_message(writer, {"stalled": True})
        elif kind == "stop":
            return


def _write_message(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack("<I", len(data)) + data)
    stream.flush()


def _read_message(stream):
    header = stream.read(4)
    if len(header) < 4:
        raise EOFError
    (size,) = struct.unpack("<I", header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError
    return pickle.loads(data)


# ---------------------------------------------------------------- in the caller

WORKER_COMMAND = "import sys; from dialogue.asr import serve; serve(sys.stdin.buffer, sys.stdout.buffer)"


class DecodeWorker:
    """A decoder process answering within ``timeout_s``, or killed and replaced.

    A plain subprocess rather than multiprocessing: spawn re-imports the
    caller's main module, which breaks under pytest, ``python -c`` and stdin.
    """

    def __init__(self, calibration: Calibration, timeout_s: float = 2.0, start_timeout_s: float = 30.0) -> None:
        self.calibration = calibration
        self.timeout_s = timeout_s
        self.start_timeout_s = start_timeout_s
        self.restarts = 0
        self._process: subprocess.Popen | None = None
        self._lock = threading.Lock()

    def start(self) -> None:
        with self._lock:
            self._start()

    def _start(self) -> None:
        if self._process is not None and self._process.poll() is None:
            return
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
        self._process = subprocess.Popen([sys.executable, "-c", WORKER_COMMAND], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, env=env, cwd=root)
        _write_message(self._process.stdin, dict(self.calibration.__dict__))
        if self._reply(self.start_timeout_s) != "ready":
            self._kill()
            raise RuntimeError("the PocketSphinx worker process did not start")

    def _reply(self, timeout_s: float):
        ready, _, _ = select.select([self._process.stdout], [], [], timeout_s)
        if not ready:
            return None
        try:
            return _read_message(self._process.stdout)
        except (EOFError, pickle.UnpicklingError):
            return None

    def request(self, message: tuple) -> dict | None:
        """The worker's reply, or None when it hung or died (then it is replaced)."""
        with self._lock:
            self._start()
            try:
                _write_message(self._process.stdin, message)
                reply = self._reply(self.timeout_s)
            except (BrokenPipeError, OSError):
                reply = None
            if reply is None:
                self._kill()
                self.restarts += 1
            return reply

    def _kill(self) -> None:
        if self._process is not None:
            self._process.kill()
            self._process.wait(5)
            for stream in (self._process.stdin, self._process.stdout):
                stream.close()
        self._process = None

    def stop(self) -> None:
        with self._lock:
            if self._process is not None and self._process.poll() is None:
                try:
                    _write_message(self._process.stdin, ("stop",))
                    self._process.wait(1)
                except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                    pass
            self._kill()

    def __del__(self) -> None:
        if self._process is not None and self._process.poll() is None:
            self._process.kill()


class YesNoRecognizer:
    """``decode(pcm)`` -> Answer yes / no / not_understood / no_speech.

    ``grammar='plain'`` is the paper's ``yes | no`` with no rejection at all
    (kept as the baseline the benchmarks compare against).
    """

    def __init__(self, grammar: str = REJECTING, calibration: Calibration | None = None,
                 timeout_s: float = 2.0) -> None:
        if grammar not in GRAMMARS:
            raise ValueError(f"grammar {grammar!r}: expected one of {', '.join(GRAMMARS)}")
        self.grammar = grammar
        self.calibration = calibration or Calibration.load()
        self.worker = DecodeWorker(self.calibration, timeout_s=timeout_s)

    def warm_up(self) -> "YesNoRecognizer":
        """Start the decoder process now rather than on the first answer."""
        self.worker.start()
        return self

    def close(self) -> None:
        self.worker.stop()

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
        result = self.worker.request(("decode", pcm.tobytes(), self.grammar))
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

    @staticmethod
    def _answer(word, confidence, heard, t0, audio_s, timings, gate=None) -> Answer:
        timings["recognise_ms"] = round(1000 * (time.perf_counter() - t0), 2)
        if gate:
            timings["rejected_by"] = gate
        return Answer(word=word, confidence=float(confidence), heard=heard or "", audio_s=audio_s, timings=timings)
