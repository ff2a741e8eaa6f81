"""The viewport's Rendered shading without a window, in both Blenders (bpy 5.0 and `blender -b` 3.4): the
view -> camera mapping gives F12's rays when looking through the camera, a ViewportRender runs from
coarse levels to its full sample count with ADRRS training restarted, and each depsgraph update re-reads
only what changed (facts from scripts/viewport_checks.py). The same code in a real window:
test_gui.py."""
import numpy as np
import pytest

from blender_helpers import BLENDERS



@pytest.fixture(params=sorted(BLENDERS))
def viewport(request, tmp_path):
    return lambda check: BLENDERS[request.param]("viewport_checks.py", check, tmp_path)


def test_camera_view_traces_the_rays_f12_traces(viewport):
    """The view camera built from the camera's projection matrix (what the viewport draws) against the
    exported F12 camera: same size, and the same seed renders the same image up to float rounding of
    the ray directions (below 1e-4 per pixel, where pixels reach 17 at the lamp; a wrong fov, shift or fit
    moves whole rows)."""
    r = viewport("camera_mapping")
    for name in ("perspective", "vertical_fit_shift", "portrait_auto", "orthographic_shift"):
        case = r[name]
        assert case["f12"] == case["view"], name
        assert case["different_pixels"] == 0.0 and case["max_abs_diff"] < 1e-4, (name, case)
        assert case["mean_f12"] > 0.01


def test_looking_through_a_panoramic_camera_draws_its_panorama_on_the_frame(viewport):
    """As Cycles: the panorama mapped onto the camera frame, whatever the region around it. Inside the
    frame the region's rays are F12's (up to the float error of the frame's corners, projected)."""
    r = viewport("panorama_view")
    assert r["projection"] == "panoramic" and r["size"] == [96, 64]
    assert r["frame"] == pytest.approx([24, 16, 72, 48], abs=1e-3)
    assert r["valid_agree"] > 0.99 and r["valid_share"] > 0.5
    assert r["max_dir_diff"] < 1e-4 and r["clip"] == pytest.approx([0.3, 0.3])


def test_viewport_refines_from_coarse_levels_to_its_samples_with_adrrs(viewport):
    r = viewport("progressive")
    assert r["error"] is None
    assert r["levels"] == [4, 2, 1]  # 320 x 240: the first level at most 16384 pixels
    assert r["shapes"][:3] == [[60, 80], [120, 160], [240, 320]] and all(s == [240, 320] for s in r["shapes"][2:])
    assert r["spp"] == 24 and r["passes"] == 24  # one sample per pixel per pass
    assert r["training_samples"] == 19 and r["decisions"] > 0  # 15% of the 128 F12 samples, then ADRRS decides
    statuses = r["statuses"]
    training = [s for s in statuses if "Training" in s and "classic roulette" in s]
    deciding = [s for s in statuses if "ADRRS roulette and splitting" in s]
    assert statuses[0].startswith("ADRRS | Preview at 1/") and training and deciding
    assert statuses.index(training[-1]) < statuses.index(deciding[0])
    assert r["counts_before_stop"]["alive"] >= 1 and r["counts_after_stop"] == {"alive": 0, "running": 0}
    # Same expected image as an F12 classic render of the same view (16x16 tile means, both 24 spp): the
    # difference of two independent estimates; the tile means of a 24-spp image of this scene have
    # relative standard errors of a few percent, so 15% on the image mean and 50% per tile are loose.
    assert abs(r["mean"] / r["reference_mean"] - 1) < 0.15
    ours, ref = np.array(r["tile_means"]), np.array(r["reference_tile_means"])
    bright = ref > 0.05
    assert np.all(np.abs(ours[bright] / ref[bright] - 1) < 0.5)


def test_each_update_reexports_only_what_changed(viewport):
    r = viewport("updates")
    s = r["steps"]
    assert s["first"]["meshes_read"] == 7 and s["first"]["core_scene"] == "built"
    # An update that changed nothing: nothing re-read, no restart.
    assert s["nothing"]["meshes_read"] == 0 and s["nothing"]["core_scene"] == "kept" and not s["nothing"]["restarted"]
    # A moved object: no mesh re-read (its placement changed), the BVH rebuilt.
    assert s["move"]["meshes_read"] == 0 and s["move"]["core_scene"] == "rebuilt" and s["move"]["restarted"]
    # A material change: the BVH stays, materials swapped; the image changes.
    assert s["recolour"]["core_scene"] == "shading replaced" and s["recolour"]["restarted"]
    assert s["recolour"]["meshes_read"] == 0  # Blender 5 flags the meshes of its users, shading only
    assert r["geometry_builds"][2] == 1 and s["recolour"]["mean"] != s["move"]["mean"]
    # A mesh edit: that mesh alone re-read.
    assert s["edit_mesh"]["meshes_read"] == 1 and s["edit_mesh"]["meshes_reused"] == 6
    # A setting: same scene, new image.
    assert s["settings"]["core_scene"] == "kept" and s["settings"]["settings_changed"] and s["settings"]["restarted"]
    # Moving the scene camera while not looking through it changes nothing the viewport renders.
    assert not s["camera_object"]["restarted"]
    assert all(step["error"] is None for step in s.values())


def test_camera_view_renders_the_render_region_inside_the_frame(viewport):
    """Output > Render Region x 0.25-0.75, y 0.5-1 (the top half) of a 64 x 48 frame, through the camera:
    the viewport's border is F12's to within a pixel at each edge (F12 truncates like Blender, the
    viewport rounds outwards so the border is always covered), and the pixels they share are the same."""
    r = viewport("camera_border")
    assert r["f12_border"] == [16, 0, 48, 24]
    assert all(abs(a - b) <= 1 for a, b in zip(r["f12_border"], r["view_border"])), r
    assert r["overlap_pixels"] >= 31 * 23 and r["overlap_max_abs_diff"] < 1e-4, r


def test_the_gpu_calls_the_viewport_draws_with_exist(viewport):
    r = viewport("gpu_api")
    assert r["missing"] == [], r
