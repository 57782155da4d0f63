"""A segment's embedding sequence summed up so that the order of its sounds survives.

The mean of the frames forgets order: "no" and "nobody", "yes" and
"yesterday" share their first sounds and their means lie close.  Beside
the mean, the means of the first, middle and last thirds of the frames
say what came when, the maximum keeps a short loud sound that the mean
would dilute, and the number of frames says how long the segment was.
Which pools a model uses is data (stored with the model); the benchmark
compares them.
"""

from __future__ import annotations

import numpy as np

from .embedding import EMBEDDING_SIZE

MEAN, THIRDS, MAX, DURATION = "mean", "thirds", "max", "duration"
POOLS = (MEAN, THIRDS, MAX, DURATION)
SIZES = {MEAN: EMBEDDING_SIZE, THIRDS: 3 * EMBEDDING_SIZE, MAX: EMBEDDING_SIZE, DURATION: 1}
FRAME_S = 0.08                        # one embedding per 80 ms


def pooled(frames: np.ndarray, pools: tuple[str, ...] = POOLS) -> np.ndarray:
    """(frames, 96) -> one vector: the chosen pools side by side, in the order given."""
    frames = np.asarray(frames, dtype=np.float64)
    parts = []
    for pool in pools:
        if pool == MEAN:
            parts.append(frames.mean(axis=0))
        elif pool == THIRDS:
            parts.extend(third.mean(axis=0) if len(third) else frames.mean(axis=0)
                         for third in np.array_split(frames, 3))
        elif pool == MAX:
            parts.append(frames.max(axis=0))
        elif pool == DURATION:
            parts.append(np.array([len(frames) * FRAME_S]))
        else:
            raise ValueError(f"unknown pool {pool!r}; known: {', '.join(POOLS)}")
    return np.concatenate(parts)


def size(pools: tuple[str, ...]) -> int:
    """How many numbers ``pooled`` gives for these pools."""
    unknown = [p for p in pools if p not in SIZES]
    if unknown:
        raise ValueError(f"unknown pool {unknown[0]!r}; known: {', '.join(POOLS)}")
    return sum(SIZES[p] for p in pools)


def columns(pools: tuple[str, ...], pool: str) -> slice:
    """Where one pool's numbers lie in the vector ``pooled`` gives for ``pools``."""
    if pool not in pools:
        raise ValueError(f"pool {pool!r} is not among {', '.join(pools)}")
    start = size(pools[: pools.index(pool)])
    return slice(start, start + SIZES[pool])
