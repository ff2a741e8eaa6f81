"""The start/poll/cancel surface a Blender engine drives: progress, live image, prompt cancellation."""
import time

import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core


def long_session():
    scene, camera = to_core(cornell_box.build(), 256, 256)
    return core.RenderSession(scene, camera, make_settings(samples=100000, roulette="none", max_depth=64))


def test_cancel_returns_within_half_a_second():
    session = long_session()
    session.start()
    time.sleep(0.3)
    assert not session.finished
    t0 = time.monotonic()
    session.cancel()
    assert session.wait(timeout=5.0)
    elapsed = time.monotonic() - t0
    assert elapsed < 0.5, f"cancel took {elapsed:.3f} s"
    stats = session.stats()
    assert stats["cancelled"]
    assert 0.0 < session.progress < 1.0


def test_progress_and_live_image_while_rendering():
    session = long_session()
    session.start()
    seen = []
    for _ in range(5):
        time.sleep(0.15)
        seen.append(session.progress)
        image = session.image()
        assert image.shape == (256, 256, 4) and image.dtype == np.float32
        assert np.isfinite(image).all()
    session.cancel()
    session.wait()
    assert all(b >= a for a, b in zip(seen, seen[1:])) and seen[-1] > 0.0
    assert session.image()[..., :3].max() > 0.0


def test_wait_timeout_and_completion():
    scene, camera = to_core(cornell_box.build(), 32, 32)
    session = core.RenderSession(scene, camera, make_settings(samples=4))
    with pytest.raises(RuntimeError):
        session.wait(0.01)  # not started
    session.start()
    with pytest.raises(RuntimeError):
        session.start()
    assert session.wait()
    assert session.finished and session.progress == 1.0
    stats = session.stats()
    assert stats["samples_per_pixel"] == 4 and stats["paths"] == 32 * 32 * 4
    assert stats["rays"] >= stats["paths"] and stats["nonfinite_samples"] == 0
    assert session.sample_counts().min() == 4


def test_dropping_a_running_session_is_safe():
    session = long_session()
    session.start()
    time.sleep(0.05)
    t0 = time.monotonic()
    del session  # the destructor cancels and joins
    assert time.monotonic() - t0 < 0.5
