"""Adaptive sampling (adaptive_sampling.h): after the minimum samples, pixels whose noise estimate is below
the threshold, with all their neighbours, stop receiving samples.

Known answers: a diffuse square in a grey world (the world's pixels have no noise at all: they stop at
the first check; the square's keep sampling at a strict threshold); an image where everything converges
ends early. The bias it brings is measured on the Cornell box against a render without it (the image
means within 1%, and 8x8 tiles within |t| <= 5, t from the per-pixel differences' spread)."""
import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core

WORLD = 0.5


def square_scene(size=32):
    """A diffuse square facing the camera, lit by a small lamp above it (noisy) and a grey world (not)."""
    scene = core.Scene()
    scene.add_material("diffuse", albedo=(0.6, 0.6, 0.6), name="square")
    scene.add_material("emission", emission=(20.0, 20.0, 20.0), name="lamp")
    positions = np.array([[-1, -1, -3], [1, -1, -3], [1, 1, -3], [-1, 1, -3]], np.float32)
    mesh = scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.zeros(2, np.uint32))
    scene.add_instance(mesh, np.eye(4))
    lamp = np.array([[-0.2, 1.5, -2.2], [-0.2, 1.5, -1.8], [0.2, 1.5, -1.8], [0.2, 1.5, -2.2]], np.float32)
    mesh = scene.add_mesh(lamp, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.ones(2, np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.set_background((WORLD,) * 3)
    camera = core.Camera()
    camera.matrix = np.eye(4)
    camera.fov = 1.2
    camera.width = camera.height = size
    return scene, camera


def render(scene, camera, **settings):
    session = core.RenderSession(scene, camera, make_settings(**settings))
    session.start()
    session.wait()
    return session


def test_noiseless_pixels_stop_and_noisy_ones_go_on():
    # Passes end at 1, 2, 4, 8, 16, 32, 48, ...: the first check is after the pass that reaches 16.
    session = render(*square_scene(), samples=256, seed=1, adaptive_threshold=1e-4, adaptive_min_samples=16)
    counts = session.sample_counts()
    assert counts[0, 0] == 16 and counts[-1, -1] == 16  # the world: no noise
    assert np.all(counts[12:20, 12:20] == 256)  # the square: noisy at this threshold
    # The world right beside the square keeps its neighbours' samples (one pixel of dilation).
    covered = np.abs((np.arange(32) + 0.5) / 32 * 2 * 3 * np.tan(0.6) - 3 * np.tan(0.6)) < 1.0
    first = int(np.argmax(covered))
    assert counts[16, first - 1] == 256 and counts[16, first - 3] == 16
    stats = session.stats()["adaptive"]
    assert stats["min_samples"] == 16 and 0.0 < stats["active_share"] < 1.0
    assert stats["mean_samples"] == pytest.approx(counts.mean())
    # The stopped pixels are still the world's colour exactly (the lamp is above the image).
    assert np.all(session.image()[0, 0, :3] == WORLD)


def test_a_render_where_everything_converges_ends_early():
    scene = core.Scene()  # only the world: every pixel is noiseless
    scene.set_background((0.2, 0.3, 0.4))
    camera = square_scene()[1]
    session = render(scene, camera, samples=4096, seed=1, adaptive_threshold=0.01, adaptive_min_samples=8)
    assert np.all(session.sample_counts() == 8)
    assert session.progress == 1.0 and session.stats()["adaptive"]["active_share"] == 0.0


def test_automatic_minimum_follows_the_threshold():
    scene, camera = square_scene(8)
    for threshold, expected in ((0.01, 40), (0.1, 16), (0.001, 127)):
        stats = render(scene, camera, samples=512, adaptive_threshold=threshold).stats()["adaptive"]
        assert stats["min_samples"] == expected
    assert render(scene, camera, samples=12, adaptive_threshold=0.01).stats()["adaptive"]["min_samples"] == 12
    assert render(scene, camera, samples=12).stats()["adaptive"]["min_samples"] == 0  # off


@pytest.mark.parametrize("roulette", ["classic", "adrrs"])
def test_same_image_on_any_thread_count(roulette):
    scene, camera = to_core(cornell_box.build(24, 24))
    images = [render(scene, camera, samples=96, seed=2, roulette=roulette, threads=t, adaptive_threshold=0.05)
              for t in (1, 3)]
    assert np.array_equal(images[0].image(), images[1].image())
    assert np.array_equal(images[0].sample_counts(), images[1].sample_counts())
    assert images[0].sample_counts().min() < 96  # it did stop somewhere


@pytest.mark.statistical
@pytest.mark.parametrize("roulette", ["classic", "adrrs"])
def test_the_bias_is_small(roulette):
    # Threshold 0.05 stops about 90% of the Cornell box's pixels early (at 64 x 64, 512 samples).
    scene, camera = to_core(cornell_box.build(64, 64))
    adaptive = render(scene, camera, samples=512, seed=3, roulette=roulette, max_depth=16, adaptive_threshold=0.05)
    plain = render(scene, camera, samples=512, seed=4, roulette=roulette, max_depth=16)
    assert adaptive.stats()["adaptive"]["mean_samples"] < 0.6 * 512
    a, b = adaptive.image()[..., :3].astype(np.float64), plain.image()[..., :3].astype(np.float64)
    assert abs(a.mean() / b.mean() - 1) < 0.01, a.mean() / b.mean()
    d = (a - b).reshape(8, 8, 8, 8, 3)
    t = d.mean(axis=(1, 3)) / np.maximum(d.std(axis=(1, 3), ddof=1) / 8, 1e-6)
    assert np.abs(t).max() <= 5.0, np.abs(t).max()


def test_settings_are_checked():
    scene, camera = square_scene(4)
    for field, value in (("adaptive_threshold", -0.1), ("adaptive_threshold", 2.0),
                         ("adaptive_min_samples", 1 << 25)):
        with pytest.raises(ValueError, match=field):
            core.RenderSession(scene, camera, make_settings(**{field: value}))
