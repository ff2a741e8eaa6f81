"""A fixed seed gives a bit-identical image for any thread count; border renders reproduce their pixels."""
import numpy as np

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core


def render(threads, seed=5, border=None, samples=8):
    scene, camera = to_core(cornell_box.build(), 48, 40)
    if border:
        camera.border = border
    image, stats = core.render(scene, camera, make_settings(samples=samples, seed=seed, threads=threads))
    return image, stats


def test_bit_identical_for_any_thread_count():
    one, s1 = render(1)
    for threads in (2, 3, 7):
        other, s = render(threads)
        assert s["threads"] == threads
        assert np.array_equal(one, other), f"{threads} threads differ from 1 thread"
        assert s["rays"] == s1["rays"]


def test_seed_changes_the_noise():
    a, _ = render(2, seed=1)
    b, _ = render(2, seed=2)
    assert not np.array_equal(a, b)


def test_border_render_matches_the_full_frame():
    full, _ = render(2)
    x0, y0, x1, y1 = 5, 7, 29, 31
    part, _ = render(2, border=(x0, y0, x1, y1))
    assert part.shape == (y1 - y0, x1 - x0, 4)
    assert np.array_equal(part, full[y0:y1, x0:x1])
