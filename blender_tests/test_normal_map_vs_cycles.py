"""Normal maps against Cycles in each Blender (scripts/normal_map_vs_cycles.py): a bumpy glossy floor
(Principled) and a smooth UV sphere (Diffuse + Glossy sharing one map at strength 0.7) in the Cornell box.
A map read in the wrong tangent frame, with the bitangent's sign flipped, at the wrong strength or not at
all moves the floor's highlights and the sphere's shading by whole tiles. Statistic as for the other Cycles
comparisons (per 8x8 tile |t| <= 5, image means within 1%)."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import assert_matches_cycles, run_blender_binary, run_bpy_module

RUNNERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


@pytest.mark.parametrize("runner", sorted(RUNNERS))
def test_normal_maps_match_cycles(runner, tmp_path):
    def render(renderer, samples, seed):
        out = tmp_path / f"{renderer}.exr"
        r = RUNNERS[runner]("normal_map_vs_cycles.py", renderer, out, 64, samples, 16, seed, tmp_path)
        if renderer != "cycles":
            assert r["engine"] == "ADRRS" and r["warnings"] == [], r["warnings"]
        return read_exr(out)

    cycles = render("cycles", 512, 1)
    ours = render("adrrs", 1024, 9)
    assert_matches_cycles(ours, cycles)
