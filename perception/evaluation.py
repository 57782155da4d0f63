"""Scoring detections against ground-truth masks (tests and benchmarks).

A colour counts as visible when at least ``min_visible`` of its true
pixels are in the frame.  A detection is a true positive when most of the
blob lies on the part's true pixels, a false positive otherwise (or when
the part is not visible at all); a visible part with no true positive is
a false negative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blobs import Blob


@dataclass
class DetectionScore:
    true_positives: int = 0
    false_positives: int = 0
    false_negatives: int = 0

    def add(self, other: "DetectionScore") -> None:
        self.true_positives += other.true_positives
        self.false_positives += other.false_positives
        self.false_negatives += other.false_negatives

    @property
    def precision(self) -> float:
        found = self.true_positives + self.false_positives
        return self.true_positives / found if found else 1.0

    @property
    def recall(self) -> float:
        present = self.true_positives + self.false_negatives
        return self.true_positives / present if present else 1.0


def on_part_fraction(blob: Blob, truth: np.ndarray) -> float:
    vs, us = blob.pixels()
    return float(truth[vs, us].mean()) if vs.size else 0.0


def score_frame(blobs: dict[str, Blob], truth: dict[str, np.ndarray], min_visible: int = 30,
                min_on_part: float = 0.6) -> DetectionScore:
    score = DetectionScore()
    for colour, mask in truth.items():
        visible = int(mask.sum()) >= min_visible
        blob = blobs.get(colour)
        hit = blob is not None and on_part_fraction(blob, mask) >= min_on_part
        if hit:
            score.true_positives += 1
        elif blob is not None:
            score.false_positives += 1
        if visible and not hit:
            score.false_negatives += 1
    return score
