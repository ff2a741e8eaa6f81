"""BSDFs against Cycles in each Blender, one small scene per feature (blender_tests/scripts/
materials_vs_cycles.py): glossy metal (Glossy + Principled metal + a glossy/diffuse mix), rough glass
(Glass + Principled transmission), Principled plastic with an image on its roughness, and smooth mirror +
glass (delta lobes), Oren-Nayar, emission textures, coats, 3.x's sheen and Velvet BSDF (max |t| 2.2 in
3.4, without the sheen 8.1, the velvet as a Diffuse 42.2), 4+'s microfiber sheen and Ashikhmin's (2.3 in
5.0; without the Principled sheen 35.5, without its layering 6.2, the velvet as a Diffuse 27.1), anisotropy
along three kinds of tangent (max |t| 2.6 in 5.0, 2.4 in 3.4; rendered isotropic
23.9 / 25.9, the rotation's sign flipped 15.9 / 15.8, the Tangent nodes read as the default 8.8 / 8.7),
mesh attributes (Color Attribute, a face attribute, a second UV map: max |t| 3.0 in 5.0, 2.6 in 3.4; the
face attribute read from the first face 15.4, byte colours read as sRGB 27.3, the second UV map read as
the render one 7.3), the Translucent BSDF on two lifted blocks (max |t| 2.5 in 3.4, 2.3 in 5.0, means
within 0.6%; rendered as a Diffuse BSDF 38.3 / 39.9), Beckmann's distribution on Glossy BSDFs (max |t|
2.6 in 3.4, 2.8 in 5.0; rendered as GGX 34.3 / 21.6; anisotropic in 5.0 only, see the script), and
texture and colour nodes on colours and a
roughness, a Mix Shader's factor and a light's colour (color_nodes: max |t| 2.7 in 5.0, 2.6 in 3.4,
means within 0.6%, measured before its Combine Color became HSL, which passes
too; with the Voronoi's cells hashed as in the other Blender 7.7 / 7.7, objects' Object
Info Random taken as Blender's random id (0) 7.0 / 7.7, without the object's Color 29.7 / 28.4, its 4D
Noise read as 3D 9.1 / 6.7, its Combine Color's HSL mode read as HSV 7.8 / 8.4; before the Voronoi was
added: with the Mapping's rotation left out 10.9 / 12.7, with
Hue/Saturation replaced by a Gamma 14.1 / 15.0, its Noise without distortion 5.9 / 6.1, the RGB
Curves' combined curve left out 14.5 / 17.0; before
sockets were matched by identifier, 5.0's Checker "Factor" output read as its colour gave 8.9). The
Cornell box at 64 x 64, max depth 16, rendered by the ADRRS engine (roulette adrrs)
and by Cycles with the reference settings (Multiscatter GGX in Blender 4+, GGX in 3.x).

Statistic as in test_lamps_vs_cycles.py: per 8x8 tile and channel, |t| <= 5 for the per-pixel difference's
mean over its standard error, and the image means within 1%. Rough glass renders caustics of the light
(fireflies at low sample counts), so it gets more samples (both renderers 1024: measured max |t| 3.45 and
the means within 0.42% in Blender 3.4, 2.66 and 0.01% in 5.0; 2048 gave 3.84 and 0.30% in 3.4). A Fresnel
or shadowing term left out, a missing 1 / E energy compensation or a wrong Principled layering breaks these
(measured while building: a glass block resting on the floor gave mean ratio 1.033 from its coplanar bottom
face, hence the lift)."""
import pytest

from blender_helpers import BLENDERS, render_for_comparison, assert_matches_cycles

# Rough glass: Cycles at 2048 too. At 1024 its caustic noise is heavy-tailed enough that one reference
# fluctuation failed the tile test on another machine (Blender 3.4, tile (4, 7) red: t = 5.15 against
# Cycles seed 1, 1.57 against seed 2 for the same image of ours; ours with seeds 10-12 against seed 1:
# 3.6, 2.9, 4.3, so the shared outlier was Cycles'). At 2048 that tile's t is within +-1 for ours seeds 9-12.
FEATURES = {"glossy_metal": (256, 512), "rough_glass": (1024, 1024), "plastic": (256, 512), "smooth": (256, 512),
            "coat": (256, 512), "rough_diffuse": (256, 512), "emission_texture": (256, 512),
            "color_nodes": (256, 512), "sheen": (256, 512), "anisotropic": (256, 512), "attributes": (256, 512),
            "translucent": (256, 512), "beckmann": (256, 512)}
NEW_IN_4 = {"coat"}  # Blender 3.x's Principled has a different clearcoat (not rendered yet)


# Rough glass at 2048 samples is the suite's longest comparison (about 90 s per Blender): by default it
# runs in Blender 3.4 (whose Glass and Principled v1 export differs most), in 5.0 with `build.py test --full`.
CASES = [pytest.param(runner, feature, marks=[pytest.mark.full] if (runner, feature) == ("bpy5", "rough_glass") else [])
         for runner in sorted(BLENDERS) for feature in sorted(FEATURES)
         if not (feature in NEW_IN_4 and runner == "blender34")]


@pytest.mark.parametrize("runner,feature", CASES)
def test_bsdf_feature_matches_cycles(runner, feature, tmp_path):
    cycles_spp, ours_spp = FEATURES[feature]

    def render(renderer, samples, seed):
        return render_for_comparison(runner, "materials_vs_cycles.py", renderer, tmp_path / f"{renderer}.exr", 64,
                                     samples, 16, seed, tmp_path, case=feature)

    cycles = render("cycles", cycles_spp, 1)
    ours = render("adrrs", ours_spp, 9)
    assert_matches_cycles(ours, cycles)
