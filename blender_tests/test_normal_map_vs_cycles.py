"""Normal maps against Cycles in each Blender (scripts/normal_map_vs_cycles.py): a bumpy glossy floor
(Principled) and a smooth UV sphere (Diffuse + Glossy sharing one map at strength 0.7) in the Cornell box
in tangent space; the bumps in world space on the floor and in object and Blender-object space on two
turned panels.
A map read in the wrong tangent frame, with the bitangent's sign flipped, at the wrong strength or not at
all moves the floor's highlights and the sphere's shading by whole tiles. Statistic as for the other Cycles
comparisons (per 8x8 tile |t| <= 5, image means within 1%)."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import assert_matches_cycles, run_blender_binary, run_bpy_module

RUNNERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


# Tangent space in both Blenders (their Cycles bend and shadow tilted normals differently); the object,
# world and Blender-object spaces read the image the same way in both: Blender 3.4's run is in --full.
CASES = [("tangent", "bpy5"), ("tangent", "blender34"), ("spaces", "bpy5"),
         pytest.param("spaces", "blender34", marks=pytest.mark.full)]


@pytest.mark.parametrize("variant,runner", CASES)
def test_normal_maps_match_cycles(variant, runner, tmp_path):
    def render(renderer, samples, seed):
        out = tmp_path / f"{renderer}.exr"
        r = RUNNERS[runner]("normal_map_vs_cycles.py", variant, renderer, out, 64, samples, 16, seed, tmp_path)
        if renderer != "cycles":
            assert r["engine"] == "ADRRS" and r["warnings"] == [], r["warnings"]
        return read_exr(out)

    cycles = render("cycles", 512, 1)
    ours = render("adrrs", 1024, 9)
    assert_matches_cycles(ours, cycles)
