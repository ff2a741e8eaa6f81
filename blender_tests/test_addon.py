"""The add-on inside both Blenders (the bpy 5.0 module and Debian's `blender -b` 3.4): engine registration,
the written result, settings round trip, cancel, empty/unlit scenes, bad input, export of materials,
instances, normals, UVs and the camera. The facts are gathered by scripts/addon_checks.py."""
import re

import numpy as np
import pytest

from blender_helpers import run_blender_binary, run_bpy_module

BLENDERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


@pytest.fixture(params=sorted(BLENDERS))
def blender(request, tmp_path):
    def run(check, reports_errors=False):
        # Blender 3.4's `blender -b` exits with 1 after a render that reported an error (the bpy module
        # has no exit code for it).
        extra = {"reports_errors": reports_errors} if request.param == "blender34" else {}
        return BLENDERS[request.param]("addon_checks.py", check, tmp_path, **extra)
    return run


def test_engine_is_registered_used_and_writes_the_combined_pass(blender):
    r = blender("engine")
    # Blender silently renders with another engine when ours is missing: check ours really ran.
    assert r["engine"] == "ADRRS" and r["rendered"] and r["error"] is None
    assert r["stats_spp"] == 8 and r["image_mean"] > 0.05
    # The EXR Blender wrote from the Combined pass is exactly the core's scene-linear image.
    assert r["max_abs_diff_written_vs_engine"] == 0.0
    panels = r["panels"]
    assert {"ADRRS_PT_sampling", "ADRRS_PT_roulette", "ADRRS_PT_advanced"} <= set(panels["render"])
    assert "RENDER_PT_color_management" in panels["render"]
    assert {"EEVEE_MATERIAL_PT_surface", "EEVEE_MATERIAL_PT_context_material"} <= set(panels["material"])
    assert "EEVEE_WORLD_PT_surface" in panels["world"]
    assert {"DATA_PT_camera", "DATA_PT_lens", "DATA_PT_light"} <= set(panels["data"])
    assert not any(p.startswith("CYCLES_") for ps in panels.values() for p in ps)
    assert r["defaults"] == {"samples": 128, "time_limit": 0.0, "max_depth": 16, "rr_mode": "ADRRS",
                             "cache_resolution": 32, "window_width": 5.0,
                             "training_budget": pytest.approx(0.15), "seed": 0}


def test_settings_survive_save_and_load(blender):
    r = blender("roundtrip")
    assert r["engine"] == "ADRRS" and r["error"] is None
    for key, value in r["saved"].items():
        assert r["loaded"][key] == pytest.approx(value), key
    s = r["settings"]  # and they reach the core
    assert s["roulette"] == "classic" and s["max_depth"] == 9 and s["cache_resolution"] == 123
    assert s["window_width"] == 2.5 and s["seed"] == 42 and s["pixel_filter"] == "blackman_harris"
    assert s["max_split"] == 4.0 and s["max_tree_copies"] == 50


def test_cancel_stops_within_a_second_and_keeps_a_complete_image(blender):
    r = blender("cancel")  # Esc (the test hook) 2 s into a render of 2^20 samples per pixel
    assert r["error"] is None and r["cancelled"] is True
    assert r["seconds"] < 2.0 + 1.0
    assert r["spp"] >= 1 and r["min_alpha"] == 1.0 and r["mean"] > 0.05  # every pixel has its samples


