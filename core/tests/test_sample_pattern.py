"""Sample patterns (sample_sequence.h): the Sobol pattern's numbers, and what they do to renders.

The sequence must be (1) stratified: a pixel's first 2^m samples form a (0, m, 2)-net in each pair of
dimensions it covers, which is where its lower error comes from; (2) uniform sample by sample over the
pixels' randomisations, which is what keeps the estimator's expected value; (3) decorrelated between pairs,
or two decisions of one path would move together. Renders with it must agree in the mean with the
independent pattern, and be less noisy at the same samples.
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import chi_square_p_value, tile_means, welch_t
from render_helpers import make_settings, render_spec
from scenes import cornell_box
from scenes.spec import to_core

sequence = core._core.testing.sample_sequence
# The pairs the sequence covers (sample_sequence.h): the camera's two, then two per vertex for the first
# two vertices; later vertices draw independent numbers.
SEQUENCE_PAIRS = 2 + 2 * 2


def uniform_p(counts):
    counts = np.asarray(counts, dtype=np.float64).ravel()
    return chi_square_p_value(counts, np.full(counts.size, counts.sum() / counts.size))


def elementary_interval_counts(points, m, k):
    """Points per cell of the 2^k x 2^(m-k) grid."""
    cells = (np.floor(points[:, 0] * 2 ** k).astype(int) << (m - k)) + np.floor(points[:, 1] * 2 ** (m - k)).astype(int)
    return np.bincount(cells, minlength=2 ** m)


@pytest.mark.parametrize("m", [4, 7, 10])
@pytest.mark.parametrize("pixel", [0, 12345])
def test_first_power_of_two_samples_are_a_net_in_every_pair(m, pixel):
    x = sequence("sobol", 3, pixel, 0, 2 ** m, 4)
    for pair in range(SEQUENCE_PAIRS):
        points = x[:, 2 * pair:2 * pair + 2]
        for k in range(m + 1):
            counts = elementary_interval_counts(points, m, k)
            assert counts.min() == 1 and counts.max() == 1, f"pair {pair}: cells {2 ** k} x {2 ** (m - k)}"


def test_later_aligned_blocks_are_nets_too():
    """Samples 2^m j .. 2^m (j + 1) - 1 are a net as well: a render's later passes keep the stratification."""
    x = sequence("sobol", 0, 77, 3 * 64, 64, 1)
    for pair in range(2 + 2):
        for k in range(7):
            counts = elementary_interval_counts(x[:, 2 * pair:2 * pair + 2], 6, k)
            assert counts.max() == 1


def test_independent_pattern_is_not_a_net():
    """The net check has power: independent numbers fail it."""
    x = sequence("independent", 3, 0, 0, 2 ** 7, 1)
    assert elementary_interval_counts(x[:, :2], 7, 3).max() > 1


def test_each_sample_is_uniform_over_the_randomisations():
    """Sample 5 of 20000 pixels: each coordinate is uniform (chi-square, 32 bins), and so is a pair's
    2-D point and the joint of two pairs' first coordinates (16 x 16 bins). p > 1e-4 for each of the 6 * 2 + 6 + 5
    tests; a correct generator fails one with probability ~2e-3."""
    pixels = 20000
    rows = np.stack([sequence("sobol", 11, p, 5, 1, 2)[0] for p in range(pixels)])
    for d in range(2 * SEQUENCE_PAIRS):
        counts = np.bincount(np.minimum((rows[:, d] * 32).astype(int), 31), minlength=32)
        assert uniform_p(counts) > 1e-4, f"dimension {d}"
    for pair in range(SEQUENCE_PAIRS):
        h, _, _ = np.histogram2d(rows[:, 2 * pair], rows[:, 2 * pair + 1], bins=16, range=[[0, 1], [0, 1]])
        assert uniform_p(h) > 1e-4, f"pair {pair}"
    for pair in range(1, SEQUENCE_PAIRS):
        h, _, _ = np.histogram2d(rows[:, 0], rows[:, 2 * pair], bins=16, range=[[0, 1], [0, 1]])
        assert uniform_p(h) > 1e-4, f"pairs 0 and {pair}"


def test_pairs_of_one_pixel_are_decorrelated():
    """Within one pixel's 4096 samples, no two dimensions of different pairs correlate: for independent
    numbers each coefficient has standard error 1/64, so |r| < 5/64 (5 standard errors; 60 coefficients).
    A sequence whose pairs shared an index shuffle would have |r| near 1 between their first coordinates."""
    x = sequence("sobol", 1, 4242, 0, 4096, 2).astype(np.float64)
    r = np.corrcoef(x.T)
    for a in range(2 * SEQUENCE_PAIRS):
        for b in range(2 * SEQUENCE_PAIRS):
            if a // 2 != b // 2:
                assert abs(r[a, b]) < 5 / 64, f"dimensions {a} and {b}: r = {r[a, b]:.3f}"


