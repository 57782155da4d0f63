"""Light and sensor variation applied to rendered images.

The renderer's own light direction and ambient terms vary shading; these
functions add what a renderer does not: exposure, white balance, gamma and
sensor noise.  Training uses them so the colour model is not a spike, and
the benchmark uses :func:`sensor_noise` to make its frames noisy.
"""

from __future__ import annotations

import numpy as np


def sensor_noise(rgb: np.ndarray, rng: np.random.Generator, sigma: float = 6.0) -> np.ndarray:
    """Additive Gaussian pixel noise of ``sigma`` grey levels, clipped to uint8."""
    noisy = rgb.astype(np.float32) + rng.normal(0.0, sigma, size=rgb.shape).astype(np.float32)
    return np.clip(noisy, 0, 255).astype(np.uint8)


def vary_light(rgb: np.ndarray, rng: np.random.Generator, strength: float = 1.0) -> np.ndarray:
    """Random exposure, white balance and gamma, then sensor noise.

    ``strength`` 0 returns the image unchanged; 1 is the training range
    (exposure x0.65-1.3, white balance +-8 % per channel, gamma 0.8-1.25,
    noise sigma up to 10).
    """
    if strength <= 0:
        return rgb.copy()
    image = rgb.astype(np.float32) / 255.0
    exposure = np.exp(rng.uniform(np.log(0.65), np.log(1.3)) * strength)
    balance = 1.0 + rng.uniform(-0.08, 0.08, size=3) * strength
    gamma = np.exp(rng.uniform(np.log(0.8), np.log(1.25)) * strength)
    image = np.clip(image * exposure * balance, 0.0, 1.0) ** gamma
    out = (image * 255.0).astype(np.uint8)
    return sensor_noise(out, rng, sigma=float(rng.uniform(0.0, 10.0) * strength))
