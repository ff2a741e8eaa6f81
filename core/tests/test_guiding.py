"""Path guiding (core/src/guiding_field.h): the directional tree's sampling routine against its own pdf
(chi-square), the pdf's integral, and renders with guiding agreeing in the mean with renders without it
in every roulette mode, also when the guide is deliberately wrong (guiding_poison mirrors it) - the
one-sample mixture with the BSDF keeps the estimator unbiased whatever was learned.

Statistics: the chi-square tests use 32 x 32 bins of the equal-area square and p >= 1e-3 (a correct
sampler fails one such test with probability 1e-3); the mean comparisons are Welch t per 8x8 tile over
12 seeds per estimator, |t| <= 5 as in test_modes_agree.py (probability under 1% over all tiles)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import chi_square_p_value, tile_means, welch_t
from render_helpers import make_settings, mean_and_standard_error, render_spec
from scenes import cornell_box, furnace, glossy_cornell, two_rooms
from scenes.spec import to_core

GRID = 512  # 2^9 cells per side: the trees below are at most 9 levels deep, so their pdf is constant per cell
BINS = 32
P_MIN = 1e-3


def grid_directions():
    c = (np.arange(GRID) + 0.5) / GRID
    u, v = np.meshgrid(c, c, indexing="ij")
    z = 2 * u - 1
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    phi = 2 * np.pi * v
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1).reshape(-1, 3).astype(np.float32)


def to_square(d):
    u = np.clip(0.5 * (d[:, 2] + 1), 0, 1 - 1e-7)
    v = np.arctan2(d[:, 1], d[:, 0]) / (2 * np.pi)
    return u, np.mod(v, 1.0)


def tree_records(field, n=40000, seed=11):
    """n records of `field` at random directions (the same records for a seed)."""
    dirs = np.random.default_rng(seed).normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return dirs.astype(np.float32), field(dirs).astype(np.float32)


def learned_tree(field, n=40000, samples=0, refinements=4, query=None, seed=11):
    """A tree learned from n records of `field` (tree_records), its samples and its pdf at `query`."""
    query = grid_directions() if query is None else np.asarray(query, np.float32)
    return core._core.testing.guiding_tree(*tree_records(field, n, seed), refinements=refinements,
                                           max_depth=9, samples=samples, seed=5, query=query)


def light_from_above(d):
    return np.exp(12.0 * (d @ np.array([0.3, 0.2, 0.93]) - 1.0)) + 0.002


def two_lights(d):
    return (np.exp(30.0 * (d @ np.array([1.0, 0.0, 0.0]) - 1.0)) +
            0.5 * np.exp(8.0 * (d @ np.array([0.0, -0.6, -0.8]) - 1.0)))


def test_square_map_is_the_equal_area_map():
    """The tracer's own atan2 (a polynomial, guiding_field.cpp) against float64: within 1e-7 of v (the
    float rounding of phi / 2 pi is 4e-8), on random directions and on the octant edges and axes, where
    a wrong branch would put whole eighths of the sphere elsewhere."""
    rng = np.random.default_rng(3)
    d = rng.normal(size=(200000, 3))
    edges = [(x, y, z) for x in (-1.0, -0.0, 0.0, 1.0) for y in (-1.0, -0.0, 0.0, 1.0) for z in (-0.5, 0.0, 0.5)]
    edges += [(a, b, 0.3) for a in (-1.0, 1.0) for b in (-1.0, 1.0)]  # the diagonals: |x| = |y|
    edges += [(1.0, s * 1e-7, 0.0) for s in (-1.0, 1.0)]  # either side of phi = 0
    d = np.concatenate([d, np.array(edges)])
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.where(length > 0, d / np.where(length > 0, length, 1), d).astype(np.float32)
    u, v = core._core.testing.guiding_square(d)
    ref_u, ref_v = to_square(d.astype(np.float64))
    assert np.abs(u - ref_u).max() < 1e-7
    dv = np.abs(v - ref_v)
    dv = np.minimum(dv, 1 - dv)  # v wraps at phi = 0
    dv[(d[:, 0] == 0) & (d[:, 1] == 0)] = 0  # the poles have no phi (float64 says pi for -0, -0)
    assert dv.max() < 1e-7, f"largest error {dv.max():.3g} at {d[dv.argmax()]}"


@pytest.mark.parametrize("field", [light_from_above, two_lights], ids=["one_light", "two_lights"])
def test_tree_samples_follow_its_pdf(field):
    n = 200000
    r = learned_tree(field, samples=n)
    assert r["usable"] and r["depth"] >= 4
    pdf = r["pdf"].reshape(GRID, GRID)
    # The pdf integrates to one (exactly, up to float rounding, on the grid its cells are aligned with).
    integral = pdf.sum() * 4 * math.pi / GRID ** 2
    assert integral == pytest.approx(1.0, abs=1e-4)
    # Expected counts per bin from the pdf; observed from the sampler.
    mass = pdf.reshape(BINS, GRID // BINS, BINS, GRID // BINS).sum(axis=(1, 3)) * 4 * math.pi / GRID ** 2
    u, v = to_square(r["samples"])
    counts, _, _ = np.histogram2d(u, v, bins=BINS, range=[[0, 1], [0, 1]])
    assert counts[mass == 0].sum() == 0  # never where the pdf is zero
    keep = mass * n >= 5
    assert chi_square_p_value(counts[keep], mass[keep] * n) >= P_MIN
    # The density sample() reports for its direction is the pdf there (up to the few directions that
    # float rounding moves across a cell edge on the way back to the square).
    at_samples = learned_tree(field, samples=0, query=r["samples"][:4000])  # the same records: the same tree
    close = np.isclose(at_samples["pdf"], r["sample_pdf"][:4000], rtol=1e-4)
    assert close.mean() > 0.999
    # It learned the field: most samples within 30 degrees of the light's direction.
    if field is light_from_above:
        axis = np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])
        assert (r["samples"] @ axis > math.cos(math.radians(30))).mean() > 0.6


def test_stratified_points_stay_stratified_through_the_tree():
    """The tracer hands sample() its direction pair, a Sobol pair under the Sobol pattern: a warp that
    cuts each cell in proportion to its quadrants keeps 2^16 such points spread as the pdf wants. Their
    chi-square statistic over the 32 x 32 bins expecting at least 5 points (420 of them here) is far
    below its expectation, the bins' count (standard deviation ~29): measured 12 against 398 for
    independent points through the same tree. (Both follow the pdf: the test above.)"""
    n = 1 << 16
    statistic = {}
    for stratified in (False, True):
        r = core._core.testing.guiding_tree(*tree_records(two_lights), refinements=4, max_depth=9, samples=n,
                                            seed=5, query=grid_directions(), stratified=stratified)
        pdf = r["pdf"].reshape(GRID, GRID)
        mass = pdf.reshape(BINS, GRID // BINS, BINS, GRID // BINS).sum(axis=(1, 3)) * 4 * math.pi / GRID ** 2
        u, v = to_square(r["samples"])
        counts, _, _ = np.histogram2d(u, v, bins=BINS, range=[[0, 1], [0, 1]])
        assert counts[mass == 0].sum() == 0
        keep = mass * n >= 5
        expected = mass[keep] * n
        statistic[stratified] = (((counts[keep] - expected) ** 2 / expected).sum(), keep.sum())
    (independent, bins), (stratified, _) = statistic[False], statistic[True]
    assert independent > 0.7 * bins, statistic
    assert stratified < 0.1 * bins, statistic


def test_an_empty_tree_is_not_used():
    r = learned_tree(lambda d: np.zeros(len(d)), samples=10)
    assert not r["usable"] and np.all(r["pdf"] == 0.0)


def seeds_tiles(spec, roulette, guiding, poison=False, seeds=range(12), samples=16, adjoint=False):
    out = []
    for seed in seeds:
        scene, camera = to_core(spec, 48, 48)
        settings = make_settings(samples=samples, seed=500 + seed, roulette=roulette, max_depth=16,
                                 guiding=guiding, guiding_poison=poison, training_fraction=0.25,
                                 guiding_adjoint=adjoint)
        image, stats = core.render(scene, camera, settings)
        assert stats["nonfinite_samples"] == 0
        if guiding:
            assert stats["guided_samples"] > 0, stats
        if adjoint:  # the guide's estimate really decided some windows
            assert stats["adrrs"]["guide_decisions"] > 0, stats["adrrs"]
        out.append(tile_means(image, 8))
    return np.stack(out)


SCENES = {"cornell_box": cornell_box.build, "glossy_cornell": glossy_cornell.build, "two_rooms": two_rooms.build}


@pytest.mark.statistical  # guiding's code runs on the sanitizer build in the furnace and variance tests
@pytest.mark.parametrize("scene", sorted(SCENES))
@pytest.mark.parametrize("roulette", ["classic", "adrrs"])
def test_guiding_keeps_the_mean(scene, roulette):
    spec = SCENES[scene]()
    plain = seeds_tiles(spec, "classic", False)
    guided = seeds_tiles(spec, roulette, True)
    t = welch_t(plain, guided)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"


# The sanitizer build runs a poisoned guide in the Cornell box (two rooms: 10 s there, the same code).
@pytest.mark.parametrize("scene", ["cornell_box", pytest.param("two_rooms", marks=pytest.mark.statistical)])
@pytest.mark.parametrize("adjoint", [pytest.param(False, id="cache_adjoint"),
                                     pytest.param(True, id="guide_adjoint", marks=pytest.mark.statistical)])
def test_a_wrong_guide_keeps_the_mean(scene, adjoint):
    """Mirrored, the guide sends rays away from the light and (guide_adjoint) its radiance estimates
    steer the weight window wrongly too: noisier, never biased."""
    spec = SCENES[scene]()
    plain = seeds_tiles(spec, "classic", False)
    poisoned = seeds_tiles(spec, "adrrs", True, poison=True, adjoint=adjoint)
    t = welch_t(plain, poisoned)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"


@pytest.mark.statistical
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_the_guide_fed_adjoint_keeps_the_mean(scene):
    """guiding_adjoint: the window's adjoint is the larger of the cache's and the guide's estimate."""
    spec = SCENES[scene]()
    plain = seeds_tiles(spec, "classic", False)
    fed = seeds_tiles(spec, "adrrs", True, adjoint=True)
    t = welch_t(plain, fed)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"


