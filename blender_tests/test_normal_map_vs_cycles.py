"""Normal maps against Cycles in each Blender (scripts/normal_map_vs_cycles.py): a bumpy glossy floor
(Principled) and a smooth UV sphere (Diffuse + Glossy sharing one map at strength 0.7) in the Cornell box
in tangent space; the bumps in world space on the floor and in object and Blender-object space on two
turned panels; Bump nodes on the floor and over the sphere's normal map (its Color through a MixRGB: a
node graph), and on both blocks a Bump of a Noise Texture (a procedural height: without it 9.9 / 11.5).
A map read in the wrong tangent frame, with the bitangent's sign flipped, at the wrong strength or not at
all moves the floor's highlights and the sphere's shading by whole tiles. Statistic as for the other Cycles
comparisons (per 8x8 tile |t| <= 5, image means within 1%)."""
import pytest

from blender_helpers import compare_with_cycles



# Tangent space in both Blenders (their Cycles bend and shadow tilted normals differently); the object,
# world and Blender-object spaces read the image the same way in both: Blender 3.4's run is in --full.
CASES = [("tangent", "bpy5"), ("tangent", "blender34"), ("spaces", "bpy5"),
         pytest.param("spaces", "blender34", marks=pytest.mark.full), ("bump", "bpy5"), ("bump", "blender34")]


@pytest.mark.parametrize("variant,runner", CASES)
def test_normal_maps_match_cycles(variant, runner, tmp_path):
    # Ours at Cycles' 512 samples: max |t| 3.11 / 2.41 (tangent, 5.0 / 3.4), 3.01 (spaces), 2.69 / 3.30
    # (bump), means within 0.8%; the difference's noise is 1.15x that at 1024, for half the time.
    compare_with_cycles(runner, "normal_map_vs_cycles.py", tmp_path, variant, cycles_samples=512)
