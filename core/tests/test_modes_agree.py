"""Roulette modes are different estimators of the same image: they must agree in the mean.

Each mode renders the Cornell box with 12 seeds; per 8x8-pixel tile and channel, Welch's t compares the
seed-to-seed means. With 12 + 12 renders (about 22 degrees of freedom) |t| > 4 has probability ~6e-4 per
test; over 64 tiles x 3 channels a correct estimator exceeds it anywhere with probability ~10%, so the
threshold is 5 (probability ~5e-5 per test, under 1% in total). Seeds are fixed, so the outcome is
reproducible. A biased mode (e.g. roulette without reweighting) moves tiles by tens of standard errors.
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings, render_spec
from scenes import cornell_box
from scenes.spec import to_core

SEEDS = range(12)
pytestmark = pytest.mark.statistical  # 12 seeds per mode: 15-26 s each on the sanitizer build


def tiles_per_seed(roulette, max_depth=24):
    out = []
    for seed in SEEDS:
        image, stats = render_spec(cornell_box.build(), 64, 64, samples=16, seed=1000 + seed, roulette=roulette,
                                   max_depth=max_depth)
        assert stats["nonfinite_samples"] == 0
        out.append(tile_means(image, 8))
    return np.stack(out)


def test_none_and_classic_agree():
    none = tiles_per_seed("none")
    classic = tiles_per_seed("classic")
    t = welch_t(none, classic)
    worst = np.unravel_index(np.abs(t).argmax(), t.shape)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f} at tile {worst}"
    # The comparison must have power: the tiles' standard errors are a small fraction of their values.
    se = np.sqrt(none.var(axis=0, ddof=1) / none.shape[0])
    assert np.median(se / np.maximum(none.mean(axis=0), 1e-3)) < 0.02


def test_comparison_detects_a_biased_estimator():
    """The same statistic separates renders whose depth caps differ (a real, small change of the mean)."""
    full = tiles_per_seed("none", max_depth=24)
    truncated = tiles_per_seed("none", max_depth=1)
    assert np.abs(welch_t(full, truncated)).max() > 5.0


def negative_lamp_tiles(roulette, intensity):
    """The Cornell box with a lamp of negative intensity above the short block (Cycles subtracts such a
    lamp): the image has negative contributions that the cache and the pixel estimate see too."""
    out = []
    for seed in SEEDS:
        scene, camera = to_core(cornell_box.build(), 64, 64)
        scene.add_lamp("point", position=(0.3, 0.3, 0.8), intensity=(intensity,) * 3, radius=0.05)
        image, stats = core.render(scene, camera, make_settings(samples=16, seed=2000 + seed, roulette=roulette,
                                                                max_depth=24))
        assert stats["nonfinite_samples"] == 0
        out.append(tile_means(image, 8))
    return np.stack(out)


def test_modes_agree_with_a_negative_lamp():
    classic = negative_lamp_tiles("classic", -0.2)
    adrrs = negative_lamp_tiles("adrrs", -0.2)
    t = welch_t(classic, adrrs)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"
    # The lamp subtracts: far darker than the box without it (same statistic, tens of standard errors).
    assert np.abs(welch_t(classic, tiles_per_seed("classic"))).max() > 5.0
    assert classic.mean() < 0.95 * tiles_per_seed("classic").mean()
