"""Skipping work across renders and within one (issue 'skip what a scene doesn't need'):
- a render's training (RenderSession.trained()) is reused by a later render of the same Scene object from
  the same camera when only the weight window changed: no training passes, and the estimate stays
  unbiased (Welch t on 16x16 tile means against classic roulette, 20 seeds each, |t| <= 4, as in
  test_adrrs.py; the reusing render draws its random numbers after the sample indices the cache was
  trained on, or decisions would be correlated with the paths they decide); anything else changed (seed
  included) -> trained afresh, and the reason is reported;
- training stops after its first pass when direct light dominates (the indirect share of what that pass
  found is below settings.min_indirect_share), and only then.
"""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import look_at, to_core

SEEDS, TILE, MAX_DEPTH = 20, 16, 24


def session(scene, camera, prior=None, **settings):
    s = core.RenderSession(scene, camera, make_settings(**settings), prior=prior)
    image, stats = core.render(scene, camera, make_settings(**settings), session=s)
    return s, image, stats


def test_training_is_reused_when_only_the_window_changes():
    scene, camera = to_core(cornell_box.build(), 32, 32)
    first, _, stats1 = session(scene, camera, samples=32, roulette="adrrs", seed=1, max_depth=MAX_DEPTH)
    trained = first.trained()
    assert trained is not None and trained.training_samples == stats1["adrrs"]["training_samples"] > 0
    assert not stats1["reused_training"]
    second, image, stats2 = session(scene, camera, prior=trained, samples=32, roulette="adrrs", seed=1,
                                    max_depth=MAX_DEPTH, window_width=20.0, max_split=4.0)
    assert stats2["reused_training"] and stats2["adrrs"]["training_samples"] == 0
    assert any("reused from the previous render" in s for s in stats2["skipped"])
    assert stats2["adrrs"]["decisions"] > 0 and stats2["adrrs"]["cache_cells"] == stats1["adrrs"]["cache_cells"]
    assert second.trained() is trained  # a third render may reuse it again
    assert np.isfinite(image).all()


@pytest.mark.parametrize("change,reason", [
    ("camera", "camera"), ("resolution", "camera"), ("pixel_aspect", "camera"), ("cache_resolution", "settings"),
    ("samples", "settings"),
    ("seed", "settings"), ("scene", "scene changed")])
def test_training_is_not_reused_when_anything_else_changes(change, reason):
    scene, camera = to_core(cornell_box.build(), 24, 24)
    base = dict(samples=16, roulette="adrrs", seed=1, max_depth=MAX_DEPTH)
    first, _, _ = session(scene, camera, **base)
    settings = dict(base)
    if change == "camera":
        camera.matrix = look_at((0.1, -3.9, 1.0), (0.0, 0.0, 1.0))
    elif change == "resolution":
        camera.width = 20
    elif change == "pixel_aspect":
        camera.pixel_aspect = 1.5
    elif change == "cache_resolution":
        settings["cache_resolution"] = 8
    elif change == "samples":
        settings["samples"] = 24
    elif change == "seed":
        settings["seed"] = 2
    elif change == "scene":
        scene, _ = to_core(cornell_box.build(), 24, 24)  # equal content, another Scene: not known to match
    assert reason in first.trained().mismatch(scene, camera, make_settings(**settings))
    _, _, stats = session(scene, camera, prior=first.trained(), **settings)
    assert not stats["reused_training"] and stats["adrrs"]["training_samples"] > 0
    assert reason in stats["prior_mismatch"]


@pytest.mark.statistical
def test_reused_training_stays_unbiased():
    scene, camera = to_core(cornell_box.build(), 32, 32)
    reused, classic = [], []
    for seed in range(SEEDS):
        first, _, _ = session(scene, camera, samples=16, roulette="adrrs", seed=7919 * seed + 1, max_depth=MAX_DEPTH)
        _, image, stats = session(scene, camera, prior=first.trained(), samples=16, roulette="adrrs",
                                  seed=7919 * seed + 1, max_depth=MAX_DEPTH, window_width=1.5)
        assert stats["reused_training"]
        reused.append(tile_means(image, TILE))
        classic.append(tile_means(core.render(scene, camera, make_settings(samples=16, roulette="classic",
                                                                           seed=7919 * seed + 3,
                                                                           max_depth=MAX_DEPTH))[0], TILE))
    t = welch_t(np.stack(reused), np.stack(classic))
    assert np.abs(t).max() <= 4.0, f"max |t| {np.abs(t).max():.2f}"


