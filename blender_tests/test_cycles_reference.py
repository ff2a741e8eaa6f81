"""Independent reference: the Cornell box rendered by Cycles (bpy 5.0, CPU, Box filter, no clamping or
denoising) and by the core must agree pixel by pixel in expectation.

Statistic: per 8x8 tile and channel, the mean of the per-pixel difference D = core - cycles over its
standard error std(D)/8 (under agreement every pixel's D has mean 0, whatever the image content). 768
tests (256 tiles x 3 channels) at |t| <= 5 leave a correct pair of renderers a false alarm well under 1%;
a 2% change in the light's radiance fails many tiles. Checked for both classic roulette and ADRRS."""
import numpy as np
import pytest

from blender_helpers import CORNELL_SIZE, MAX_DEPTH, tile_t
from scenes import cornell_box
from scenes.spec import to_core

import adrrs_core as core

WIDTH = HEIGHT = CORNELL_SIZE
# Enough samples on both sides that per-pixel errors are close to Gaussian (roulette and splitting make
# single samples heavy-tailed); Cycles takes ~25 s for its 1024 on 2 cores (conftest.cycles_cornell).
CORE_SAMPLES = 2048


def render_core(samples, seed, emission_scale=1.0, roulette="classic"):
    spec = cornell_box.build(WIDTH, HEIGHT)
    spec.materials[cornell_box.LIGHT].emission = tuple(v * emission_scale for v in spec.materials[cornell_box.LIGHT].emission)
    scene, camera = to_core(spec)
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.max_depth, settings.roulette = samples, seed, MAX_DEPTH, roulette
    return core.render(scene, camera, settings)[0]


@pytest.fixture
def cycles(cycles_cornell):
    return cycles_cornell


def test_adrrs_matches_cycles(cycles):
    ours = render_core(CORE_SAMPLES, 5, roulette="adrrs")
    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert np.abs(t).max() <= 5.0, f"max |t| {np.abs(t).max():.2f}; tiles over 5: {(np.abs(t) > 5).sum()}"


def test_cornell_box_matches_cycles(cycles):
    ours = render_core(CORE_SAMPLES, 3)

    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3])
    assert np.abs(t).max() <= 5.0, f"max |t| {np.abs(t).max():.2f}; tiles over 5: {(np.abs(t) > 5).sum()}"
    assert abs(ours[..., :3].mean() / cycles[..., :3].mean() - 1) < 0.01

    # Power check: the same statistic flags a 2% brighter light.
    brighter = render_core(CORE_SAMPLES, 4, emission_scale=1.02)
    t_bright = tile_t(brighter[..., :3].astype(np.float64) - cycles[..., :3])
    assert (np.abs(t_bright) > 5.0).sum() >= 10
