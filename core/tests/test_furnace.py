"""Analytic enclosure: walls emitting Le with albedo a have radiance Le/(1-a) everywhere (see scenes/furnace.py).

Pixels are independent estimates of the same value, so their spread gives the standard error of the
image mean (of one channel: the furnace is grey, its three channels are one estimate, and counting them
as three would shrink the error by sqrt(3)); every check allows 4 standard errors and also requires
that error to be small (< 0.5% of the expected value) so a broken estimator cannot hide behind noise.
"""
import pytest

from render_helpers import mean_and_standard_error, render_spec
from scenes import furnace


@pytest.mark.parametrize("albedo,max_depth", [(0.5, 0), (0.5, 1), (0.5, 5), (0.8, 3)])
def test_truncated_sum_without_roulette(albedo, max_depth):
    image, stats = render_spec(furnace.build(albedo), samples=64, roulette="none", max_depth=max_depth, seed=1)
    expected = furnace.expected_radiance(albedo, max_depth=max_depth)
    mean, se = mean_and_standard_error(image[..., 0])
    assert stats["nonfinite_samples"] == 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se + 1e-6 * expected, (mean, expected, se)


@pytest.mark.parametrize("roulette", [pytest.param("none", marks=pytest.mark.long_paths), "classic"])
@pytest.mark.parametrize("albedo", [0.3, 0.8])
def test_infinite_sum(roulette, albedo):
    # a^65 is below 1e-6 for these albedos: the depth cap is invisible at this precision.
    image, stats = render_spec(furnace.build(albedo), samples=64, roulette=roulette, max_depth=64, seed=2)
    expected = furnace.expected_radiance(albedo)
    mean, se = mean_and_standard_error(image[..., 0])
    assert stats["nonfinite_samples"] == 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se, (mean, expected, se)


def test_classic_roulette_shortens_paths():
    _, none_stats = render_spec(furnace.build(0.8), samples=16, roulette="none", max_depth=64, seed=3)
    _, rr_stats = render_spec(furnace.build(0.8), samples=16, roulette="classic", max_depth=64, seed=3)
    # Without roulette every path runs 64 scatterings; with it the mean length is a few times 1/(1-a).
    assert rr_stats["rays"] < 0.5 * none_stats["rays"]


@pytest.mark.parametrize("size", [1e-3, 1.0, 1e4])
def test_furnace_at_scene_scales(size):
    image, _ = render_spec(furnace.build(0.5, size=size), samples=32, roulette="none", max_depth=4, seed=4)
    expected = furnace.expected_radiance(0.5, max_depth=4)
    mean, se = mean_and_standard_error(image[..., 0])
    assert abs(mean - expected) <= 4 * se, (size, mean, expected, se)