def test_the_guide_feeds_the_window_only_when_asked():
    scene, camera = to_core(two_rooms.build(), 32, 32)
    for adjoint in (False, True):
        settings = make_settings(samples=16, seed=3, roulette="adrrs", guiding=True, guiding_adjoint=adjoint)
        _, stats = core.render(scene, camera, settings)
        assert (stats["adrrs"]["guide_decisions"] > 0) == adjoint, stats["adrrs"]
    _, stats = core.render(scene, camera, make_settings(samples=16, seed=3, roulette="adrrs", guiding_adjoint=True))
    assert stats["adrrs"]["guide_decisions"] == 0  # no guide, nothing to feed


def test_guided_render_is_deterministic_across_thread_counts():
    scene, camera = to_core(two_rooms.build(), 32, 32)
    images = []
    for threads in (1, 2, 3):
        settings = make_settings(samples=16, seed=9, roulette="adrrs", guiding=True, threads=threads)
        image, stats = core.render(scene, camera, settings)
        assert stats["guided_samples"] > 0 and stats["guiding"]["leaves"] >= 1
        images.append(image)
    assert np.array_equal(images[0], images[1]) and np.array_equal(images[0], images[2])


def test_guiding_statistics_and_memory_are_reported():
    scene, camera = to_core(two_rooms.build(), 48, 48)
    _, stats = core.render(scene, camera, make_settings(samples=32, seed=1, roulette="classic", guiding=True))
    g = stats["guiding"]
    assert g["records"] > 0 and g["leaves"] >= 1 and 0 < g["bytes"] < 64 << 20
    assert stats["adrrs"]["training_samples"] > 0  # classic + guiding trains too
    _, plain = core.render(scene, camera, make_settings(samples=32, seed=1, roulette="classic"))
    assert plain["guiding"]["records"] == 0 and plain["guided_samples"] == 0