def test_progress_display_and_stats_line(blender):
    r = blender("progress")
    timed = r["timed"]  # 4 s time limit, half of it training
    assert timed["error"] is None and timed["time_limit_reached"]
    assert timed["seconds"] < 4.0 + 1.5
    assert timed["display_updates"] >= 2  # the Render Result refreshed every second or so
    log = timed["status_log"]
    training_line = r"ADRRS \| Training \d+ \(until 00:02\) \| Sample \d+/65536 \| 00:0\d"
    training = [line for line in log if re.fullmatch(training_line, line)]
    rendering = [line for line in log if re.fullmatch(r"ADRRS \| Sample \d+/65536 \| 00:0\d", line)]
    assert training and rendering and log.index(training[-1]) < log.index(rendering[0])
    assert log[-1].startswith("ADRRS | Done | Sample ")
    # Without a time limit the training passes are known ahead: 1, 1, 2, 4, 8, 16, 16, ... samples up to
    # the 1024 training samples = 6 passes for the first 32, then 62 of 16.
    counted = r["counted"]
    assert counted["error"] is None and counted["training_samples"] == 1024
    passes = [tuple(map(int, m.groups())) for m in
              (re.fullmatch(r"ADRRS \| Training (\d+)/(\d+) \| Sample \d+/2048 \| 00:\d\d", line)
               for line in counted["status_log"]) if m]
    assert passes and all(total == 68 for _, total in passes)
    assert [k for k, _ in passes] == sorted(k for k, _ in passes) and all(1 <= k <= 68 for k, _ in passes)
    assert counted["status_log"][-1] == "ADRRS | Done | Sample 2048/2048 | " + counted["status_log"][-1][-5:]


def test_missing_core_is_reported_to_the_artist():
    r = run_blender_binary("addon_checks.py", "core_missing", "/tmp", reports_errors=True, core_on_path=False)
    assert not r["rendered"]
    assert "render core is not installed" in r["error"] and "build.py package" in r["error"]


def test_particles_and_custom_normals(blender):
    r = blender("particles_and_custom_normals")
    assert r["error"] is None
    # + the particle cube (also visible itself), the emitter plane and the sphere: 3 meshes;
    # + 25 particle instances of the one cube mesh + those 3 objects.
    assert r["export"]["meshes"] == r["base"]["meshes"] + 3
    assert r["export"]["instances"] == r["base"]["instances"] + 25 + 3
    assert r["custom_min_z"] > 0.999  # custom normals (all +Z) are exported as set


def test_empty_and_unlit_scenes_give_the_documented_results(blender):
    r = blender("empty_and_unlit", reports_errors=True)
    assert r["empty"]["error"] is None and r["empty"]["rendered"] and r["empty"]["max"] == 0.0
    assert "no light in the scene" in r["empty"]["skipped"]
    # Nothing but a constant world: every pixel is the world's radiance (colour x strength 2).
    assert r["world_only"]["error"] is None
    assert r["world_only"]["mean_rgb"] == pytest.approx([0.5, 1.0, 1.5], rel=1e-6)
    assert max(r["world_only"]["std_rgb"]) < 1e-6
    unlit = r["unlit"]
    assert unlit["error"] is None and unlit["max"] == 0.0 and unlit["alpha_mean"] == 1.0
    assert "no light in the scene" in unlit["skipped"]
    assert "camera" in r["no_camera"]["error"].lower() and not r["no_camera"]["rendered"]


def test_bad_geometry_is_a_clear_error_or_counted(blender):
    r = blender("bad_geometry", reports_errors=True)
    assert "BrokenObject" in r["nan_error"] and "NaN" in r["nan_error"]
    assert r["error"] is None and r["rendered"] and r["degenerate"] == 1 and r["finite"]


