"""The part colours the detector knows, in a fixed order.

The order matters: a colour model's class index ``i + 1`` is
``PART_COLOURS[i]``; class 0 is everything else (background).
"""

from __future__ import annotations

PART_COLOURS: tuple[str, ...] = ("green_leg", "blue_leg", "pink_bar", "yellow_bar", "purple_top", "orange_top")

#: RGB used to draw each colour's blob outline in annotated images
DRAW_RGB: dict[str, tuple[int, int, int]] = {
    "green_leg": (40, 220, 40),
    "blue_leg": (40, 90, 255),
    "pink_bar": (255, 80, 200),
    "yellow_bar": (255, 230, 0),
    "purple_top": (150, 60, 230),
    "orange_top": (255, 140, 0),
}

#: Hand-set HSV bands (OpenCV scale: H 0-179) measured on rendered parts:
#: (h_low, h_high, s_min, v_min).  The trained histogram model replaces them;
#: they remain as the peer the benchmark compares against.
HSV_BANDS: dict[str, tuple[int, int, int, int]] = {
    "orange_top": (8, 19, 150, 60),
    "yellow_bar": (21, 33, 150, 60),
    "green_leg": (50, 75, 120, 40),
    "blue_leg": (105, 126, 150, 40),
    "purple_top": (130, 149, 120, 40),
    "pink_bar": (155, 172, 90, 60),
}