def test_a_window_width_change_reuses_the_learned_guide():
    """Persistent Data: a re-render that changes only the weight window reuses the training and the guide
    (it learns nothing more), and draws its samples after the ones the guide learned from."""
    scene, camera = to_core(two_rooms.build(), 32, 32)
    first = core.RenderSession(scene, camera, make_settings(samples=32, seed=2, roulette="adrrs", guiding=True))
    first.start()
    first.wait()
    prior = first.trained()
    assert prior is not None
    again = core.RenderSession(scene, camera, make_settings(samples=32, seed=2, roulette="adrrs", guiding=True,
                                                            window_width=2.0), prior=prior)
    again.start()
    again.wait()
    s1, s2 = first.stats(), again.stats()
    assert s2["reused_training"] and s2["guided_samples"] > 0
    assert s2["guiding"]["records"] == s1["guiding"]["records"]  # the same guide, not trained again
    assert s2["adrrs"]["training_samples"] == 0


@pytest.mark.parametrize("roulette", [pytest.param("none", marks=pytest.mark.long_paths), "classic", "adrrs"])
def test_furnace_stays_exact_with_guiding(roulette):
    """The analytic enclosure (scenes/furnace.py: radiance Le / (1 - a) everywhere), guided: 4 standard
    errors of the image mean (pixels are independent estimates; one channel, the furnace is grey, so the
    three channels are one estimate), and that error under 0.5%."""
    image, stats = render_spec(furnace.build(0.8), samples=64, roulette=roulette, max_depth=64, seed=2,
                               guiding=True)
    expected = furnace.expected_radiance(0.8)
    mean, se = mean_and_standard_error(image[..., 0])
    assert stats["nonfinite_samples"] == 0 and stats["guided_samples"] > 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se, (mean, expected, se)


