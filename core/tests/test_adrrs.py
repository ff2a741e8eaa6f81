"""ADRRS: unbiased for any window width, cache resolution or cache content; bounded work; measured.

Statistical comparisons use Welch's t on the per-seed means of 16x16-pixel tiles (per channel). With 20
seeds per estimator (~38 degrees of freedom) |t| > 4 has probability ~3e-4 per test; the ~600 tests in
this file then raise a false alarm with probability ~15% over all configurations together, but seeds are
fixed so the outcome is reproducible, and a real bias (e.g. survivors not reweighted) moves tiles by tens
of standard errors. The roulette-free and classic references share the depth cap, so all estimators
target the same truncated image.
"""
import time

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core._core import testing
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings, mean_and_standard_error, render_spec
from scenes import cornell_box, furnace, glossy_cornell, two_rooms
from scenes.spec import look_at, to_core

SEEDS = 20
MAX_DEPTH = 24
TILE = 16
# glossy_cornell: GGX glossy, smooth glass (delta lobes: classic roulette there) and a Principled plastic.
SCENES = {"cornell_box": (cornell_box, 32, 32), "two_rooms": (two_rooms, 48, 32),
          "glossy_cornell": (glossy_cornell, 32, 32)}
DEFAULTS = core.RenderSettings()


def tiles(scene_name, samples=32, seeds=SEEDS, **settings):
    module, w, h = SCENES[scene_name]
    out = []
    for seed in range(seeds):
        image, stats = render_spec(module.build(w, h), samples=samples, seed=7919 * seed + 1, max_depth=MAX_DEPTH,
                                   **settings)
        assert stats["nonfinite_samples"] == 0 and np.isfinite(image).all()
        out.append(tile_means(image, TILE))
    return np.stack(out), stats


_references = {}


def reference(scene_name, roulette):
    if (scene_name, roulette) not in _references:
        _references[scene_name, roulette] = tiles(scene_name, roulette=roulette)[0]
    return _references[scene_name, roulette]


def assert_agrees(scene_name, candidate, label):
    for mode in ("none", "classic"):
        t = welch_t(candidate, reference(scene_name, mode))
        worst = np.abs(t).max()
        assert worst <= 4.0, f"{label} vs {mode} on {scene_name}: max |t| = {worst:.2f}"


# The two rooms, the slowest scene (10-25 s a case), keeps its middle case (width 5, resolution 16) in the
# default run, the Cornell boxes every width x resolution; its other eight run with --full (the CI's 30
# minutes).
WINDOW_CASES = [pytest.param(s, r, w, marks=[pytest.mark.full] if s == "two_rooms" and (w, r) != (5.0, 16) else [])
                for s in sorted(SCENES) for r in (1, 16, 128) for w in (1.5, 5.0, 50.0)]


@pytest.mark.statistical
@pytest.mark.parametrize("scene_name,resolution,width", WINDOW_CASES)
def test_unbiased_for_any_window_and_resolution(scene_name, resolution, width):
    candidate, stats = tiles(scene_name, roulette="adrrs", window_width=width, cache_resolution=resolution)
    a = stats["adrrs"]
    assert a["decisions"] > 0, "the adjoint must actually decide"
    assert_agrees(scene_name, candidate, f"adrrs(s={width}, res={resolution})")


@pytest.mark.statistical
def test_directional_bins_stay_unbiased():
    """The glossy box (its glossy and plastic surfaces binned by direction, its diffuse walls sharing one
    bin) with 64 bins; the other glossy-box cases here have the automatic 16."""
    candidate, stats = tiles("glossy_cornell", roulette="adrrs", cache_directions=64)
    _, one_bin = tiles("glossy_cornell", seeds=1, roulette="adrrs", cache_directions=1)
    assert stats["adrrs"]["cache_cells"] > one_bin["adrrs"]["cache_cells"]
    assert_agrees("glossy_cornell", candidate, "adrrs with 64 directional bins")


@pytest.mark.statistical
@pytest.mark.parametrize("roulette", ["adrrs", "ears"])
def test_rebuilding_the_pixel_estimate_every_pass_keeps_the_mean(roulette):
    """I rebuilt from the image after every pass (pixel_estimate_refresh = 1, the most rebuilds): each
    pass decides with what earlier passes rendered, never with the paths it decides on."""
    candidate, stats = tiles("cornell_box", roulette=roulette, pixel_estimate_refresh=1.0)
    assert stats["adrrs"]["decisions"] > 0 and stats["adrrs"]["pixel_estimate_samples"] == 32
    assert_agrees("cornell_box", candidate, f"{roulette} with I rebuilt every pass")


