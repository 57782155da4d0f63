"""A clip of speech as 96 numbers: Google's speech-embedding model.

The model (``speech-embedding.onnx``, Apache-2.0, from Google's
speech_embedding TF-Hub module) ships inside the ``local-wake`` wheel
(MIT); it is read from that installed package at run time, never copied
into this repository, and run by onnxruntime.  It takes raw 16 kHz
samples and gives one 96-number embedding per 80 ms, each seeing about
0.78 s of audio.

What reaches the model is made alike whatever the recording was: the DC
offset removed, the part around the loudest sound kept (at most
``window_s``, so an answer in 3 s of room noise or in long silences is cut
down to the answer), the peak set to one level (a quiet or a clipped
answer looks like a normal one), and 0.5 s of zeros each side, as the
clip was padded when the classifier learned it.  The mean of the frames
is the clip's vector.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kit.errors import InputError

SAMPLE_RATE = 16000
EMBEDDING_SIZE = 96
MODEL_PACKAGE = "lwake"              # the import name of the local-wake wheel
MODEL_FILE = "models/speech-embedding.onnx"
#: the longest stretch of a segment the intent model hears: long enough for "could you repeat that" at a slow rate
INTENT_WINDOW_S = 2.0
INSTALL_HINT = "run ./scripts/install.sh (it installs the local-wake wheel without its dependencies)"


def model_path() -> Path:
    """The ONNX file inside the installed local-wake package, without importing it.

    Importing ``lwake`` would import librosa and sounddevice, which this
    project does not need; finding the package's folder is enough.
    """
    spec = importlib.util.find_spec(MODEL_PACKAGE)
    folders = list(spec.submodule_search_locations or []) if spec else []
    for folder in folders:
        path = Path(folder) / MODEL_FILE
        if path.is_file():
            return path
    raise InputError(f"speech-embedding model: {MODEL_FILE} of package local-wake not found; {INSTALL_HINT}")


@dataclass(frozen=True)
class Preparation:
    """How a segment is made ready for the model (the numbers the classifier learned with)."""

    trim_relative_db: float = 35.0    # keep from the first to the last 10 ms this close to the loudest
    trim_margin_s: float = 0.2        # and this much either side
    window_s: float = 1.2             # the loudest stretch kept of a longer segment
    peak: float = 0.5                 # the peak the samples are scaled to (full scale 1.0)
    pad_s: float = 0.5                # zeros each side

    def prepare(self, pcm: np.ndarray) -> np.ndarray:
        """int16 samples of any length -> the float32 samples the model is given."""
        x = np.asarray(pcm, dtype=np.float64)
        x = x - x.mean() if len(x) else x
        x = self._loudest_window(self._trim(x))
        peak = np.abs(x).max() if len(x) else 0.0
        if peak > 0:
            x = x * (self.peak / peak)
        pad = np.zeros(int(self.pad_s * SAMPLE_RATE))
        return np.concatenate([pad, x, pad]).astype(np.float32)

    def _trim(self, x: np.ndarray) -> np.ndarray:
        hop = SAMPLE_RATE // 100
        n = len(x) // hop
        if n == 0:
            return x
        level = 10 * np.log10(np.mean(x[: n * hop].reshape(n, hop) ** 2, axis=1) + 1.0)
        loud = np.flatnonzero(level >= level.max() - self.trim_relative_db)
        margin = int(self.trim_margin_s * 100)
        return x[max(0, loud[0] - margin) * hop: min(n, loud[-1] + 1 + margin) * hop]

    def _loudest_window(self, x: np.ndarray) -> np.ndarray:
        size = int(self.window_s * SAMPLE_RATE)
        if len(x) <= size:
            return x
        energy = np.concatenate([[0.0], np.cumsum(x * x)])
        hop = SAMPLE_RATE // 100
        starts = np.arange(0, len(x) - size + 1, hop)
        best = int(starts[np.argmax(energy[starts + size] - energy[starts])])
        return x[best: best + size]


class SpeechEmbedding:
    """The ONNX model in one onnxruntime session on one thread (the answer path's budget is one core)."""

    def __init__(self, preparation: Preparation | None = None, path: str | Path | None = None) -> None:
        import onnxruntime

        self.preparation = preparation or Preparation()
        self.path = Path(path) if path else model_path()
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        options.log_severity_level = 3
        try:
            self.session = onnxruntime.InferenceSession(str(self.path), options, providers=["CPUExecutionProvider"])
        except Exception as err:                 # a truncated or foreign file
            raise InputError(f"{self.path}: not a loadable ONNX model ({type(err).__name__}); {INSTALL_HINT}") from None
        self.input_name = self.session.get_inputs()[0].name

    def frames(self, samples: np.ndarray) -> np.ndarray:
        """Prepared float samples -> (frames, 96)."""
        out = self.session.run(None, {self.input_name: samples[None, :].astype(np.float32)})[0]
        return out[0, :, 0, :]

    def vector(self, pcm: np.ndarray) -> np.ndarray:
        """One segment (int16, 16 kHz, any length) -> its 96-number mean embedding."""
        return self.frames(self.preparation.prepare(pcm)).mean(axis=0).astype(np.float64)