@pytest.mark.statistical
def test_guiding_halves_the_variance_where_light_is_hard_to_find():
    """The learned guide finds the two rooms' gap: with one bounce past the primary hit (max_depth 2, no
    roulette, so only the scattering directions differ) the per-pixel variance, estimated from the
    difference of two independent renders, is under half of BSDF sampling's (0.40x when this was
    written; 1.7x with the guide mirrored). The bound 0.8 fails a guide that learns nothing useful (a
    wrong leaf lookup, a direction map that disagrees with the records, a cosine product on the wrong
    axis), while the estimate's own
    noise over 3072 pixels x 3 channels is a few percent."""
    scene, camera = to_core(two_rooms.build(), 64, 48)

    def variance(guiding):
        images = [core.render(scene, camera, make_settings(samples=256, seed=seed, max_depth=2, roulette="none",
                                                           guiding=guiding))[0][..., :3].astype(np.float64)
                  for seed in (1, 2)]
        mean = 0.5 * (images[0] + images[1])
        return float((((images[0] - images[1]) ** 2) / (mean ** 2 + 0.01)).mean() / 2)

    ratio = variance(True) / variance(False)
    assert ratio < 0.8, f"guided / unguided variance {ratio:.2f}"


@pytest.mark.statistical
def test_each_region_learns_how_much_to_trust_its_guide():
    """Each leaf side picks the mixing fraction (0 to 0.9) whose estimated second moment is least. In
    the furnace the light is the same from everywhere, cosine-weighted BSDF sampling is already ideal
    and the guide only adds noise: the regions learn to leave it (mean 0.004 when this was written);
    behind the two rooms' gap they keep it (0.26). Deterministic renders: the bounds have margins of
    several times the seed-to-seed spread (0.2 - 0.27 in the two rooms, under 0.01 in the furnace).
    The tracer draws with what was learned: the share of guided directions follows the fractions (0.03
    in the furnace, 0.33 in the two rooms when this was written; 0.49 in both when the lookups ignored
    the learned fractions and drew with the default 0.5)."""
    def learned(spec):
        scene, camera = to_core(spec, 48, 48)
        _, stats = core.render(scene, camera, make_settings(samples=64, seed=1, roulette="none", max_depth=16,
                                                            guiding=True))
        g = stats["guiding"]
        assert g["learned_fractions"] > 100, g
        return g["mean_fraction"], g["guided_share"]

    fraction, share = learned(furnace.build(albedo=0.8))
    assert fraction < 0.05 and share < 0.1
    fraction, share = learned(two_rooms.build())
    assert fraction > 0.15 and 0.15 < share < 0.45