def test_delta_vertices_take_classic_roulette_and_the_rest_decide():
    """Smooth glass has only delta lobes: the cache cannot say where one exact direction leads, so those
    vertices fall back to classic roulette (counted); glossy and diffuse vertices still decide."""
    image, stats = render_spec(glossy_cornell.build(32, 32), samples=16, roulette="adrrs", max_depth=MAX_DEPTH, seed=5)
    a = stats["adrrs"]
    assert a["delta_vertices"] > 0 and a["decisions"] > 1000
    assert stats["nonfinite_samples"] == 0 and np.isfinite(image).all()
    _, diffuse_only = render_spec(cornell_box.build(32, 32), samples=16, roulette="adrrs", max_depth=MAX_DEPTH, seed=5)
    assert diffuse_only["adrrs"]["delta_vertices"] == 0


@pytest.mark.statistical
@pytest.mark.parametrize("width", [1.5, 5.0, 50.0])
def test_furnace(width):
    image, stats = render_spec(furnace.build(0.8), samples=128, roulette="adrrs", window_width=width,
                               max_depth=64, seed=3)
    expected = furnace.expected_radiance(0.8)  # 0.8^65 < 1e-6: the cap is invisible
    mean, se = mean_and_standard_error(image[..., :3])
    assert stats["adrrs"]["decisions"] > 0 and stats["nonfinite_samples"] == 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se, (mean, expected, se)


POISONS = [("zero", 1.0), ("scale", 100.0), ("scale", 0.01), ("nan", 1.0), ("inf", 1.0)]
# x100 on the two rooms splits nearly every path to its tree cap: 200 s alone, so only in `build.py test
# --full` (the Cornell boxes cover the same code path in seconds).
SLOW_POISONS = {("two_rooms", "scale", 100.0)}
# x0.01 roulettes every decided vertex to the survival floor. At the default 5% the estimator stays
# unbiased, but light after k bounces rides on 0.05^k-rare paths of weight 20^k: the 20 seeds' tile means
# are skewed far from the normal the t-test assumes (the Cornell box at cache resolution 16 read |t| = 4.56
# on these seeds, at most 1.23 on 60 others, mean ratio 1.003). A 50% floor tests the same path (survival
# cap, kill, reweight) with weights of at most 2 per vertex, as test_ears.py does.
POISON_SETTINGS = {("scale", 0.01): {"min_survival": 0.5}}


@pytest.mark.statistical
@pytest.mark.parametrize("scene_name,poison,scale", [
    pytest.param(s, p, k, marks=[pytest.mark.full] if (s, p, k) in SLOW_POISONS else [])
    for s in sorted(SCENES) for p, k in POISONS])
def test_poisoned_cache_is_unbiased_and_finite(scene_name, poison, scale):
    extra = POISON_SETTINGS.get((poison, scale), {})
    candidate, stats = tiles(scene_name, roulette="adrrs", cache_poison=poison, cache_poison_scale=scale, **extra)
    a = stats["adrrs"]
    if poison in ("zero", "nan", "inf"):
        # An entry saying 0, NaN or Inf never decides (killing paths because the cache says zero is bias).
        assert a["decisions"] == 0 and a["fallbacks"] > 0
    elif scale > 1:
        assert a["split_events"] > 0 and a["max_split_factor"] <= DEFAULTS.max_split
    else:
        assert a["window_kills"] > 0 and a["min_survival_probability"] >= extra["min_survival"] - 1e-7
    assert_agrees(scene_name, candidate, f"adrrs with a cache poisoned by {poison} x{scale}")


def render_two_rooms(camera_matrix=None, border=None, samples=64, **settings):
    spec = two_rooms.build(64, 48)
    if camera_matrix is not None:
        spec.camera.matrix = camera_matrix
    scene, camera = to_core(spec)
    if border:
        camera.border = border
    return core.render(scene, camera, make_settings(samples=samples, roulette="adrrs", max_depth=MAX_DEPTH, seed=5,
                                                    **settings))


