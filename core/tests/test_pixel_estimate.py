"""The pixel estimate I the learned modes decide against (pixel_estimate.h, RenderSession's
refresh_pixel_estimate): built from the training passes, then rebuilt from the whole image each time the
samples per pixel have grown by `pixel_estimate_refresh` (2 by default; 0 keeps the training passes' I).
What I is, is checked exactly: the image the render returns, its RGB mean box-filtered over 3x3 pixels
(clamped at the borders) plus pixel_estimate_floor x the image mean. That a rebuilt I keeps the mean is in
test_adrrs.py (test_rebuilding_the_pixel_estimate_every_pass_keeps_the_mean)."""
import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core

SIZE = 24


def render(prior=None, **settings):
    scene, camera = to_core(cornell_box.build(), SIZE, SIZE)
    base = dict(samples=64, roulette="adrrs", seed=3, max_depth=8, data_passes=["adrrs_pixel_estimate"])
    session = core.RenderSession(scene, camera, make_settings(**{**base, **settings}), prior=prior)
    session.start()
    session.wait()
    return session, scene, camera


def filtered(image, radius=1, relative_floor=0.05):
    """What pixel_estimate.cpp builds from an image: RGB mean, separable box filter, plus the floor."""
    lum = np.maximum(np.nan_to_num(image[..., :3].astype(np.float64).mean(axis=2)), 0.0)
    floor = max(relative_floor * lum.mean(), 1e-12)
    for axis in (1, 0):
        padded = np.moveaxis(lum, axis, 0)
        out = np.empty_like(padded)
        for i in range(padded.shape[0]):
            out[i] = padded[max(0, i - radius):i + radius + 1].mean(axis=0)
        lum = np.moveaxis(out, 0, axis)
    return lum + floor


@pytest.mark.parametrize("roulette", ["adrrs", "ears"])
def test_every_pass_rebuilds_the_estimate_from_the_whole_image(roulette):
    session, _, _ = render(roulette=roulette, pixel_estimate_refresh=1.0)
    stats = session.stats()
    assert stats["adrrs"]["pixel_estimate_samples"] == stats["samples_per_pixel"] == 64
    estimate = session.data_pass("adrrs_pixel_estimate")[..., 0]
    expected = filtered(session.image())
    np.testing.assert_allclose(estimate, expected, rtol=1e-5)


def test_without_refresh_the_estimate_stays_the_training_passes_own():
    session, _, _ = render(pixel_estimate_refresh=0.0)
    a = session.stats()["adrrs"]
    assert 0 < a["pixel_estimate_samples"] == a["training_samples"] < 64
    # The training passes' I is 10 samples' image, not the final one: far from that filtered exactly.
    estimate = session.data_pass("adrrs_pixel_estimate")[..., 0]
    assert np.abs(estimate / filtered(session.image()) - 1).max() > 0.05


def test_by_default_the_estimate_is_rebuilt_when_the_samples_double():
    """One sample per pass after training (t samples): I is rebuilt at 2t, 4t, 8t... samples per pixel, so
    the last rebuild is at the largest t x 2^m within the 64 samples."""
    assert core.RenderSettings().pixel_estimate_refresh == 2.0
    session, _, _ = render(max_pass_samples=1)
    a = session.stats()["adrrs"]
    t = a["training_samples"]
    assert 0 < t < 32 and a["pixel_estimate_samples"] == t * 2 ** int(np.floor(np.log2(64 / t)))


def test_a_render_reusing_training_counts_from_the_training_samples():
    """A re-render that reuses the training starts with its I (t samples) and an image of its own: the
    rebuilds come at 2t, 4t... of its own samples (one per pass here), not from its first pass on."""
    first, scene, camera = render(samples=32, max_pass_samples=1)
    trained = first.trained()
    t = trained.training_samples
    assert t > 0 and t & (t - 1), "a t that is not a power of two tells 2t, 4t... from 1, 2, 4..."
    settings = make_settings(samples=32, roulette="adrrs", seed=3, max_depth=8, max_pass_samples=1,
                             window_width=9.0, data_passes=["adrrs_pixel_estimate"])
    second = core.RenderSession(scene, camera, settings, prior=trained)
    second.start()
    second.wait()
    stats = second.stats()
    assert stats["reused_training"]
    assert stats["adrrs"]["pixel_estimate_samples"] == t * 2 ** int(np.floor(np.log2(32 / t)))


@pytest.mark.parametrize("value", [-1.0, 0.5, float("nan"), float("inf"), 2e6])
def test_a_refresh_factor_out_of_range_is_refused(value):
    with pytest.raises(ValueError, match="pixel_estimate_refresh"):
        render(pixel_estimate_refresh=value)
