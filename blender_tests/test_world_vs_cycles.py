"""An HDRI world against Cycles in each Blender: an equirectangular float image (sky gradient, horizon
band, small bright sun) on an Environment Texture rotated by a Mapping node lights the Cornell box's floor
and blocks and is seen directly by the camera. Statistic as in test_lamps_vs_cycles.py: per 8x8 tile and
channel |t| <= 5 (noise-free background tiles compare to float rounding), image means within 1%."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import assert_matches_cycles, run_blender_binary, run_bpy_module

RUNNERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


@pytest.mark.parametrize("runner", sorted(RUNNERS))
def test_hdri_world_matches_cycles(runner, tmp_path):
    def render(renderer, samples, seed):
        out = tmp_path / f"{renderer}.exr"
        r = RUNNERS[runner]("world_vs_cycles.py", renderer, out, 64, samples, 16, seed, tmp_path)
        if renderer != "cycles":
            assert r["engine"] == "ADRRS" and r["warnings"] == []
        return read_exr(out)

    cycles = render("cycles", 256, 1)
    ours = render("adrrs", 512, 9)
    assert_matches_cycles(ours, cycles)