def test_materials_reduce_to_closures_and_emission(blender):
    r = blender("materials")
    m = r["materials"]

    def close(a, b):
        return a == pytest.approx(b, abs=1e-6)

    def only(name):
        closures = m[name]["closures"]
        assert len(closures) == 1, closures
        return closures[0]

    principled = only("principled")
    # Blender 4+ has the layered Principled (Specular IOR Level); 3.x the v1 model.
    assert principled["type"] == ("principled" if r["blender_version"][0] >= 4 else "principled_v1")
    assert close(principled["color"], [0.2, 0.4, 0.6]) and close(m["principled"]["emission"], [0, 0, 0])
    assert close(principled["params"]["ior"], 1.5 if r["blender_version"][0] >= 4 else 1.45)
    assert close(m["principled_emit"]["emission"], [4.0, 2.0, 1.0])  # colour x strength, either socket naming
    assert only("principled_metal")["params"]["metallic"] == 1.0
    assert close(only("diffuse")["color"], [0.1, 0.2, 0.3]) and only("diffuse")["type"] == "diffuse"
    assert m["emission"]["kind"] == "emission" and close(m["emission"]["emission"], [3.0, 3.0, 1.5])
    assert m["emission"]["closures"] == []
    mix = only("mix")  # Mix 0.25: diffuse weighted 0.75, emission 0.25
    assert close(mix["weight"], [0.75] * 3) and close(mix["color"], [0.1, 0.2, 0.3])
    assert close(m["mix"]["emission"], [0.75, 0.75, 0.375])
    assert close(only("add")["weight"], [1.0] * 3) and close(m["add"]["emission"], [3.0, 3.0, 1.5])
    glossy = only("glossy")
    assert glossy["type"] == "glossy" and close(glossy["roughness"], 0.3)
    glass = only("glass")
    assert glass["type"] == "glass" and close(glass["params"]["ior"], 1.33) and close(glass["roughness"], 0.1)
    rough = only("rough_image")
    assert rough["roughness_texture"]["name"] == "roughness_image" and rough["roughness_texture"]["srgb"] is False
    crowded = m["crowded"]["closures"]
    assert [c["type"] for c in crowded] == ["principled"] * 2 or [c["type"] for c in crowded] == ["principled_v1"] * 2
    assert sorted(round(c["weight"][0], 6) for c in crowded) == [0.1, 0.8]  # one of the two 0.1s is left out
    warnings = " ".join(r["warnings"])
    assert "'unsupported'" in warnings and "WaxyNode" in warnings
    assert "'glossy'" not in warnings and "'glass'" not in warnings and "'principled_metal'" not in warnings
    assert "MyNormalMap" in warnings and "'crowded'" in warnings and "left out" in warnings
    assert "'textured'" in warnings and "Checker" in warnings
    assert sum("'unsupported'" in w for w in r["warnings"]) == 1  # one warning per material
    # Image textures: Principled base colour, Diffuse colour (through a Mapping node, noted), mixed.
    tex = only("principled_image")["texture"]
    assert tex == {"name": "base_image", "shape": [2, 4, 3], "dtype": "uint8", "srgb": True, "wrap": "repeat",
                   "filter": "linear"}
    assert only("principled_image")["color"] == [1.0, 1.0, 1.0]
    mapped = only("mapped_image")["texture"]
    assert mapped["wrap"] == "clip" and mapped["filter"] == "linear"  # Cubic is rendered as Linear (noted)
    assert "MyMapping" in warnings and "Cubic interpolation" in warnings
    assert only("missing_image")["texture"] is None and "has no image" in warnings
    mixed = only("mixed_image")
    assert mixed["texture"]["name"] == "mixed_image" and close(mixed["weight"], [0.5] * 3)
    assert close(m["mixed_image"]["emission"], [1.5, 1.5, 0.75])


def test_instances_modifiers_and_visibility(blender):
    r = blender("instances")
    base, export, scene = r["base_export"], r["export"], r["scene"]
    # +1 subdivided cube (render levels 2: 6 x 16 quads) shared by 3 collection instances,
    # +1 triangle shared by 2 linked duplicates and the holdout (it is a hole in the image, placed like
    # any instance); the render-hidden object is left out.
    assert export["meshes"] == base["meshes"] + 2
    assert export["instances"] == base["instances"] + 3 + 2 + 1
    assert export["triangles"] == 24 + 6 * 16 * 2 + 1
    assert scene["instances"] == export["instances"] and r["error"] is None


def test_smooth_normals_and_uvs(blender):
    r = blender("normals_and_uvs")
    assert r["has_normals"] and r["min_cos_normal_radial"] > 0.999  # a smooth sphere's normals are radial
    assert r["has_uvs"] and 0.0 <= r["uv_range"][0] < r["uv_range"][1] <= 1.0
    assert not r["untextured_has_uvs"]  # skipped: no texture reads them
    assert not r["flat_has_normals"]