@pytest.mark.parametrize("poison", ["zero", "scale", "nan", "inf"])
def test_poisoned_caches_render_finite(poison):
    """The poisoned-cache code paths on a small image (what the sanitizer build runs of the above)."""
    scene, camera = to_core(two_rooms.build(), 24, 18)
    image, stats = core.render(scene, camera, make_settings(samples=24, roulette="adrrs", cache_poison=poison,
                                                            cache_poison_scale=100.0, seed=5))
    assert np.isfinite(image).all() and stats["nonfinite_samples"] == 0
    assert stats["adrrs"]["training_samples"] >= 1


def test_window_splits_towards_light_and_roulettes_towards_dark():
    # Looking into the dim room: paths that reach the lamp's room carry far more than the dim pixels'
    # value and are split.
    _, dim = render_two_rooms()
    assert dim["adrrs"]["split_events"] > 0 and dim["adrrs"]["split_copies"] >= dim["adrrs"]["split_events"]
    # Looking at the lamp-lit floor of the bright room: paths that wander into the dim room bring back
    # little compared with those bright pixels and are rouletted.
    _, bright = render_two_rooms(camera_matrix=look_at((-1.9, -0.9, 1.5), (-1.0, 0.2, 0.0)))
    assert bright["adrrs"]["window_kills"] > 0
    for stats in (dim, bright):
        a = stats["adrrs"]
        assert a["max_survival_probability"] < 1.0  # roulette only below the window
        assert a["min_survival_probability"] >= DEFAULTS.survival_floor - 1e-7
        assert a["max_split_factor"] <= DEFAULTS.max_split
        assert a["largest_tree"] <= DEFAULTS.max_tree_copies + 1


def test_caps_bound_the_work_and_are_counted():
    # 16 samples: a cache poisoned x1e4 asks every decision to split, so each cap is met within the first
    # decided pass (64 samples took 66 s of the sanitizer stage for the same assertions).
    _, stats = render_two_rooms(samples=16, max_split=2.0, max_tree_copies=3, min_survival=0.5,
                                cache_poison="scale", cache_poison_scale=1e4)
    a = stats["adrrs"]
    assert a["split_cap_hits"] > 0 and a["tree_cap_hits"] > 0
    assert a["max_split_factor"] <= 2.0 and a["largest_tree"] <= 3 + 1
    _, low = render_two_rooms(samples=16, min_survival=0.5, cache_poison="scale", cache_poison_scale=1e-4)
    assert low["adrrs"]["survival_cap_hits"] > 0 and low["adrrs"]["min_survival_probability"] >= 0.5 - 1e-7


@pytest.mark.parametrize("field,value", [("window_width", 1.0001), ("window_width", 1e6), ("cache_resolution", 1),
                                         ("cache_resolution", 1024)])
def test_extreme_settings_finish_in_bounded_time_and_memory(field, value):
    """Bounds: at most 20x the time of a classic render of the same frame plus 5 s, a cache under 128 MiB,
    path trees within the cap."""
    t0 = time.monotonic()
    scene, camera = to_core(two_rooms.build(64, 48))
    _, classic = core.render(scene, camera, make_settings(samples=64, roulette="classic", max_depth=MAX_DEPTH, seed=5))
    image, stats = render_two_rooms(**{field: value})
    assert np.isfinite(image).all() and stats["nonfinite_samples"] == 0
    assert stats["seconds"] <= 20 * classic["seconds"] + 5.0, (stats["seconds"], classic["seconds"])
    assert stats["adrrs"]["cache_bytes"] < 128 * 2 ** 20
    assert stats["adrrs"]["largest_tree"] <= DEFAULTS.max_tree_copies + 1
    assert time.monotonic() - t0 < 60


def test_training_counts_in_the_image_and_statistics_are_reported():
    image, stats = render_two_rooms(samples=40, training_fraction=0.25)
    a = stats["adrrs"]
    assert stats["samples_per_pixel"] == 40 and a["training_samples"] == 10
    for key in ("training_seconds", "cache_cells", "cache_bytes", "cache_reliable_share", "split_events",
                "split_copies", "largest_tree", "survival_cap_hits", "split_cap_hits", "tree_cap_hits", "fallbacks"):
        assert key in a
    assert 0 < a["training_seconds"] <= stats["seconds"]
    assert a["cache_cells"] > 0 and a["cache_bytes"] > 0 and 0 < a["cache_reliable_share"] <= 1
    assert stats["rouletted"] > 0


