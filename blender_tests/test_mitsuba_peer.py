"""The benchmark's second peer (core/benchmarks/mitsuba_peer.py) renders the benchmark scenes as the core
does: Mitsuba 3 on the Cornell box against the Cycles reference, on the two rooms (seen from both sides
of its walls, so Mitsuba's one-sided BSDFs must be made two-sided) against the core, and the bench's
own time-budget helper end to end.

Statistic as in test_cycles_reference.py: per 8x8 tile and channel the mean pixel difference over its
standard error, |t| <= 5 on every tile (768 tests on 128 x 128: a false alarm well under 1% for a
correct pair), image means within 1%; the same statistic must flag a brighter Mitsuba image (the scenes
have one light, so that is exactly a brighter lamp): 2% on the Cornell box, 10% on the smaller, noisier
two rooms."""
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import MAX_DEPTH, assert_matches_cycles, tile_t
from scenes import cornell_box, two_rooms
from scenes.spec import to_core

import adrrs_core as core

BENCHMARKS = Path(__file__).resolve().parents[1] / "core" / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import mitsuba_peer  # noqa: E402

SAMPLES = 2048  # Mitsuba takes ~10 s for these on 2 cores at 128 x 128


@pytest.fixture(scope="module")
def mitsuba_available():
    try:
        mitsuba_peer.load_mitsuba()
    except (ImportError, RuntimeError) as e:
        if os.environ.get("CI"):
            pytest.fail(f"Mitsuba 3 unavailable ({e}); CI installs mitsuba (requirements.txt) and libllvm19")
        pytest.skip(f"Mitsuba 3 unavailable: {e}")


# The benchmark's peer, not what an artist runs: in --full with the rest of the peer's tests (the CI's
# time); `build.py bench error` measures the peer's error against the core's reference, where a peer
# rendering another image shows as a large error.
@pytest.mark.full
def test_mitsuba_matches_cycles_on_the_cornell_box(mitsuba_available, cycles_cornell):
    h, w = cycles_cornell.shape[:2]
    image, seconds, spp = mitsuba_peer.render(cornell_box.build(w, h), 1, MAX_DEPTH, samples=SAMPLES)
    assert spp == SAMPLES and image.shape == (h, w, 3)
    assert_matches_cycles(image, cycles_cornell[..., :3])
    t_bright = tile_t(1.02 * image.astype(np.float64) - cycles_cornell[..., :3])
    assert (np.abs(t_bright) > 5.0).sum() >= 10


@pytest.mark.full
def test_mitsuba_matches_the_core_on_the_two_rooms(mitsuba_available):
    spec = two_rooms.build(64, 48)
    image, _, _ = mitsuba_peer.render(spec, 2, MAX_DEPTH, samples=SAMPLES)
    scene, camera = to_core(spec)
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.max_depth, settings.roulette = SAMPLES, 5, MAX_DEPTH, "classic"
    ours = core.render(scene, camera, settings)[0][..., :3]
    assert_matches_cycles(image, ours)
    # One-sided walls (Mitsuba's default) lose a quarter of this image; at this size the statistic
    # already flags 10% (27 of 144 tiles when this was written, 2% being within its noise).
    assert (np.abs(tile_t(1.1 * image.astype(np.float64) - ours)) > 5.0).sum() >= 10


def test_bench_renders_mitsuba_for_a_time_budget(mitsuba_available, tmp_path):
    from bench_common import SCENES, render_mitsuba

    image, seconds, spp = render_mitsuba("cornell_box", 1.0, 1, tmp_path)
    _, w, h = SCENES["cornell_box"]
    assert image.shape == (h, w, 4) and np.isfinite(image).all() and image[..., :3].mean() > 0.05
    assert 0.8 <= seconds <= 2.5 and spp >= 2


def test_scenes_mitsuba_cannot_express_are_named():
    from scenes import glossy_cornell

    assert mitsuba_peer.unsupported(cornell_box.build()) is None
    assert mitsuba_peer.unsupported(two_rooms.build()) is None
    assert "principled" in mitsuba_peer.unsupported(glossy_cornell.build())
    spec = cornell_box.build()
    spec.camera.projection = "orthographic"
    assert "perspective" in mitsuba_peer.unsupported(spec)


def test_throughput_bench_gives_mitsuba_the_cores_roulette_depth(mitsuba_available):
    """bench rays compares samples/s at equal roulette rules: Mitsuba's rr_depth is the core's
    rr_min_depth (both count the primary hit as vertex 1); without it Mitsuba keeps its own 5."""
    mi = mitsuba_peer.load_mitsuba()
    spec = cornell_box.build(16, 16)
    assert "rr_depth = 3" in str(mi.load_dict(mitsuba_peer.scene_dict(mi, spec, MAX_DEPTH, rr_depth=3)).integrator())
    assert "rr_depth = 5" in str(mi.load_dict(mitsuba_peer.scene_dict(mi, spec, MAX_DEPTH)).integrator())
    assert core.RenderSettings().rr_min_depth == 3