def test_world_environment_export(blender):
    r = blender("world_environment")
    assert r["has_environment"] and r["has_light"]
    assert r["strength"] == pytest.approx([1.5, 1.5, 1.5])
    assert r["shape"] == [4, 8, 3] and r["dtype"] == "float32" and r["filter"] == "linear"
    # Mapping rotation 90 degrees about Z: world +x goes to the map's +y (rows of the rotation).
    assert np.allclose(r["rotation"], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)
    assert any("SkyMapping" in w and "location" in w for w in r["warnings"])


def test_camera_export(blender):
    r = blender("camera")
    assert r["projection"] == "perspective" and r["fit"] == "vertical"
    assert r["fov"] == pytest.approx(r["expected_fov"], rel=1e-6)
    assert r["shift"] == pytest.approx([0.1, -0.05]) and r["clip"] == pytest.approx([0.5, 50.0])
    assert r["size"] == [20, 15]  # 40 x 30 at 50 %
    # Border x 0.25-0.75, y 0-0.5 (y up) of 20 x 15, truncated like Blender: rows 8-15 from the top.
    assert r["border"] == [5, 8, 15, 15]
    assert r["matrix_column_norms"] == pytest.approx([1.0, 1.0, 1.0])


def test_rerenders_reuse_what_did_not_change(blender):
    """Persistent Data on: the second of two renders skips what the edit in between did not touch, and
    renders exactly (bit for bit) what a fresh render of the edited scene renders, except when it reuses
    training (only the window width changed): then its image is another unbiased estimate (mean within 5%
    at 16 spp on 24x24, a loose bound on noise; core/tests/test_reuse.py tests the unbiasedness)."""
    r = {name: step for name, step in blender("reuse").items() if isinstance(step, dict)}
    joined = {name: " | ".join(step["skipped"]) for name, step in r.items()}
    for step in r.values():
        assert step["fresh_skipped"] == [] or all("export" not in s and "BVH" not in s for s in step["fresh_skipped"])
    u = r["unchanged"]
    assert "7 of 7 meshes unchanged" in joined["unchanged"] and "BVH" in joined["unchanged"] and u["reused_training"]
    assert abs(u["mean"] / u["fresh_mean"] - 1) < 0.05
    w = r["window_width"]
    assert w["reused_training"] and "BVH" in joined["window_width"]
    assert abs(w["mean"] / w["fresh_mean"] - 1) < 0.05
    c = r["cache_resolution"]  # training must be redone, the scene is the same
    assert not c["reused_training"] and "BVH" in joined["cache_resolution"] and c["identical_to_fresh"]
    m = r["moved"]  # a transform: every mesh reused, the BVH rebuilt
    assert "7 of 7 meshes unchanged" in joined["moved"] and "BVH" not in joined["moved"] and m["identical_to_fresh"]
    e = r["edited"]  # the edited wall re-read, the 6 other meshes reused
    assert "6 of 7 meshes unchanged" in joined["edited"] and "BVH" not in joined["edited"] and e["identical_to_fresh"]
    assert not e["reused_training"]
    mat = r["material"]
    # A material edit: the meshes and the BVH stay, only the shading is swapped (and renders what a fresh
    # scene renders, bit for bit); the training is redone.
    assert "BVH: only materials, lamps or the world changed" in joined["material"]
    assert mat["identical_to_fresh"] and not mat["reused_training"]


def test_reload_scripts_reloads_every_module(blender):
    """F8: every submodule of the add-on runs its new code (a module missing from the reload list keeps
    the old one: checked by mutation when written, dropping `reuse` made this fail), and it renders."""
    r = blender("reload")
    assert r["loaded"] == r["submodules"] and r["stale"] == [], r
    assert r["error"] is None and r["rendered"]
