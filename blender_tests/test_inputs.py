"""Values Blender accepts never fail a render (facts from scripts/inputs_checks.py, in the bpy 5.0 module
and `blender -b` 3.4): frame sizes are Blender's own, zero scales and zero/NaN IORs render on, odd lamps
are left out or corrected with a warning naming them, missing images are magenta as in Cycles, and
random legal socket values on every supported node render finite images."""
import numpy as np
import pytest

from blender_helpers import BLENDERS



@pytest.fixture(params=sorted(BLENDERS))
def inputs(request, tmp_path):
    return lambda check: BLENDERS[request.param]("inputs_checks.py", check, tmp_path)


def rendered(case):
    return case["error"] is None and case["rendered"] and case["finite"]


def test_every_frame_size_is_blenders_own(inputs):
    for case in inputs("frame_sizes")["sizes"]:
        assert case["error"] is None and case["engine"] == case["written"], case  # e.g. 1280 x 720 at 70%: 504 rows


def test_objects_scaled_to_zero_are_left_out_and_the_render_goes_on(inputs):
    r = inputs("zero_scale")
    for name in ("axis0_0", "axis1_0", "axis2_0"):
        assert rendered(r[name]), r[name]
        assert any("'short_block' is scaled to zero" in s for s in r[name]["skipped"]), r[name]
    assert rendered(r["axis0_1e-20"])  # tiny but not zero: rendered (it is nearly invisible)


def test_zero_and_nan_ior_render_as_cycles_clamps_them(inputs):
    for name, case in inputs("ior_values").items():
        if name not in ("blender", "blender_version"):
            assert rendered(case), (name, case)


def test_odd_lamps_warn_by_name_and_never_fail(inputs):
    r = inputs("lamps")
    expected = {"sun_nan_angle": "angle is not a number", "sun_zero_scale": "scaled to zero",
                "spot_zero_scale": "scaled to zero", "area_zero_size": "has no area",
                "point_noise_nodes": "varies over the lamp (coordinates)", "point_falloff": "ShaderNodeLightFalloff",
                "point_no_output": "it emits nothing", "point_attribute_nodes": "varies over the lamp (attribute)",
                "point_image_nodes": "varies over the lamp (coordinates, image)"}
    for name, words in expected.items():
        assert rendered(r[name]), (name, r[name])
        assert any(w.startswith("Light 'lamp_") and words in w for w in r[name]["warnings"]), (name, r[name])
    assert rendered(r["point_inf_radius"])
    # A negative strength subtracts light as in Cycles (test_lamps_vs_cycles.py): no warning, it renders.
    assert rendered(r["point_negative"]) and r["point_negative"]["warnings"] == [], r["point_negative"]


def test_missing_images_are_magenta_and_tiles_warn(inputs):
    r = inputs("missing_and_tiled_images")
    diffuse = r["diffuse"]
    assert rendered(diffuse) and any("'missing'" in w and "magenta" in w for w in diffuse["warnings"])
    red, green, blue = diffuse["centre_rgb"]  # the back wall under the warm lamp: magenta x (17, 12, 4)
    assert green < 0.1 * red and blue > 0.1 * red
    env = r["environment"]
    assert rendered(env) and env["mean"] > 0.3  # a magenta world lights the box
    assert any(w.startswith("World:") and "magenta" in w for w in env["warnings"])
    assert rendered(r["udim_generated"])  # no tile files to read: the pixels Blender holds, no failure


def test_udim_tiles_are_read_from_their_files_and_picked_as_in_cycles(inputs):
    udim = inputs("missing_and_tiled_images")["udim_files"]
    assert rendered(udim) and udim["tiles"] == [1001, 1002, 1012], udim
    image = np.array(udim["rgb"])
    colours = {1001: (1, 0, 0), 1002: (0, 0, 1), 1012: (0, 1, 0)}
    checked = 0
    for row in range(8):
        for col in range(16):
            u, v = -1 + 0.25 * (col + 0.5), 2 - 0.25 * (row + 0.5)
            if min(abs(u - round(u)), abs(v - round(v))) < 0.25:
                continue  # next to a tile edge: the pixel filter mixes two tiles
            # Cycles truncates towards zero (u in (-1, 0) reads tile 1001); a UV with no tile is magenta.
            expected = colours.get(1001 + int(u) + 10 * int(v), (1, 0, 1))
            # The plane sees only the white sky: radiance = albedo exactly, up to the sky's sampling noise.
            assert np.allclose(image[row, col], expected, atol=0.02), (row, col, u, v, image[row, col])
            checked += 1
    assert checked >= 16


def test_hair_curves_are_named_in_a_warning(inputs):
    r = inputs("hair")
    if not r["supported"]:
        pytest.skip("this Blender has no hair curves data")
    assert rendered(r) and any("'hair'" in w and "hair curves" in w for w in r["warnings"])


def test_random_legal_socket_values_render(inputs):
    """24 seeded trials over Diffuse, Glossy, Glass, Principled and Emission: every float input at a
    random value in its hard range, its ends, 0 or NaN; colours 0, 1, up to 2 or NaN."""
    for trial in inputs("fuzz_sockets")["trials"]:
        assert rendered(trial), trial


def test_random_legal_lamp_and_world_values_render(inputs):
    """24 seeded trials over point, spot, sun and area lamps: every property the add-on reads at a random
    legal value (hard-range ends, 0, NaN where Blender takes it), random rotation, scales with zeros, and
    the world's Background strength and colour (NaN included)."""
    for trial in inputs("fuzz_lamps_and_world")["trials"]:
        assert rendered(trial), trial


def test_an_emitter_hidden_from_diffuse_rays_stays_visible_with_a_warning(inputs):
    r = inputs("hidden_emitter")
    assert rendered(r) and r["mean"] > 0.05, r
    assert any(w.startswith("Object 'light' emits light") and "diffuse" in w for w in r["warnings"]), r
