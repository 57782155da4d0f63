"""Training a colour model from labelled frames.

A sample is an RGB frame and a label image of the same size (0 background,
``i + 1`` for ``PART_COLOURS[i]``, IGNORE for the robot).  Each sample is
counted as rendered and again under ``variations`` random light and noise
changes, so every colour's histogram has the spread a noisy camera shows.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from .augment import vary_light
from .histogram import HsvHistogramModel


def train_model(samples: Iterable[tuple[np.ndarray, np.ndarray]], seed: int = 0, variations: int = 3,
                strength: float = 1.0, model: HsvHistogramModel | None = None) -> HsvHistogramModel:
    """Count every sample, clean and varied, into ``model`` (a new one by default)."""
    rng = np.random.default_rng(seed)
    model = model or HsvHistogramModel()
    for rgb, labels in samples:
        model.add_sample(rgb, labels)
        for _ in range(variations):
            model.add_sample(vary_light(rgb, rng, strength), labels)
    return model
