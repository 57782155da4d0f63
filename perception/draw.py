"""Annotated images: blob outlines, centroids and names drawn on a copy."""

from __future__ import annotations

import cv2
import numpy as np

from .blobs import Blob
from .colours import DRAW_RGB


def annotate(rgb: np.ndarray, blobs: dict[str, Blob], labels: dict[str, str] | None = None) -> np.ndarray:
    """A copy of ``rgb`` with each blob's outline, centre and name (or ``labels[colour]``)."""
    out = np.ascontiguousarray(rgb.copy())
    scale = max(0.35, out.shape[1] / 900.0)
    thickness = 1 if out.shape[1] <= 400 else 2
    for colour, blob in blobs.items():
        colour_rgb = DRAW_RGB.get(colour, (255, 255, 255))
        x, y, _, _ = blob.bbox
        contours, _ = cv2.findContours(blob.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for contour in contours:
            cv2.drawContours(out, [contour + (x, y)], -1, (255, 255, 255), thickness + 2)
            cv2.drawContours(out, [contour + (x, y)], -1, colour_rgb, thickness)
        u, v = (int(round(c)) for c in blob.centroid)
        cv2.drawMarker(out, (u, v), (255, 255, 255), cv2.MARKER_CROSS, 8 + 4 * thickness, thickness + 1)
        text = (labels or {}).get(colour, colour)
        origin = (max(0, x), max(12, y - 4))
        cv2.putText(out, text, origin, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), thickness + 2, cv2.LINE_AA)
        cv2.putText(out, text, origin, cv2.FONT_HERSHEY_SIMPLEX, scale, colour_rgb, thickness, cv2.LINE_AA)
    return out
