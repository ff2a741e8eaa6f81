"""Error metrics and statistical comparisons for renders (see shared/TESTING.md)."""
from __future__ import annotations

import math

import numpy as np


def rel_mse(image: np.ndarray, reference: np.ndarray, epsilon: float = 0.01, drop_worst: float = 0.0) -> float:
    """Mean over pixels and channels of (x - ref)^2 / (ref^2 + epsilon), RGB only.

    ``drop_worst`` discards that fraction of pixels with the largest per-pixel error first (fireflies).
    """
    x = np.asarray(image, dtype=np.float64)[..., :3]
    r = np.asarray(reference, dtype=np.float64)[..., :3]
    per_pixel = ((x - r) ** 2 / (r ** 2 + epsilon)).mean(axis=-1).ravel()
    if drop_worst > 0.0:
        keep = per_pixel.size - int(math.floor(per_pixel.size * drop_worst))
        per_pixel = np.sort(per_pixel)[:keep]
    return float(per_pixel.mean())


def tile_means(image: np.ndarray, tile: int) -> np.ndarray:
    """Mean RGB of each tile x tile block (edges cropped); shape (tiles_y, tiles_x, 3)."""
    h, w = image.shape[0] // tile * tile, image.shape[1] // tile * tile
    x = np.asarray(image[:h, :w, :3], dtype=np.float64)
    return x.reshape(h // tile, tile, w // tile, tile, 3).mean(axis=(1, 3))


def welch_t(samples_a: np.ndarray, samples_b: np.ndarray, variance_floor: float = 1e-12) -> np.ndarray:
    """Welch's t statistic per element; axis 0 indexes independent renders (seeds) of each estimator."""
    a = np.asarray(samples_a, dtype=np.float64)
    b = np.asarray(samples_b, dtype=np.float64)
    var = a.var(axis=0, ddof=1) / a.shape[0] + b.var(axis=0, ddof=1) / b.shape[0]
    return (a.mean(axis=0) - b.mean(axis=0)) / np.sqrt(np.maximum(var, variance_floor))