def floor_under_a_lamp(albedo):
    """A lone floor quad under an area lamp, black world: light that leaves the floor never comes back."""
    scene = core.Scene()
    white = scene.add_material("diffuse", albedo=(albedo,) * 3)
    quad = scene.add_mesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32),
                          np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([white, white], np.uint32))
    scene.add_instance(quad, np.eye(4))
    scene.add_lamp("area", position=(0, 0, 1.5), axis_u=(0.3, 0, 0), axis_v=(0, 0.3, 0), direction=(0, 0, -1),
                   radiance=(5.0, 5.0, 5.0))
    camera = core.Camera()
    camera.matrix = look_at((0, -2.5, 1.5), (0, 0, 0))
    camera.width = camera.height = 24
    return scene, camera


def test_training_is_shortened_when_direct_light_dominates():
    scene, camera = floor_under_a_lamp(0.8)
    image, stats = core.render(scene, camera, make_settings(samples=64, roulette="adrrs", seed=1))
    assert stats["indirect_light"] == 0.0 and stats["direct_light"] > 0.0
    assert any("shortened to one pass" in s for s in stats["skipped"])
    assert stats["adrrs"]["training_passes"] == 1 and stats["adrrs"]["training_samples"] == 1
    # Never when indirect light matters: the Cornell box (about a third of its light is indirect).
    scene, camera = to_core(cornell_box.build(), 24, 24)
    _, stats = core.render(scene, camera, make_settings(samples=64, roulette="adrrs", seed=1, max_depth=MAX_DEPTH))
    share = stats["indirect_light"] / (stats["indirect_light"] + stats["direct_light"])
    assert share > 0.2 and not any("shortened" in s for s in stats["skipped"])
    assert stats["adrrs"]["training_samples"] == round(0.15 * 64)
    # The threshold is a setting: 0 disables it.
    scene, camera = floor_under_a_lamp(0.8)
    _, stats = core.render(scene, camera, make_settings(samples=64, roulette="adrrs", seed=1, min_indirect_share=0.0))
    assert stats["adrrs"]["training_samples"] == round(0.15 * 64)


def _cornell_with_shading(scene, spec, red=(0.63, 0.065, 0.05)):
    for m in spec.materials:
        albedo = red if m.name == "red" else m.albedo
        scene.add_material(m.kind, albedo=tuple(albedo), emission=tuple(m.emission), name=m.name)
    scene.set_background(tuple(spec.background))


def test_clear_shading_keeps_the_bvh_and_renders_what_a_fresh_scene_renders():
    """A material edit (the viewport's and a re-render's) swaps the shading of the same Scene: the
    acceleration structure is built once, and the image is bit for bit a fresh scene's."""
    spec = cornell_box.build()
    scene, camera = to_core(spec, 24, 24)
    settings = make_settings(samples=4, roulette="classic", seed=3, max_depth=MAX_DEPTH)
    before, _ = core.render(scene, camera, settings)
    assert scene.geometry_builds == 1
    blue = (0.05, 0.1, 0.7)
    scene.clear_shading()
    _cornell_with_shading(scene, spec, red=blue)
    edited, _ = core.render(scene, camera, settings)
    assert scene.geometry_builds == 1  # no new BVH
    fresh_scene, _ = to_core(spec, 24, 24)
    fresh_scene.clear_shading()
    _cornell_with_shading(fresh_scene, spec, red=blue)
    fresh, _ = core.render(fresh_scene, camera, settings)
    assert np.array_equal(edited, fresh) and not np.array_equal(edited, before)


def test_clear_shading_then_too_few_materials_is_a_clear_error():
    spec = cornell_box.build()
    scene, camera = to_core(spec, 8, 8)
    scene.clear_shading()
    scene.add_material("diffuse", albedo=(0.5, 0.5, 0.5), name="only")
    with pytest.raises(ValueError, match="uses material .* but the scene has 1 materials"):
        core.render(scene, camera, make_settings(samples=1))
