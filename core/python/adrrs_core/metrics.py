"""Error metrics and statistical comparisons for renders (docs/DESIGN.md, "What unbiased is checked against")."""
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


def chi_square_p_value(counts, expected) -> float:
    """Pearson's chi-square goodness of fit: p-value of observed `counts` against `expected` (rescaled to
    the same total), df = bins - 1. Bins with zero expectation must be excluded by the caller."""
    counts = np.asarray(counts, dtype=np.float64).ravel()
    expected = np.asarray(expected, dtype=np.float64).ravel()
    expected = expected * counts.sum() / expected.sum()
    statistic = float(((counts - expected) ** 2 / expected).sum())
    return upper_regularized_gamma(0.5 * (counts.size - 1), 0.5 * statistic)


def upper_regularized_gamma(a: float, x: float) -> float:
    """Q(a, x) = Gamma(a, x) / Gamma(a): the power series of P below x = a + 1, Lentz's continued
    fraction of Q above (both converge quickly there)."""
    import math

    if x <= 0.0:
        return 1.0
    log_prefactor = a * math.log(x) - x - math.lgamma(a)
    if x < a + 1.0:
        term = total = 1.0 / a
        n = a
        for _ in range(10000):
            n += 1.0
            term *= x / n
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return max(0.0, 1.0 - total * math.exp(log_prefactor))
    tiny = 1e-300
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 10000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return min(1.0, math.exp(log_prefactor) * h)
