"""Sample offset: farm chunks of one frame, rendered with offsets 0, n, 2n, ..., are one longer render.

A camera sample's random numbers depend on (seed, pixel, sample index) and the offset shifts the index,
so chunks draw disjoint numbers. Without training (none, classic) the sample-weighted mean of the chunks
is the longer render itself, up to float rounding. With training (adrrs, ears, guiding) every chunk learns
from its own samples, so the chunks' mean is a different but unbiased estimate of the same image: checked
in the mean, per 8x8 tile, against single renders of the same total samples.
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core

SIZE = 64


def render(samples, offset, seed=7, threads=0, size=SIZE, **settings):
    scene, camera = to_core(cornell_box.build(), size, size)
    image, stats = core.render(scene, camera, make_settings(samples=samples, sample_offset=offset, seed=seed,
                                                            threads=threads, max_depth=24, **settings))
    assert stats["nonfinite_samples"] == 0
    return image


def merged(parts):
    """What `build.py merge` computes: the sample-weighted mean of (image, samples) parts."""
    total = sum(samples for _, samples in parts)
    return sum(image.astype(np.float64) * samples for image, samples in parts) / total


@pytest.mark.parametrize("roulette, pattern", [pytest.param("none", "independent", marks=pytest.mark.long_paths),
                                               ("classic", "independent"), ("classic", "sobol")])
def test_chunks_without_training_are_the_longer_render(roulette, pattern):
    """With the Sobol pattern too: a chunk's samples are its own indices of each pixel's sequence."""
    whole = render(32, 0, roulette=roulette, sample_pattern=pattern)
    first, second = (render(16, offset, roulette=roulette, sample_pattern=pattern) for offset in (0, 16))
    np.testing.assert_allclose(merged([(first, 16), (second, 16)]), whole, rtol=1e-4, atol=1e-6)
    # ... which it could not be if the second chunk repeated the first one's random numbers.
    assert np.abs(second - first).max() > 0.05


def test_a_chunk_is_bit_identical_when_rendered_again():
    first = render(8, 40, roulette="adrrs", threads=1)
    assert np.array_equal(first, render(8, 40, roulette="adrrs", threads=2))
    assert not np.array_equal(first, render(8, 48, roulette="adrrs", threads=2))


def test_offset_is_validated():
    with pytest.raises(ValueError, match="sample_offset"):
        render(1, (1 << 40) + 1)


# Twelve seeds of 4 chunks x 64 spp against twelve seeds of one 256-spp render (32 x 32 pixels), per 8x8
# tile and channel: with about 22 degrees of freedom |t| > 5 has probability ~5e-5 per test, under 0.3%
# over the 48 tests (the threshold test_modes_agree.py derives); a merge that weighted chunks wrongly
# moves tiles by many standard errors, and chunks that repeated each other's numbers show in the noise.
SEEDS = range(12)
MODES = {"adrrs": dict(roulette="adrrs"), "ears": dict(roulette="ears"),
         "adrrs+guiding": dict(roulette="adrrs", guiding=True),
         "classic+guiding": dict(roulette="classic", guiding=True)}


# ADRRS by default, the others in --full (the CI's time): 9-15 s each; the chunks' training is the same
# code for every mode, and guiding's own mean is checked in test_guiding.py, EARS's in test_ears.py.
@pytest.mark.statistical
@pytest.mark.parametrize("mode", [pytest.param(m, marks=[pytest.mark.full] if m != "adrrs" else [])
                                  for m in sorted(MODES)])
def test_chunks_that_train_agree_with_one_render_in_the_mean(mode):
    settings = MODES[mode]
    chunked, whole = [], []
    for seed in SEEDS:
        parts = [(render(64, 64 * k, seed=300 + seed, size=32, **settings), 64) for k in range(4)]
        chunked.append(tile_means(merged(parts), 8))
        whole.append(tile_means(render(256, 0, seed=600 + seed, size=32, **settings), 8))
    t = welch_t(np.stack(chunked), np.stack(whole))
    worst = np.unravel_index(np.abs(t).argmax(), t.shape)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f} at tile {worst}"
    # The chunks drew different numbers: their mean is as noisy as the single render (the median over
    # tiles of the variance ratio; chunks repeating one another's numbers would make it ~4).
    ratio = np.median(np.stack(chunked).var(axis=0, ddof=1) / np.stack(whole).var(axis=0, ddof=1))
    print(f"{mode}: median variance ratio chunks / whole = {ratio:.2f}")
    assert 0.5 < ratio < 2.0
