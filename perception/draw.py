"""Annotated images: blob outlines, centroids and names drawn on a copy.

Labels go above their blob when there is room, else to its right, below
or left, else nudged further down, so that they cover no other label or
blob and stay inside the frame: neighbouring parts stay readable.
"""

from __future__ import annotations

import cv2
import numpy as np

from .blobs import Blob
from .colours import DRAW_RGB

FONT = cv2.FONT_HERSHEY_SIMPLEX


def _overlaps(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _place_label(size, blob: Blob, placed: list, frame_shape, avoid: list = ()) -> tuple[int, int]:
    """Origin (left, baseline) for a label: above, right of, below or left of its blob, else nudged down."""
    (text_w, text_h), baseline = size
    height, width = frame_shape[:2]
    x, y, w, h = blob.bbox
    centred = int(x + w / 2 - text_w / 2)
    middle = int(y + h / 2 + text_h / 2)
    candidates = [(centred, y - 4), (x + w + 4, middle), (centred, y + h + text_h + 4), (x - text_w - 4, middle)]
    candidates += [(centred, y + h + text_h + 4 + k * (text_h + 4)) for k in range(1, 8)]
    for left, bottom in candidates:
        rect = (left, bottom - text_h - 2, left + text_w, bottom + baseline)
        if rect[0] < 0 or rect[1] < 0 or rect[2] > width or rect[3] > height:
            continue
        if not any(_overlaps(rect, other) for other in [*placed, *avoid]):
            placed.append(rect)
            return left, bottom
    left = int(min(max(0, centred), max(0, width - text_w)))
    bottom = int(min(max(text_h + 2, y - 4), height - baseline))
    placed.append((left, bottom - text_h - 2, left + text_w, bottom + baseline))
    return left, bottom


def annotate(rgb: np.ndarray, blobs: dict[str, Blob], labels: dict[str, str] | None = None) -> np.ndarray:
    """A copy of ``rgb`` with each blob's outline, centre and name (or ``labels[colour]``)."""
    out = np.ascontiguousarray(rgb.copy())
    scale = max(0.35, out.shape[1] / 1200.0)
    thickness = 1 if out.shape[1] <= 400 else 2
    placed: list = []
    boxes = {c: (b.bbox[0], b.bbox[1], b.bbox[0] + b.bbox[2], b.bbox[1] + b.bbox[3]) for c, b in blobs.items()}
    for colour, blob in sorted(blobs.items(), key=lambda item: item[1].bbox[1]):
        colour_rgb = DRAW_RGB.get(colour, (255, 255, 255))
        x, y, _, _ = blob.bbox
        contours, _ = cv2.findContours(blob.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for contour in contours:
            cv2.drawContours(out, [contour + (x, y)], -1, (255, 255, 255), thickness + 2)
            cv2.drawContours(out, [contour + (x, y)], -1, colour_rgb, thickness)
        u, v = (int(round(c)) for c in blob.centroid)
        cv2.drawMarker(out, (u, v), (255, 255, 255), cv2.MARKER_CROSS, 8 + 4 * thickness, thickness + 1)
        text = (labels or {}).get(colour, colour)
        size = cv2.getTextSize(text, FONT, scale, thickness + 2)
        origin = _place_label(size, blob, placed, out.shape, [box for c, box in boxes.items() if c != colour])
        cv2.putText(out, text, origin, FONT, scale, (0, 0, 0), thickness + 2, cv2.LINE_AA)
        cv2.putText(out, text, origin, FONT, scale, colour_rgb, thickness, cv2.LINE_AA)
    return out
