"""Independent reference for the whole add-on path (Blender scene -> export -> core -> Render Result ->
EXR written by Blender): the Cornell box built as an artist would (Diffuse and Emission nodes, a Blender
camera) rendered by the ADRRS engine must agree with Cycles rendering the same scene.

Statistic (as in test_cycles_reference.py): per 8x8 tile and channel, the mean per-pixel difference over
its standard error. Under agreement |t| is about N(0, 1) per tile once pixels average many samples; with
768 tiles x channels a correct pair exceeds |t| = 5 with probability well under 1%, while a wrong camera
mapping, a missing bounce or a 2% light error fails many tiles (shown in test_cycles_reference.py).
Cycles: bpy 5.0, CPU, Box filter, no denoising/adaptive sampling/clamping, light threshold 0, caustics on,
bounces 63, Standard view transform (tools/blender_scene.py)."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import BLENDERS, CORNELL_SIZE, MAX_DEPTH, assert_matches_cycles



def render(runner, renderer, variant, tmp_path, size, samples, seed, scene="cornell_box", height=None):
    out = tmp_path / f"{renderer}_{variant}_{seed}.exr"
    r = BLENDERS[runner]("addon_vs_cycles.py", renderer, variant, scene, out, size, height or size, samples,
                        MAX_DEPTH, seed)
    assert r["engine"] == ("CYCLES" if renderer == "cycles" else "ADRRS")
    if renderer != "cycles":
        assert r["spp"] == samples and r["warnings"] == []
    return read_exr(out)


# Blender 5.0's run of the same add-on path is in --full (the CI's time): every other Cycles comparison
# runs the add-on in both Blenders. 512 samples against Cycles' 512: measured max |t| 3.06 and the image
# mean within 0.05%, while the same render 2% brighter fails 51 tiles of 768 (at 1024 samples, twice the
# time: 3.39, 0.02%, 98 tiles).
@pytest.mark.parametrize("runner", [pytest.param("bpy5", marks=pytest.mark.full), "blender34"])
def test_adrrs_engine_matches_cycles_on_the_cornell_box(runner, tmp_path, cycles_cornell):
    ours = render(runner, "adrrs", "default", tmp_path, CORNELL_SIZE, 512, 11)
    assert_matches_cycles(ours, cycles_cornell)


# Camera mappings: portrait frame with vertical sensor fit, lens shift and 50 % resolution; orthographic
# with a cropped render region; non-square pixels whose frame fits the sensor the other way than the
# pixel grid would; every panoramic camera type the core maps, in both Blenders (3.4 keeps their settings
# in Cycles' camera settings). Smaller images, fewer samples: a wrong mapping moves edges by pixels.
@pytest.mark.parametrize("variant,runner,renderer", [("vertical_shift", "bpy5", "classic"),
                                                     ("ortho_border", "blender34", "adrrs"),
                                                     ("pixel_aspect", "blender34", "classic"),
                                                     ("equirectangular", "blender34", "classic"),
                                                     ("fisheye", "bpy5", "adrrs"),
                                                     ("fisheye_equidistant", "blender34", "classic"),
                                                     ("lens_polynomial", "bpy5", "classic"),
                                                     ("mirrorball", "blender34", "classic"),
                                                     ("cubemap_face", "bpy5", "classic"),
                                                     ("central_cylindrical", "bpy5", "classic")])
def test_camera_mappings_match_cycles(variant, runner, renderer, tmp_path):
    cycles = render("bpy5", "cycles", variant, tmp_path, 64, 512, 1)
    ours = render(runner, renderer, variant, tmp_path, 64, 1024, 5)
    assert_matches_cycles(ours, cycles)


# Depth of field (scenes/bokeh.py): squares before, at and behind the focus through a turned, anamorphic
# triangle. A blur of the wrong size, a bokeh upright where Cycles flips it, the ratio on the wrong axis
# or a corner turned the other way moves whole triangles of bright pixels. The image mean is mostly the
# squares' light, found by ~50k samples in each render (each a hit or a miss): its relative
# standard error is about 0.6%, so the means are held to 3% (5 of those) instead of the usual 1%.
# Blender 5.0's run is in --full (the CI's time): both Blenders' depth-of-field export is checked in
# test_export.py, and the lens is the core's in either.
@pytest.mark.parametrize("runner", ["blender34", pytest.param("bpy5", marks=pytest.mark.full)])
def test_depth_of_field_matches_cycles(runner, tmp_path):
    cycles = render("bpy5", "cycles", "default", tmp_path, 96, 1024, 1, scene="bokeh", height=64)
    ours = render(runner, "classic", "default", tmp_path, 96, 1024, 5, scene="bokeh", height=64)
    assert_matches_cycles(ours, cycles, mean_tolerance=0.03)


# The same lens on an equirectangular camera: focused on a sphere, with the aperture across each ray as
# Cycles lays it (turned triangle, anamorphic ratio: a lens basis the other way round flips every bokeh).
def test_panoramic_depth_of_field_matches_cycles(tmp_path):
    cycles = render("bpy5", "cycles", "equirectangular_bokeh", tmp_path, 96, 1024, 1, scene="bokeh", height=64)
    ours = render("blender34", "classic", "equirectangular_bokeh", tmp_path, 96, 1024, 5, scene="bokeh", height=64)
    assert_matches_cycles(ours, cycles, mean_tolerance=0.03)