def test_the_sequence_depends_on_seed_and_pixel_only():
    a = sequence("sobol", 2, 10, 0, 64, 3)
    np.testing.assert_array_equal(a, sequence("sobol", 2, 10, 0, 64, 3))
    assert not np.allclose(a, sequence("sobol", 3, 10, 0, 64, 3))
    assert not np.allclose(a, sequence("sobol", 2, 11, 0, 64, 3))
    # Sample indices past 2^32 do not repeat the first ones.
    assert not np.allclose(a, sequence("sobol", 2, 10, 2 ** 32, 64, 3))
    assert a.min() >= 0.0 and a.max() < 1.0


def test_pattern_is_validated():
    s = core.RenderSettings()
    assert s.sample_pattern == "independent"
    with pytest.raises(ValueError, match="sample_pattern"):
        s.sample_pattern = "halton"
    with pytest.raises(ValueError, match="pattern"):
        sequence("halton", 0, 0, 0, 1, 1)


# ---- Renders ----------------------------------------------------------------------------------------

SEEDS = range(12)


def tiles_per_seed(pattern, roulette, **settings):
    out = []
    for seed in SEEDS:
        image, stats = render_spec(cornell_box.build(), 64, 64, samples=16, seed=3000 + seed, roulette=roulette,
                                   max_depth=24, sample_pattern=pattern, **settings)
        assert stats["nonfinite_samples"] == 0
        out.append(image)
    return np.stack(out)


@pytest.mark.statistical
@pytest.mark.parametrize("roulette, settings", [("classic", {}), ("adrrs", {}), ("adrrs", {"guiding": True})],
                         ids=["classic", "adrrs", "adrrs_guiding"])
def test_patterns_agree_in_the_mean(roulette, settings):
    """Welch's t per 8x8 tile and channel over 12 + 12 seeds, |t| <= 5 (as test_modes_agree.py: under 1%
    for a correct estimator over 192 tests). ADRRS splits, so its later copies' independent numbers are
    covered too; with guiding, the guided directions."""
    sobol = tiles_per_seed("sobol", roulette, **settings)
    independent = tiles_per_seed("independent", roulette, **settings)
    t = welch_t(np.stack([tile_means(i, 8) for i in sobol]), np.stack([tile_means(i, 8) for i in independent]))
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"


@pytest.mark.statistical
@pytest.mark.parametrize("roulette", ["classic", "adrrs"])
def test_sobol_is_less_noisy_at_the_same_samples(roulette):
    """Per-pixel variance over 12 seeds at 16 samples per pixel, Sobol over independent, the median over the
    ~4000 pixels that have noise: measured 0.72 (classic; ADRRS 0.70), and 0.98 for the independent
    pattern against itself with other seeds. Each pixel's ratio is F(11, 11)-distributed when the variances are
    equal (median 1, density ~1.2 there), so the median of ~4000 independent pixels has a standard error of
    about 1 / (2 * 1.2 * 64) = 0.0065: 0.85 is over 20 of them below 1. The sum over the image falls much
    further (to ~0.1): its largest terms are the pixels on the lamp's edge, which the stratified pixel
    positions resolve."""
    sobol = tiles_per_seed("sobol", roulette)
    independent = tiles_per_seed("independent", roulette)
    v_sobol, v_independent = (x.var(axis=0, ddof=1).mean(axis=-1) for x in (sobol, independent))
    noisy = v_independent > 0  # not the pixels that see only the lamp, whose value is exact
    assert noisy.mean() > 0.9
    ratio = np.median(v_sobol[noisy] / v_independent[noisy])
    assert ratio < 0.85, f"median variance ratio {ratio:.3f}"


@pytest.mark.parametrize("roulette", ["classic", "adrrs"])
def test_sobol_renders_are_the_same_on_any_thread_count(roulette):
    scene, camera = to_core(cornell_box.build(), 48, 48)
    images = [core.render(scene, camera, make_settings(samples=8, seed=5, roulette=roulette, threads=t,
                                                       sample_pattern="sobol"))[0] for t in (1, 2, 3)]
    assert np.array_equal(images[0], images[1]) and np.array_equal(images[0], images[2])


@pytest.mark.statistical
def test_patterns_agree_on_the_diffuse_colour_pass():
    """The Diffuse Color pass (a mean over each pixel's samples of the first hit's albedo) has the same
    expectation under both patterns: image means over 40 seeds each, per channel within 4 standard errors of
    the difference (measured 0.8 of one in red). Sobol's positions are stratified, so its image mean varies
    7x less from seed to seed."""
    scene, camera = to_core(cornell_box.build(64, 64), 64, 64)

    def means(pattern):
        out = []
        for seed in range(40):
            session = core.RenderSession(scene, camera, make_settings(samples=64, seed=seed, sample_pattern=pattern,
                                                                      data_passes=["diffuse_color"]))
            session.start()
            session.wait()
            out.append(session.data_pass("diffuse_color").astype(np.float64).mean(axis=(0, 1)))
        return np.array(out)

    sobol, independent = means("sobol"), means("independent")
    se = np.sqrt(sobol.var(axis=0, ddof=1) / len(sobol) + independent.var(axis=0, ddof=1) / len(independent))
    difference = sobol.mean(axis=0) - independent.mean(axis=0)
    assert (np.abs(difference) <= 4 * se).all(), (difference, se)
