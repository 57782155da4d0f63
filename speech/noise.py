"""Noise at a chosen signal-to-noise ratio: white, or babble of many talkers.

Used three ways: calibration adds noisy copies of each clip so the
classifier learns what an answer sounds like in a noisy room, the
benchmark and the tests judge the recogniser in noise it never learned
from.  Everything is drawn from a caller's seeded generator.
"""

from __future__ import annotations

import numpy as np

BABBLE_TALKERS = 12                   # enough voices at once to blur into a crowd, few enough to stay speech-like


def power(x: np.ndarray) -> float:
    return float(np.mean(np.asarray(x, dtype=np.float64) ** 2)) if len(x) else 0.0


def white(n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.standard_normal(n)


def babble(sources: list[np.ndarray], n: int, rng: np.random.Generator, talkers: int = BABBLE_TALKERS) -> np.ndarray:
    """``talkers`` recordings, each at its own level-normalised loudness and a random offset, summed."""
    if not sources:
        raise ValueError("babble needs recordings of speech to mix")
    out = np.zeros(n)
    for i in rng.choice(len(sources), size=talkers, replace=len(sources) < talkers):
        talk = np.asarray(sources[i], dtype=np.float64)
        talk = talk / (np.sqrt(power(talk)) + 1e-9)
        start = int(rng.integers(0, max(1, len(talk) - n + 1))) if len(talk) > n else 0
        piece = talk[start:start + n]
        shift = int(rng.integers(0, max(1, n - len(piece) + 1)))
        out[shift:shift + len(piece)] += piece
    return out


def mix(pcm: np.ndarray, noise: np.ndarray, snr_db: float, reference_power: float | None = None) -> np.ndarray:
    """``pcm`` plus ``noise`` scaled to ``snr_db`` below the clip's power (or below ``reference_power``,
    for a clip with nothing to measure, such as silence), as int16."""
    x = np.asarray(pcm, dtype=np.float64)
    signal = power(x) if reference_power is None else reference_power
    scale = np.sqrt(signal / 10 ** (snr_db / 10) / (power(noise) + 1e-12))
    return np.clip(np.round(x + scale * noise[: len(x)]), -32768, 32767).astype(np.int16)
