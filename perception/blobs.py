"""Largest blob per colour, with the robot's own pixels masked out.

Why mask the robot: the PR2's fingertips are green and its shoulder is
blue, and either beats a leg as "largest green/blue blob".  The caller
knows which pixels are the robot (its self-model: the simulator's
segmentation buffer, or a real robot's rendered URDF) and passes them as a
boolean mask; this module never guesses.

Each colour mask is opened (drops speckle noise) then closed (fills the
holes that highlights punch in a part) before its connected components
are measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .colours import PART_COLOURS
from .histogram import BACKGROUND, HsvHistogramModel


@dataclass
class Blob:
    """One connected region of one colour; ``mask`` covers ``bbox`` only."""

    colour: str
    area: int
    centroid: tuple[float, float]          # (u, v) pixels
    bbox: tuple[int, int, int, int]        # x, y, width, height
    mask: np.ndarray                       # bool, shape (height, width) of bbox

    def pixels(self) -> tuple[np.ndarray, np.ndarray]:
        """Image rows and columns (v, u) of the blob's pixels."""
        rows, cols = np.nonzero(self.mask)
        return rows + self.bbox[1], cols + self.bbox[0]

    def to_json(self) -> dict:
        return {"colour": self.colour, "area": self.area,
                "centroid": [round(self.centroid[0], 2), round(self.centroid[1], 2)], "bbox": list(self.bbox)}


def kernel_for(width: int) -> np.ndarray:
    """3x3 ellipse up to 320 px wide, 5x5 above: noise speckle scales with resolution."""
    size = 3 if width <= 320 else 5
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


class BlobDetector:
    """Finds the largest blob of each part colour in an RGB frame."""

    def __init__(self, model: HsvHistogramModel, min_area_fraction: float = 1.5e-4) -> None:
        self.model = model
        self.min_area_fraction = min_area_fraction

    def labels(self, rgb: np.ndarray, robot_mask: np.ndarray | None = None) -> np.ndarray:
        """Class of every pixel, background where the robot is."""
        labels = self.model.classify(rgb)
        if robot_mask is not None:
            if robot_mask.shape != labels.shape:
                raise ValueError(f"robot mask {robot_mask.shape} does not match image {labels.shape}")
            labels[robot_mask] = BACKGROUND
        return labels

    def detect(self, rgb: np.ndarray, robot_mask: np.ndarray | None = None,
               colours: tuple[str, ...] | None = None) -> dict[str, Blob]:
        """Largest blob per colour that is at least ``min_area_fraction`` of the frame."""
        labels = self.labels(rgb, robot_mask)
        height, width = labels.shape
        min_area = max(4, int(self.min_area_fraction * height * width))
        present = np.bincount(labels.ravel(), minlength=len(self.model.colours) + 1)
        kernel = kernel_for(width)
        found: dict[str, Blob] = {}
        for index, colour in enumerate(self.model.colours, start=1):
            if colours is not None and colour not in colours:
                continue
            if present[index] < min_area:
                continue
            blob = self._largest(labels, index, colour, kernel, min_area)
            if blob is not None:
                found[colour] = blob
        return found

    @staticmethod
    def _largest(labels: np.ndarray, index: int, colour: str, kernel: np.ndarray, min_area: int) -> Blob | None:
        mask = (labels == index).view(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
        # components only inside the colour's bounding box: the frame's other pixels are all zero
        x0, y0, box_w, box_h = cv2.boundingRect(mask)
        if box_w == 0 or box_h == 0:
            return None
        count, components, stats, centroids = cv2.connectedComponentsWithStats(mask[y0:y0 + box_h, x0:x0 + box_w], connectivity=8)
        if count <= 1:
            return None
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < min_area:
            return None
        x, y, w, h = (int(stats[best, k]) for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT))
        crop = components[y:y + h, x:x + w] == best
        u, v = centroids[best]
        u, v, x, y = u + x0, v + y0, x + x0, y + y0
        return Blob(colour, area, (float(u), float(v)), (x, y, w, h), crop)


class BandDetector(BlobDetector):
    """The hand-set HSV bands of :data:`perception.colours.HSV_BANDS` as a model.

    Kept as the peer the benchmark measures the trained histogram against.
    """

    def __init__(self, bands: dict[str, tuple[int, int, int, int]], min_area_fraction: float = 1.5e-4) -> None:
        self.bands = bands
        self.model = HsvHistogramModel(colours=PART_COLOURS)
        self.min_area_fraction = min_area_fraction

    def labels(self, rgb: np.ndarray, robot_mask: np.ndarray | None = None) -> np.ndarray:
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        labels = np.zeros(rgb.shape[:2], np.uint8)
        for index, colour in enumerate(PART_COLOURS, start=1):
            h_low, h_high, s_min, v_min = self.bands[colour]
            inside = cv2.inRange(hsv, (h_low, s_min, v_min), (h_high, 255, 255))
            labels[inside > 0] = index
        if robot_mask is not None:
            labels[robot_mask] = BACKGROUND
        return labels
