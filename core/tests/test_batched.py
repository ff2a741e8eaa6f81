"""The breadth-first tracer (RenderSettings.batched, PathTracer::trace_batch) against the depth-first one.

Every path, and every split copy (Sampler::later_copy), draws the same numbers in the same order in both
tracers, so they cast the very same rays and their images differ only by the order in which a sample's
contributions are summed (float rounding, ~1e-7 relative). That is checked exactly: equal ray, shadow
ray, roulette, scattering and splitting counts, images within 1e-5 relative, on scenes that reach every
branch of a vertex (emissive triangles, lamps, an environment map, transparency, hidden and holdout
instances, data passes) and in every mode (adrrs, ears, guiding: the passes after training are batched).
The one place the order shows is the per-sample cap on split copies (max_tree_copies), reached by
different vertices breadth first: there the images must agree in the mean (Welch's t per tile).
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings
from scenes import cornell_box, two_rooms
from scenes.spec import to_core

QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_TRIS = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
# Across the Cornell box at mid height, tilted: camera, shadow and scattered rays all cross it.
ACROSS = np.array([[0.9, 0, 0, 0], [0, 0.9 * np.cos(0.3), -np.sin(0.3), 0], [0, 0.9 * np.sin(0.3), np.cos(0.3), 0.9],
                   [0, 0, 0, 1]])
COUNTS = ("rays", "shadow_rays", "paths", "rouletted", "scattered_directions", "transparent_passes",
          "shadow_transparent_hits")


def plain_box():
    return to_core(cornell_box.build(), 48, 48)


def with_lamps_and_world():
    scene, camera = plain_box()
    scene.add_lamp("point", position=(0.3, 0.3, 0.8), intensity=(0.4, 0.3, 0.2), radius=0.05)
    towards_sun = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
    scene.add_lamp("sun", direction=tuple(towards_sun), irradiance=(0.5, 0.5, 0.5))
    sky = np.random.default_rng(1).uniform(0.0, 2.0, (8, 16, 3)).astype(np.float32)
    scene.set_environment(sky)  # sampled by next-event estimation and met by rays leaving the open front
    return scene, camera


def with_a_tinted_sheet():
    """A half-transparent tinted quad across the box: paths pass it or scatter on it, shadows are tinted."""
    scene, camera = plain_box()
    material = scene.add_material("surface", closures=[
        {"type": "transparent", "color": (0.9, 0.5, 0.3), "weight": (0.6,) * 3},
        {"type": "diffuse", "color": (0.8, 0.8, 0.8), "weight": (0.4,) * 3}])
    scene.add_instance(scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, material, np.uint32)), ACROSS)
    return scene, camera


def with_hidden_instances():
    """A quad hidden from camera rays and one hidden from shadows, a holdout block: the scalar ray paths."""
    scene, camera = plain_box()
    material = scene.add_material("diffuse", albedo=(0.7, 0.2, 0.2))
    quad = scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, material, np.uint32))
    scene.add_instance(quad, ACROSS, camera=False)
    low = ACROSS.copy()
    low[2, 3] = 0.4
    scene.add_instance(quad, low, shadow=False)
    small = np.array([[0.2, 0, 0, -0.5], [0, 0, -0.2, 0.0], [0, 0.2, 0, 1.4], [0, 0, 0, 1]])  # facing the camera
    scene.add_instance(quad, small, holdout=True)
    return scene, camera


SCENES = {"box": plain_box, "lamps and world": with_lamps_and_world, "tinted sheet": with_a_tinted_sheet,
          "hidden instances": with_hidden_instances}


def render_both(build, **fields):
    scene, camera = build()
    out = []
    for batched in (False, True):
        settings = make_settings(**{"samples": 8, "seed": 5, "max_depth": 12, "threads": 2, **fields})
        settings.batched = batched
        out.append(core.render(scene, camera, settings))
    return out


@pytest.mark.parametrize("roulette", ["none", "classic"])
@pytest.mark.parametrize("name", list(SCENES))
def test_without_splitting_both_tracers_cast_the_same_rays(name, roulette):
    (depth_first, s0), (batched, s1) = render_both(SCENES[name], roulette=roulette)
    for key in COUNTS:
        assert s0[key] == s1[key], f"{key}: depth first {s0[key]}, batched {s1[key]}"
    assert s0["rays"] > 0
    # Float rounding of the sums alone: a dropped or doubled contribution moves pixels by percents.
    scale = np.maximum(np.abs(depth_first), 1e-3)
    assert np.max(np.abs(batched - depth_first) / scale) < 1e-5
    assert np.abs(depth_first[..., :3]).mean() > 0.01  # something was lit


def test_the_scenes_take_both_ray_paths():
    """Packets where no instance is hidden or transparent; one ray at a time (and their counts) where one is."""
    _, plain = render_both(plain_box, roulette="classic")[1]
    _, tinted = render_both(with_a_tinted_sheet, roulette="classic")[1]
    hidden_image, hidden = render_both(with_hidden_instances, roulette="classic")[1]
    assert plain["transparent_passes"] == 0 and plain["shadow_transparent_hits"] == 0
    assert tinted["transparent_passes"] > 0 and tinted["shadow_transparent_hits"] > 0
    assert hidden["rays"] != plain["rays"]
    assert (hidden_image[..., 3] == 0).sum() > 20  # the holdout's hole


def test_data_passes_are_the_same():
    scene, camera = plain_box()
    out = []
    for batched in (False, True):
        settings = make_settings(samples=4, seed=2, max_depth=8, roulette="classic", threads=2)
        settings.data_passes = ["normal", "denoising_albedo", "depth"]
        settings.batched = batched
        session = core.RenderSession(scene, camera, settings)
        session.start()
        session.wait()
        out.append({p: session.data_pass(p) for p in ("normal", "denoising_albedo", "depth")})
    for p in out[0]:
        assert np.allclose(out[0][p], out[1][p], rtol=1e-6, atol=1e-6), p


SPLIT_COUNTS = ("decisions", "split_events", "split_copies", "window_kills", "tree_cap_hits")


@pytest.mark.parametrize("fields", [{"roulette": "adrrs"}, {"roulette": "adrrs", "sample_pattern": "sobol"},
                                    {"roulette": "ears"}, {"roulette": "adrrs", "guiding": True},
                                    {"roulette": "adrrs", "guiding": True, "guiding_adjoint": True}],
                         ids=["adrrs", "adrrs+sobol", "ears", "adrrs+guiding", "guide-fed adjoint"])
def test_with_splitting_both_tracers_cast_the_same_rays(fields):
    def two_rooms_box():
        return to_core(two_rooms.build(), 48, 36)
    (depth_first, s0), (batched, s1) = render_both(two_rooms_box, samples=32, max_depth=24, **fields)
    for key in COUNTS:
        assert s0[key] == s1[key], f"{key}: depth first {s0[key]}, batched {s1[key]}"
    for key in SPLIT_COUNTS:
        a, b = s0["adrrs"][key], s1["adrrs"][key]
        assert a == b, f"{key}: depth first {a}, batched {b}"
    assert s1["adrrs"]["split_copies"] > 0 and s1["adrrs"]["tree_cap_hits"] == 0
    scale = np.maximum(np.abs(depth_first), 1e-3)
    assert np.max(np.abs(batched - depth_first) / scale) < 1e-5


def tiles_per_seed(batched, seeds=range(10), **fields):
    out = []
    for seed in seeds:
        scene, camera = to_core(two_rooms.build(), 48, 36)
        settings = make_settings(**{"samples": 32, "seed": 300 + seed, "max_depth": 24, **fields})
        settings.batched = batched
        image, stats = core.render(scene, camera, settings)
        assert stats["nonfinite_samples"] == 0
        out.append((tile_means(image, 12), stats))
    return np.stack([t for t, _ in out]), [s for _, s in out]


@pytest.mark.statistical
def test_a_capped_split_tree_agrees_in_the_mean():
    """With at most 3 extra copies per camera sample, which vertices still split depends on the order the
    tracers take them in. Welch's t per 12x12 tile and channel over 10 + 10 seeds (~18 degrees of
    freedom): |t| > 5 has probability ~1e-4 per test, under 1% over the 12 tiles x 3 channels."""
    fields = {"roulette": "adrrs", "max_tree_copies": 3}
    depth_first, s0 = tiles_per_seed(False, **fields)
    batched, s1 = tiles_per_seed(True, **fields)
    assert sum(s["adrrs"]["tree_cap_hits"] for s in s1) > 1000  # the cap did decide
    assert sum(s["rays"] for s in s0) != sum(s["rays"] for s in s1)  # so the tracers did differ
    t = welch_t(depth_first, batched)
    assert np.abs(t).max() <= 5.0, f"max |t| = {np.abs(t).max():.2f}"
    se = np.sqrt(batched.var(axis=0, ddof=1) / batched.shape[0])
    assert np.median(se / np.maximum(batched.mean(axis=0), 1e-3)) < 0.05  # the comparison has power


def test_batched_renders_are_the_same_on_any_thread_count():
    scene, camera = to_core(two_rooms.build(), 40, 30)
    images = []
    for threads in (1, 2, 3):
        settings = make_settings(samples=24, seed=9, max_depth=16, roulette="adrrs", sample_pattern="sobol",
                                 threads=threads)
        assert settings.batched  # the default
        images.append(core.render(scene, camera, settings)[0])
    assert np.array_equal(images[0], images[1]) and np.array_equal(images[0], images[2])