def test_cache_memory_follows_the_visited_surface():
    """A hashed grid stores visited cells only: at resolution 1024 a dense grid over the two rooms' bounds
    would hold 1024 x 512 x 512 cells; the cache holds at most one cell per training sample per level."""
    _, stats = render_two_rooms(samples=16, cache_resolution=1024)
    a = stats["adrrs"]
    assert a["cache_cells"] < 64 * 48 * a["training_samples"] * MAX_DEPTH * a["cache_levels"]
    assert a["cache_cells"] < 1024 * 512 * 512 / 100


def test_cache_memory_cap_is_honoured():
    image, stats = render_two_rooms(samples=32, cache_resolution=1024, cache_max_megabytes=1.0)
    a = stats["adrrs"]
    assert a["cache_bytes"] <= 1.25 * 2 ** 20 and a["cache_cells_dropped"] > 0
    assert np.isfinite(image).all() and a["decisions"] > 0


def test_cache_debug_image_shows_what_was_learned():
    scene, camera = to_core(two_rooms.build(64, 48))
    session = core.RenderSession(scene, camera, make_settings(samples=32, roulette="adrrs", max_depth=MAX_DEPTH))
    session.start()
    session.wait()
    view = session.cache_image()
    assert view.shape == (48, 64, 4) and np.isfinite(view).all()
    assert view[..., :3].max() > 0 and (view[..., 3] == 1).mean() > 0.5
    # Not an adrrs render: nothing learned.
    plain = core.RenderSession(scene, camera, make_settings(samples=1))
    plain.start()
    plain.wait()
    assert (plain.cache_image() == 0).all()


def test_adrrs_is_deterministic_for_any_thread_count():
    scene, camera = to_core(two_rooms.build(40, 32))
    images = []
    for threads in (1, 3):
        image, stats = core.render(scene, camera, make_settings(samples=24, roulette="adrrs", threads=threads, seed=9,
                                                                max_depth=MAX_DEPTH))
        images.append((image, stats["rays"], stats["adrrs"]["cache_cells"]))
    assert np.array_equal(images[0][0], images[1][0])
    assert images[0][1:] == images[1][1:]


def test_training_is_skipped_when_no_vertex_can_decide():
    """Skip what the scene does not need: with max_depth 1 (or nothing reflective) ADRRS could never decide,
    so the session renders with classic roulette, bit-identical to asking for classic, and says so."""
    scene, camera = to_core(cornell_box.build(), 24, 24)
    adrrs_image, adrrs = core.render(scene, camera, make_settings(samples=16, roulette="adrrs", max_depth=1, seed=3))
    classic_image, classic = core.render(scene, camera, make_settings(samples=16, roulette="classic", max_depth=1,
                                                                      seed=3))
    assert len(adrrs["skipped"]) == 1 and "max_depth <= 1" in adrrs["skipped"][0]
    assert adrrs["adrrs"]["training_samples"] == 0 and adrrs["adrrs"]["cache_cells"] == 0
    assert np.array_equal(adrrs_image, classic_image) and classic["skipped"] == []
    # Nothing reflects: only an emitter in view.
    glow = core.Scene()
    lamp = glow.add_material("emission", emission=(2.0, 2.0, 2.0))
    quad = glow.add_mesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32),
                         np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([lamp, lamp], np.uint32))
    glow.add_instance(quad, np.eye(4))
    cam = core.Camera()
    cam.matrix = look_at((0, 0, 3), (0, 0, 0), up=(0, 1, 0))
    cam.width = cam.height = 8
    image, stats = core.render(glow, cam, make_settings(samples=4, roulette="adrrs"))
    assert "no material reflects" in stats["skipped"][0] and stats["adrrs"]["training_samples"] == 0
    # A scene that needs the work still gets it.
    _, needed = core.render(scene, camera, make_settings(samples=16, roulette="adrrs", max_depth=4, seed=3))
    assert needed["skipped"] == [] and needed["adrrs"]["training_samples"] > 0


