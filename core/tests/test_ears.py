"""EARS (efficiency-aware roulette and splitting): the splitting rule and the image statistics against
their formulas, unbiased on every benchmark scene with any settings or cache content, deterministic.

The statistical comparisons are test_adrrs.py's: Welch's t on per-seed means of 16x16 tiles, 20 seeds
per estimator, |t| <= 4 against the roulette-free and the classic references (shared with test_adrrs.py,
which states the false-alarm rate); a real bias moves tiles by tens of standard errors.
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core._core import testing
from render_helpers import make_settings, mean_and_standard_error, render_spec
from scenes import cornell_box, furnace, two_rooms
from scenes.spec import to_core
from test_adrrs import DEFAULTS, MAX_DEPTH, SCENES, assert_agrees, tiles


# ---- The rule: q = sqrt(mean_c(nu_c^2 M_c)) / I * F, from the variance when both split -----------------

def expected_factor(nu, pixel, moment, variance, image_factor, min_survival, max_split):
    nu, moment, variance = (np.asarray(v, np.float64) for v in (nu, moment, variance))
    from_moment = np.sqrt(np.mean(nu * nu * moment)) / pixel * image_factor
    from_variance = np.sqrt(np.mean(nu * nu * variance)) / pixel * image_factor
    q = from_moment if from_moment <= 1 else (from_variance if from_variance >= 1 else 1.0)
    return float(np.clip(q, min_survival, max_split))


def test_the_rule_is_the_efficiency_optimum(rng):
    for _ in range(2000):
        nu = tuple(float(x) for x in rng.lognormal(0, 1.5, 3))
        moment = tuple(float(x) for x in rng.lognormal(0, 2, 3))
        variance = tuple(float(m * u) for m, u in zip(moment, rng.uniform(0, 1, 3)))  # Var <= E[X^2]
        pixel, image_factor = float(rng.lognormal(0, 1)), float(rng.lognormal(0, 1))
        kind, q, capped = testing.ears_decision(nu, pixel, moment, variance, image_factor, 0.05, 8.0)
        want = expected_factor(nu, pixel, moment, variance, image_factor, 0.05, 8.0)
        assert q == pytest.approx(want, rel=1e-5)
        assert kind == ("roulette" if q < 1 else "split" if q > 1 else "pass")
        assert capped == (want in (0.05, 8.0))


def test_the_rule_splits_only_where_the_variance_agrees():
    # Second moment 4 (asks for q = 2), variance 0.25 (asks for q = 0.5): splitting would copy a
    # contribution that barely varies, so the path passes.
    assert testing.ears_decision((1, 1, 1), 1.0, (4, 4, 4), (0.25, 0.25, 0.25), 1.0, 0.05, 8.0) == ("pass", 1.0, False)
    kind, q, _ = testing.ears_decision((1, 1, 1), 1.0, (16, 16, 16), (9, 9, 9), 1.0, 0.05, 8.0)
    assert (kind, q) == ("split", pytest.approx(3.0))
    kind, q, capped = testing.ears_decision((0.01, 0.01, 0.01), 1.0, (1, 1, 1), (1, 1, 1), 1.0, 0.05, 8.0)
    assert (kind, q, capped) == ("roulette", pytest.approx(0.05), True)
    # No light seen (second moment zero) or not finite: no decision (the tracer falls back to classic
    # roulette).
    assert np.isnan(testing.ears_decision((1, 1, 1), 1.0, (0, 0, 0), (0, 0, 0), 1.0, 0.05, 8.0)[1])
    assert np.isnan(testing.ears_decision((1, 1, 1), 1.0, (np.inf,) * 3, (1, 1, 1), 1.0, 0.05, 8.0)[1])
    assert np.isnan(testing.ears_decision((1, 1, 1), 1.0, (np.nan,) * 3, (1, 1, 1), 1.0, 0.05, 8.0)[1])


def test_image_statistics_are_the_mean_relative_error_without_the_worst_pixels(rng):
    pixels, per_pixel = 4000, 3
    estimate = rng.lognormal(0, 1, pixels).astype(np.float32)
    index = np.repeat(np.arange(pixels), per_pixel)
    values = estimate[index] * rng.lognormal(0, 1, index.size)
    costs = rng.uniform(1, 20, index.size)
    order = rng.permutation(index.size)  # the order samples arrive in does not matter
    got = testing.image_statistics(index[order], values[order], costs[order], estimate)
    e = ((values - estimate[index]) / estimate[index]) ** 2
    error = e.reshape(pixels, per_pixel).mean(axis=1)
    cost = costs.reshape(pixels, per_pixel).mean(axis=1)
    outliers = max(10, int(np.ceil(0.001 * pixels)))
    keep = np.ones(pixels, bool)
    keep[np.argsort(error)[-outliers:]] = False
    assert got["valid"]
    assert got["relative_variance"] == pytest.approx(error[keep].mean(), rel=1e-6)
    assert got["cost"] == pytest.approx(cost[keep].mean(), rel=1e-9)
    assert got["ears_factor"] == pytest.approx(np.sqrt(cost[keep].mean() / error[keep].mean()), rel=1e-6)
    # Fewer pixels with samples than outliers: unknown, so no EARS decisions.
    few = testing.image_statistics(np.arange(5), values[:5], costs[:5], estimate)
    assert not few["valid"] and np.isnan(few["ears_factor"])


# ---- Renders ---------------------------------------------------------------------------------------

CONFIGS = {"defaults": {}, "one_cell": {"cache_resolution": 1},
           "extremes": {"cache_resolution": 128, "max_split": 50.0, "min_survival": 0.01, "cache_min_samples": 2}}


@pytest.mark.statistical
@pytest.mark.parametrize("scene_name,config", [
    # The two rooms' variants (10-12 s each) only in `build.py test --full`: the boxes cover their paths.
    pytest.param(s, CONFIGS[c], id=f"{c}-{s}", marks=[pytest.mark.full] if s == "two_rooms" and c != "defaults" else [])
    for s in sorted(SCENES) for c in CONFIGS])
def test_unbiased_on_every_bench_scene(scene_name, config):
    candidate, stats = tiles(scene_name, roulette="ears", **config)
    a = stats["adrrs"]
    assert a["decisions"] > 0 and a["ears_image_factor"] > 0, "EARS must actually decide"
    assert_agrees(scene_name, candidate, f"ears {config}")


POISONS = [("zero", 1.0), ("scale", 100.0), ("scale", 0.01), ("nan", 1.0), ("inf", 1.0)]
# What keeps each poisoned render within what 20 seeds can judge (the factor is x100 or x0.01):
# - x100 splits every vertex from the primary hit on to the tree cap: 1000 copies per camera sample took
#   534 s on the Cornell box (a cap of 50 still 70 s); a cap of 8 tests the same path (split, cap,
#   reweight) in seconds.
# - x0.01 roulettes every vertex to the survival floor. At the default 5% the estimator stays unbiased,
#   but light after k bounces then rides on 0.05^k-rare paths of weight 20^k, which 20 seeds cannot
#   average: on the glossy box the image-mean ratio to the reference climbed 0.945, 0.949, 0.975 over 20,
#   80, 320 seeds (a heavy tail filling in, not a bias); at 25% the two rooms still read |t| = 4.25. A 50%
#   floor tests the same path (survival cap, kill, reweight).
POISON_SETTINGS = {("scale", 100.0): {"max_tree_copies": 8}, ("scale", 0.01): {"min_survival": 0.5}}


@pytest.mark.statistical
@pytest.mark.parametrize("scene_name,poison,scale", [
    pytest.param(s, p, k, marks=[pytest.mark.full] if s == "two_rooms" else [])
    for s in sorted(SCENES) for p, k in POISONS])
def test_poisoned_cache_is_unbiased_and_finite(scene_name, poison, scale):
    """A cache whose second moments say zero, NaN or Inf (never decides: classic roulette instead), or
    are 100x too large or too small (splits or roulettes everything to the caps)."""
    extra = POISON_SETTINGS.get((poison, scale), {})
    candidate, stats = tiles(scene_name, roulette="ears", cache_poison=poison, cache_poison_scale=scale, **extra)
    a = stats["adrrs"]
    if poison in ("zero", "nan", "inf"):
        assert a["decisions"] == 0 and a["fallbacks"] > 0
    elif scale < 1:
        assert a["survival_cap_hits"] > 0 and a["window_kills"] > 0
        assert a["min_survival_probability"] >= extra["min_survival"] - 1e-7
    else:
        assert a["split_events"] > 0 and a["tree_cap_hits"] > 0 and a["max_split_factor"] <= DEFAULTS.max_split
        assert a["largest_tree"] <= extra["max_tree_copies"] + 1
    assert_agrees(scene_name, candidate, f"ears with a cache poisoned by {poison} x{scale}")


@pytest.mark.statistical
def test_furnace():
    """The analytic enclosure (radiance Le / (1 - a) everywhere): 4 standard errors of the image mean, and
    that error under 0.5%."""
    image, stats = render_spec(furnace.build(0.8), samples=128, roulette="ears", max_depth=64, seed=3)
    expected = furnace.expected_radiance(0.8)
    mean, se = mean_and_standard_error(image[..., 0])
    a = stats["adrrs"]
    assert a["decisions"] > 0 and stats["nonfinite_samples"] == 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se, (mean, expected, se)


def test_training_learns_the_image_and_decisions_follow():
    # An 8-cell cache: at 32 x 32 pixels a finer one's finest cells are all too sparse to be reliable.
    _, stats = render_spec(cornell_box.build(32, 32), samples=32, roulette="ears", max_depth=MAX_DEPTH, seed=5,
                           cache_resolution=8)
    a = stats["adrrs"]
    assert a["training_samples"] >= 2 and a["training_passes"] >= 2
    assert a["image_relative_variance"] > 0 and a["image_cost"] > 1  # a camera ray at least
    assert 0.3 < a["cache_reliable_share"] <= 1  # of the entries EARS can decide with
    assert a["ears_image_factor"] == pytest.approx(np.sqrt(a["image_cost"] / a["image_relative_variance"]),
                                                   rel=1e-6)
    assert a["decisions"] > 0 and a["split_events"] > 0 and a["window_roulettes"] > 0
    floor = make_settings(roulette="ears").survival_floor
    assert a["max_split_factor"] <= DEFAULTS.max_split and a["min_survival_probability"] >= floor - 1e-7


def test_the_survival_floor_is_each_modes_own_unless_set():
    """min_survival 0 (the default) means the mode's own floor: 0.05 for adrrs, 0.25 for ears
    (render_settings.h says why); any other value is used as it is, and a render keeps to it."""
    assert DEFAULTS.min_survival == 0
    assert make_settings(roulette="adrrs").survival_floor == pytest.approx(0.05)
    assert make_settings(roulette="ears").survival_floor == pytest.approx(0.25)
    assert make_settings(roulette="ears", min_survival=0.01).survival_floor == pytest.approx(0.01)
    _, stats = render_spec(two_rooms.build(32, 24), samples=16, roulette="ears", max_depth=MAX_DEPTH, seed=3)
    a = stats["adrrs"]
    assert a["survival_cap_hits"] > 0 and a["min_survival_probability"] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="min_survival"):
        render_spec(cornell_box.build(4, 4), samples=1, min_survival=-0.1)


def test_a_cell_whose_mean_is_uncertain_takes_its_efficiency_from_a_coarser_level():
    """EARS's second moment is used only where the same samples' mean is reliable (relative standard
    error <= cache_max_relative_error, as ADRRS's): a cell where 4 samples in 200 carry all its light
    defers to the coarser level, which pooled its neighbour's calm samples too. A calm cell answers itself."""
    rng = np.random.default_rng(4)
    n, cost = 200, 2.0
    # Resolution 4 over [0, 1]^3: cells 0.25 wide; the next level is one cell over everything.
    calm_points = np.column_stack([rng.uniform(0.05, 0.2, n), rng.uniform(0.05, 0.2, n), np.full(n, 0.1)])
    spiky_points = calm_points + [0.5, 0.0, 0.0]
    calm_values = rng.uniform(0.9, 1.1, n)
    spiky_values = np.zeros(n)
    spiky_values[::50] = 25.0  # mean 0.5, relative standard error 0.49
    points = np.vstack([calm_points, spiky_points]).astype(np.float32)
    values = np.repeat(np.concatenate([calm_values, spiky_values])[:, None], 3, axis=1).astype(np.float32)
    costs = np.full(2 * n, cost, np.float32)
    queries = np.array([[0.1, 0.1, 0.1], [0.6, 0.1, 0.1]], np.float32)
    r = testing.radiance_cache_lookup(points, values, costs, queries, extent=1.0, resolution=4)
    assert list(r["efficiency_reliable"]) == [1, 1] and list(r["reliable"]) == [1, 1]
    assert list(r["efficiency_level"]) == [0, 1] and list(r["level"]) == [0, 1]
    v = values[:, 0].astype(np.float64)
    np.testing.assert_allclose(r["moment_per_cost"][0], np.mean(v[:n] ** 2) / cost, rtol=1e-4)
    np.testing.assert_allclose(r["moment_per_cost"][1], np.mean(v ** 2) / cost, rtol=1e-4)  # the pooled cell's


def test_an_image_too_small_to_measure_gives_classic_roulette():
    """3 x 3 pixels are fewer than the outliers left out: the image's variance is unknown, so every vertex
    takes classic roulette (no decisions; the image still fine)."""
    image, stats = render_spec(cornell_box.build(3, 3), samples=16, roulette="ears", max_depth=MAX_DEPTH, seed=5)
    a = stats["adrrs"]
    assert a["decisions"] == 0 and a["ears_image_factor"] == 0 and np.isfinite(image).all()
    assert stats["rouletted"] > 0


def test_ears_is_deterministic_for_any_thread_count():
    scene, camera = to_core(two_rooms.build(40, 32))
    runs = []
    for threads in (1, 2, 3):
        image, stats = core.render(scene, camera, make_settings(samples=24, roulette="ears", threads=threads, seed=9,
                                                                max_depth=MAX_DEPTH))
        runs.append((image, stats["rays"], stats["adrrs"]["ears_image_factor"], stats["adrrs"]["decisions"]))
    for other in runs[1:]:
        assert np.array_equal(runs[0][0], other[0])
        assert runs[0][1:] == other[1:]


def test_a_rerender_with_other_caps_reuses_the_training():
    """min_survival and max_split only bound the factor: a render changing them reuses the cache and the
    image statistics (no training passes), and decides the same way within the new caps."""
    scene, camera = to_core(cornell_box.build(24, 24))
    first = core.RenderSession(scene, camera, make_settings(samples=16, seed=2, roulette="ears", max_depth=MAX_DEPTH))
    first.start()
    first.wait()
    again = core.RenderSession(scene, camera, make_settings(samples=16, seed=2, roulette="ears", max_depth=MAX_DEPTH,
                                                            max_split=2.0), first.trained())
    again.start()
    again.wait()
    s1, s2 = first.stats()["adrrs"], again.stats()["adrrs"]
    assert again.stats()["reused_training"] and s2["training_samples"] == 0
    assert s2["ears_image_factor"] == s1["ears_image_factor"] and s2["decisions"] > 0
    assert s2["max_split_factor"] <= 2.0
