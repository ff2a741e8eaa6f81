"""Image textures against Cycles in each Blender: the Cornell box with an 8-bit sRGB texture on the floor
(Linear, Repeat, twice across) and a float texture on the back wall (Closest, Extend, through a UV Map
node, UVs past the image's edge), rendered by the ADRRS engine and by Cycles with the reference settings.
Statistic as in test_lamps_vs_cycles.py: per 8x8 tile and channel |t| <= 5, image means within 1%."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import assert_matches_cycles, run_blender_binary, run_bpy_module

RUNNERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


@pytest.mark.parametrize("runner", sorted(RUNNERS))
def test_textured_cornell_box_matches_cycles(runner, tmp_path):
    def render(renderer, samples, seed):
        out = tmp_path / f"{renderer}.exr"
        r = RUNNERS[runner]("textures_vs_cycles.py", renderer, out, 64, samples, 16, seed, tmp_path)
        if renderer != "cycles":
            assert r["engine"] == "ADRRS" and r["warnings"] == []
        return read_exr(out)

    cycles = render("cycles", 256, 1)
    ours = render("adrrs", 512, 9)
    assert_matches_cycles(ours, cycles)