def test_the_mean_only_lookup_agrees_with_the_full_one():
    """ADRRS decisions read the cache through `lookup_mean`, which keeps its answer in the hash slot next
    to the key; EARS reads the full estimate. Both must give the same mean, reliability and answering level
    everywhere: reliable fine cells, a sparse cell that defers to the coarser level, and points no record
    reached."""
    rng = np.random.default_rng(11)
    dense = rng.uniform(0.0, 0.5, (3000, 3))  # 8 cells of 0.25 (resolution 4), ~375 records each
    sparse = rng.uniform(0.0, 0.25, (10, 3)) + [0.5, 0.0, 0.0]  # one cell, fewer than min_samples
    points = np.vstack([dense, sparse]).astype(np.float32)
    n = len(points)
    values = (rng.exponential(1.0, (n, 3)) * (rng.uniform(size=(n, 1)) < 0.5)).astype(np.float32)
    queries = np.vstack([rng.uniform(0.0, 1.0, (2000, 3)), sparse]).astype(np.float32)
    r = testing.radiance_cache_lookup(points, values, np.ones(n, np.float32), queries, extent=1.0, resolution=4)
    assert r["mean_only_agrees"].all()
    # Not vacuous: fine cells answered for themselves, and the coarse level for the rest.
    assert set(r["level"]) == {0, 1} and r["reliable"].all()
    assert (r["level"][-len(sparse):] == 1).all()


def test_diffuse_vertices_share_one_bin_and_directional_ones_keep_theirs():
    """With K x K directional bins a diffuse surface's records, whatever direction they were seen from,
    land in the cell's one shared bin (its reflection does not depend on that direction), so the cell
    learns from all of them; a directional surface's records stay in their own bins, apart from the
    diffuse ones in the same cell."""
    rng = np.random.default_rng(5)
    n = 48  # one finest cell; of the bins the upper hemisphere maps to, none gets min_samples = 16
    points = rng.uniform(0.0, 0.25, (n, 3)).astype(np.float32)
    towards = rng.normal(size=(n, 3))
    towards[:, 2] = np.abs(towards[:, 2])  # above the floor
    towards = (towards / np.linalg.norm(towards, axis=1, keepdims=True)).astype(np.float32)
    ones = np.ones((n, 3), np.float32)
    query = points[:20]
    common = dict(extent=1.0, resolution=4, directional_bins=16, directions=towards, query_directions=towards[:20])

    def lookup(values, directional, query_directional):
        return testing.radiance_cache_lookup(points, values, np.ones(n, np.float32), query, **common,
                                             directional=directional, query_directional=query_directional)
    diffuse = lookup(ones, np.zeros(n, np.float32), np.zeros(20, np.float32))
    assert (diffuse["level"] == 0).all() and diffuse["reliable"].all()  # all 48 records in one bin
    binned = lookup(ones, np.ones(n, np.float32), np.ones(20, np.float32))
    assert not binned["reliable"].any()  # bins of ~10 records: no level is reliable for them
    # Both kinds in one cell, different values: each query reads its own kind's bin.
    mixed_points = np.vstack([points, points])
    mixed = testing.radiance_cache_lookup(
        mixed_points, np.vstack([ones, 3.0 * ones]), np.ones(2 * n, np.float32), np.vstack([query, query]),
        extent=1.0, resolution=4, directional_bins=16, directions=np.vstack([towards, towards]),
        query_directions=np.vstack([towards[:20], towards[:20]]),
        directional=np.concatenate([np.zeros(n), np.ones(n)]).astype(np.float32),
        query_directional=np.concatenate([np.zeros(20), np.ones(20)]).astype(np.float32))
    assert np.allclose(mixed["mean"][:20], 1.0) and (mixed["level"][:20] == 0).all()
    assert not np.allclose(mixed["mean"][20:], 1.0)  # the directional queries never read the diffuse bin
    with pytest.raises(ValueError, match="directional_bins"):
        testing.radiance_cache_lookup(points, ones, np.ones(n, np.float32), query, extent=1.0, resolution=4,
                                      directional_bins=15)


def test_a_diffuse_scene_renders_the_same_with_any_number_of_bins():
    """Every vertex of the Cornell box is diffuse, so with 16 directional bins all its records share each
    cell's one bin: the cache, its decisions and so the image are those of one bin, bit for bit."""
    spec = cornell_box.build(24, 24)
    one, one_stats = render_spec(spec, samples=16, seed=3, roulette="adrrs", max_depth=MAX_DEPTH, cache_directions=1)
    many, many_stats = render_spec(spec, samples=16, seed=3, roulette="adrrs", max_depth=MAX_DEPTH,
                                   cache_directions=16)
    assert one_stats["adrrs"]["decisions"] > 0
    assert one_stats["adrrs"]["cache_cells"] == many_stats["adrrs"]["cache_cells"]
    assert np.array_equal(one, many)
