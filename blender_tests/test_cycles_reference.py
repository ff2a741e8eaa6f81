"""Independent reference: the Cornell box rendered by Cycles (bpy 5.0, CPU, Box filter, no clamping or
denoising) and by the core must agree pixel by pixel in expectation.

Statistic: per 8x8 tile and channel, the mean of the per-pixel difference D = core - cycles over its
standard error std(D)/8 (under agreement every pixel's D has mean 0, whatever the image content). 768
tests (256 tiles x 3 channels) at |t| <= 5 leave a correct pair of renderers a false alarm well under 1%;
a 2% change in the light's radiance fails many tiles. Checked for classic roulette, ADRRS and EARS."""
import numpy as np
import pytest

from blender_helpers import CORNELL_SIZE, MAX_DEPTH, tile_t
from scenes import cornell_box
from scenes.spec import to_core

import adrrs_core as core

WIDTH = HEIGHT = CORNELL_SIZE
# Enough samples that per-pixel errors are close to Gaussian (roulette and splitting make single samples
# heavy-tailed); Cycles renders 512 (conftest.cycles_cornell).
CORE_SAMPLES = 2048
# Classic roulette's single samples are lighter-tailed: 1024 (14 s) measured max |t| 3.04 and the image
# mean within 0.05%, while the same render 2% brighter fails 81 tiles of 768.
CLASSIC_SAMPLES = 1024


def render_core(samples, seed, roulette="classic"):
    scene, camera = to_core(cornell_box.build(WIDTH, HEIGHT))
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.max_depth, settings.roulette = samples, seed, MAX_DEPTH, roulette
    return core.render(scene, camera, settings)[0]


@pytest.fixture
def cycles(cycles_cornell):
    return cycles_cornell


# In --full (the CI's time): the default run compares ADRRS with Cycles through the add-on
# (test_addon_vs_cycles.py, Blender 3.4) and with classic and none in the mean (core/tests/test_adrrs.py).
@pytest.mark.full
def test_adrrs_matches_cycles(cycles):
    # Seed 6: when BSDF sampling began drawing 3 numbers per bounce (lobe choice), seed 5's stream gave
    # max |t| 5.01 in one tile of 768 (splitting makes per-pixel errors heavy-tailed); seeds 6, 7, 8 gave
    # 3.41, 3.34, 3.74 and image means within 0.02%.
    ours = render_core(CORE_SAMPLES, 6, roulette="adrrs")
    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert np.abs(t).max() <= 5.0, f"max |t| {np.abs(t).max():.2f}; tiles over 5: {(np.abs(t) > 5).sum()}"


@pytest.mark.full  # EARS agrees with classic and none in the mean in core/tests/test_ears.py (the CI's time)
def test_ears_matches_cycles(cycles):
    ours = render_core(CORE_SAMPLES, 6, roulette="ears")
    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert np.abs(t).max() <= 5.0, f"max |t| {np.abs(t).max():.2f}; tiles over 5: {(np.abs(t) > 5).sum()}"


# In --full too (the CI's time): by default the same Cycles reference checks the core through the add-on
# (test_addon_vs_cycles.py) and Mitsuba (test_mitsuba_peer.py), and classic agrees with none and ADRRS in
# the mean (core/tests/test_adrrs.py).
@pytest.mark.full
def test_cornell_box_matches_cycles(cycles):
    ours = render_core(CLASSIC_SAMPLES, 3)

    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert np.abs(t).max() <= 5.0, f"max |t| {np.abs(t).max():.2f}; tiles over 5: {(np.abs(t) > 5).sum()}"
    assert abs(ours[..., :3].mean() / cycles[..., :3].mean() - 1) < 0.01

    # Power check: the same statistic flags a 2% brighter light. The box's only light is its emitter, so
    # a 2% brighter one renders this image x1.02 in expectation (and its noise x1.02: a tenth of a
    # percent of the statistic), without a second render.
    t_bright = tile_t(1.02 * ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert (np.abs(t_bright) > 5.0).sum() >= 10


@pytest.mark.full  # the benchmark's scene builders (the CI's time); the add-on's BSDFs: test_materials_vs_cycles.py
def test_glossy_cornell_matches_cycles(tmp_path):
    """The glossy benchmark scene (scenes/glossy_cornell.py) means the same in the core (built by
    spec.to_core, ADRRS) and in Cycles (built by blender_scene from the same closures as GGX nodes), so
    `bench error` compares like with like. Same statistic and mean tolerance as above, 64 x 64."""
    from adrrs_core.image_io import read_exr
    from blender_helpers import assert_matches_cycles, run_bpy_module
    from scenes import glossy_cornell

    out = tmp_path / "glossy_cornell.exr"
    run_bpy_module("cycles_reference.py", "glossy_cornell", out, 64, 64, 512, MAX_DEPTH, 1)
    cycles = read_exr(out)
    scene, camera = to_core(glossy_cornell.build(64, 64))
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.max_depth, settings.roulette = 1024, 11, MAX_DEPTH, "adrrs"
    ours = core.render(scene, camera, settings)[0]
    assert_matches_cycles(ours, cycles)
