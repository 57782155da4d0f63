"""An HSV histogram colour model: per-pixel class by table look-up.

Why a 3D histogram over hue, saturation and value with a background class,
rather than hand-set bands: a shaded side of a part, a highlight or sensor
noise moves a pixel's colour, and the model learns those spreads from
labelled samples; the background class (table, floor) keeps a warm wood
pixel from being called orange.  Training on clean renders alone gives a
spike per colour that noise falls off; :mod:`perception.training` varies
light and noise on purpose.

Classifying a frame is two look-ups: each channel to its bin (``cv2.LUT``)
and the bin to a class (a small table precomputed from the histogram).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from kit.outputs import write_atomically
from .colours import PART_COLOURS

H_BINS, S_BINS, V_BINS = 45, 16, 8
BACKGROUND = 0
IGNORE = 255  # label for pixels a sample does not teach anything about (the robot)


def _channel_bin_table() -> np.ndarray:
    """One cv2.LUT table mapping H, S, V (OpenCV scale) to their bin numbers."""
    values = np.arange(256)
    h = np.minimum(values * H_BINS // 180, H_BINS - 1)
    s = values * S_BINS // 256
    v = values * V_BINS // 256
    return np.stack([h, s, v], axis=-1).astype(np.uint8).reshape(1, 256, 3)


_BIN_TABLE = _channel_bin_table()


def bin_indices(rgb: np.ndarray) -> np.ndarray:
    """Flat histogram bin of every pixel of an RGB uint8 image (uint16, HxW)."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    bins = cv2.LUT(hsv, _BIN_TABLE)
    index = bins[..., 0].astype(np.uint16) * (S_BINS * V_BINS)
    index += bins[..., 1].astype(np.uint16) * V_BINS
    index += bins[..., 2]
    return index


def _smooth(counts: np.ndarray, passes: int) -> np.ndarray:
    """Spread each class's counts to neighbouring bins (hue wraps round)."""
    out = counts.astype(np.float64)
    for _ in range(passes):
        out = 0.5 * out + 0.25 * (np.roll(out, 1, axis=1) + np.roll(out, -1, axis=1))
        for axis in (2, 3):
            padded = np.concatenate([out.take([0], axis=axis), out, out.take([-1], axis=axis)], axis=axis)
            n = out.shape[axis]
            out = 0.5 * out + 0.25 * (padded.take(range(0, n), axis=axis) + padded.take(range(2, n + 2), axis=axis))
    return out


@dataclass
class HsvHistogramModel:
    """Pixel counts per class (0 = background, i + 1 = ``colours[i]``) per HSV bin.

    ``min_density`` is the share of a colour's training pixels a bin must
    hold (after smoothing) before a pixel in it can be called that colour.
    """

    counts: np.ndarray = field(default_factory=lambda: np.zeros((len(PART_COLOURS) + 1, H_BINS, S_BINS, V_BINS)))
    colours: tuple[str, ...] = PART_COLOURS
    smoothing_passes: int = 1
    min_density: float = 2e-4
    _table: np.ndarray | None = field(default=None, init=False, repr=False)

    # -- training -----------------------------------------------------------
    def add_sample(self, rgb: np.ndarray, labels: np.ndarray) -> None:
        """Count one labelled image; ``labels`` holds class numbers or IGNORE."""
        if rgb.shape[:2] != labels.shape:
            raise ValueError(f"image {rgb.shape[:2]} and labels {labels.shape} differ in size")
        index = bin_indices(rgb).ravel()
        flat_labels = labels.ravel()
        n_bins = H_BINS * S_BINS * V_BINS
        for cls in range(len(self.colours) + 1):
            chosen = index[flat_labels == cls]
            if chosen.size:
                self.counts[cls].reshape(-1)[:] += np.bincount(chosen, minlength=n_bins)
        self._table = None

    def pixel_counts(self) -> dict[str, int]:
        names = ("background",) + tuple(self.colours)
        return {name: int(self.counts[i].sum()) for i, name in enumerate(names)}

    # -- classifying --------------------------------------------------------
    @property
    def table(self) -> np.ndarray:
        """Class of every flat bin, computed once from the counts."""
        if self._table is None:
            self._table = self._build_table()
        return self._table

    def _build_table(self) -> np.ndarray:
        smoothed = _smooth(self.counts, self.smoothing_passes).reshape(len(self.colours) + 1, -1)
        totals = np.maximum(smoothed.sum(axis=1, keepdims=True), 1.0)
        density = smoothed / totals
        density[1:][density[1:] < self.min_density] = 0.0
        density[0] = np.maximum(density[0], 1e-12)
        return np.argmax(density, axis=0).astype(np.uint8)

    def classify(self, rgb: np.ndarray) -> np.ndarray:
        """Class number of every pixel (uint8, HxW)."""
        return self.table[bin_indices(rgb)]

    # -- files ----------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Write an .npz atomically (temp name, then rename)."""
        write_atomically(Path(path), lambda temporary: np.savez_compressed(
            temporary,
            counts=self.counts.astype(np.float32),
            colours=np.array(self.colours),
            smoothing_passes=self.smoothing_passes,
            min_density=self.min_density,
        ))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "HsvHistogramModel":
        with np.load(path, allow_pickle=False) as data:
            counts = data["counts"].astype(np.float64)
            colours = tuple(str(c) for c in data["colours"])
            model = cls(counts=counts, colours=colours,
                        smoothing_passes=int(data["smoothing_passes"]), min_density=float(data["min_density"]))
        expected = (len(colours) + 1, H_BINS, S_BINS, V_BINS)
        if counts.shape != expected:
            raise ValueError(f"histogram of shape {counts.shape}, expected {expected}")
        if not np.isfinite(counts).all() or (counts < 0).any():
            raise ValueError("its pixel counts must be finite and not negative (NaN, infinity or below zero found)")
        if not (math.isfinite(model.min_density) and 0 <= model.min_density < 1) or not 0 <= model.smoothing_passes <= 10:
            raise ValueError(f"min_density {model.min_density} must be in 0..1 and smoothing_passes {model.smoothing_passes} in 0..10")
        return model