@pytest.mark.parametrize("samples, fraction, learned", [(40, 0.5, 20), (96, 0.5, 48), (10, 0.3, 3)])
def test_the_guide_learns_for_its_share_of_the_samples(samples, fraction, learned):
    # Doubling passes would cross the share (40 spp: passes end at 1, 2, 4, 6 (training), 14, 30): the
    # pass that crosses it is cut there.
    scene, camera = to_core(two_rooms.build(), 16, 16)
    settings = make_settings(samples=samples, seed=4, roulette="adrrs", guiding=True, guiding_learn_fraction=fraction)
    session = core.RenderSession(scene, camera, settings)
    session.start()
    session.wait()
    stats = session.stats()
    assert stats["guiding"]["learning_samples"] == learned
    assert stats["samples_per_pixel"] == samples


def test_the_planned_training_passes_count_the_pass_the_guide_cuts():
    # The guide learns for 10 of 100 samples, training takes 30: the pass from 8 to 16 is cut at 10, so
    # training takes one pass more than the doubling schedule alone (the progress display shows
    # "Training k/n" with the planned n; after training it reports the passes that trained).
    scene, camera = to_core(two_rooms.build(), 64, 64)
    settings = make_settings(samples=100, seed=4, roulette="adrrs", guiding=True, guiding_learn_fraction=0.1,
                             training_fraction=0.3)
    session = core.RenderSession(scene, camera, settings)
    session.start()
    planned = session.stats()["adrrs"]["training_passes"]  # before training ends (the first pass alone is slower)
    session.wait()
    stats = session.stats()
    assert stats["guiding"]["learning_samples"] == 10 and stats["adrrs"]["training_samples"] == 30
    assert planned == stats["adrrs"]["training_passes"] == 7  # ends 1, 2, 4, 8, 10, 26, 30


def test_the_guides_learning_time_and_share_are_reported():
    scene, camera = to_core(two_rooms.build(), 32, 32)
    settings = make_settings(samples=32, seed=4, roulette="adrrs", guiding=True, guiding_learn_fraction=0.5)
    session = core.RenderSession(scene, camera, settings)
    session.start()
    session.wait()
    stats = session.stats()
    g = stats["guiding"]
    # Learning ends with the pass that reaches half the samples (passes of 1, 1, 2, 4, 8, 16 spp).
    assert g["learning_samples"] == 16 and 0 < g["learning_seconds"] <= stats["seconds"]
    assert g["guided_share"] == pytest.approx(stats["guided_samples"] / stats["scattered_directions"])
    assert 0.0 < g["guided_share"] < 0.9
    again = core.RenderSession(scene, camera, make_settings(samples=32, seed=4, roulette="adrrs", guiding=True,
                                                            guiding_learn_fraction=0.5, window_width=3.0),
                               prior=session.trained())
    again.start()
    again.wait()
    assert again.stats()["guiding"]["learning_seconds"] == 0.0  # reused: learned nothing here
