"""The add-on inside both Blenders (the bpy 5.0 module and Debian's `blender -b` 3.4): engine registration,
the written result, panels, settings round trip, cancel, progress and the stats line, a missing core,
empty/unlit scenes, bad geometry, F8 reload. The facts are gathered by scripts/addon_checks.py; the
export's checks are test_export.py's."""
import re

import pytest

from blender_helpers import BLENDERS, run_blender_binary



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
                             "cache_resolution": 16, "window_width": 5.0,
                             "training_budget": pytest.approx(0.15), "seed": 0, "sample_pattern": "SOBOL"}


def test_settings_survive_save_and_load(blender):
    r = blender("roundtrip")
    assert r["engine"] == "ADRRS" and r["error"] is None
    for key, value in r["saved"].items():
        assert r["loaded"][key] == pytest.approx(value), key
    s = r["settings"]  # and they reach the core
    assert s["roulette"] == "classic" and s["max_depth"] == 9 and s["cache_resolution"] == 123
    assert s["window_width"] == 2.5 and s["seed"] == 42 and s["pixel_filter"] == "blackman_harris"
    assert s["max_split"] == 4.0 and s["max_tree_copies"] == 50
    assert s["sample_pattern"] == "independent"  # (not the add-on's default)
    assert s["guiding"] is True and r["guided_samples"] > 0  # classic roulette with path guiding
    assert s["adaptive_threshold"] == pytest.approx(0.05) and s["adaptive_min_samples"] == 8


def test_noise_threshold_stops_converged_pixels(blender):
    r = blender("adaptive")
    on, off = r["on"], r["off"]
    assert on["error"] is None and off["error"] is None
    assert on["threshold"] == pytest.approx(0.05) and off["threshold"] == 0.0
    # On the Cornell box at 0.05 most pixels stop early (the box's walls are smooth), none when off.
    assert on["adaptive"]["min_samples"] > 0 and on["adaptive"]["mean_samples"] < 0.7 * 256
    assert off["adaptive"]["min_samples"] == 0 and off["adaptive"]["mean_samples"] == 256
    assert abs(on["mean"] / off["mean"] - 1) < 0.02  # the same picture (both noisy at 48 x 48)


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
    remaining = r"( \| Remaining:00:0\d)?"  # within the 4 s limit
    training_line = r"ADRRS \| Training \d+ \(until 00:02\) \| Sample \d+/65536 \| 00:0\d" + remaining
    training = [line for line in log if re.fullmatch(training_line, line)]
    rendering = [line for line in log if re.fullmatch(r"ADRRS \| Sample \d+/65536 \| 00:0\d" + remaining, line)]
    assert training and rendering and log.index(training[-1]) < log.index(rendering[0])
    assert log[-1].startswith("ADRRS | Done | Sample ")
    # Without a time limit the training passes are known ahead: 1, 1, 2, 4, 8, 16, 16, ... samples up to
    # the 1024 training samples = 6 passes for the first 32, then 62 of 16.
    counted = r["counted"]
    assert counted["error"] is None and counted["training_samples"] == 1024
    passes = [tuple(map(int, m.groups()[:2])) for m in
              (re.fullmatch(r"ADRRS \| Training (\d+)/(\d+) \| Sample \d+/2048 \| 00:\d\d( \| Remaining:\S+)?", line)
               for line in counted["status_log"]) if m]
    assert passes and all(total == 68 for _, total in passes)
    assert [k for k, _ in passes] == sorted(k for k, _ in passes) and all(1 <= k <= 68 for k, _ in passes)
    assert counted["status_log"][-1] == "ADRRS | Done | Sample 2048/2048 | " + counted["status_log"][-1][-5:]


def test_missing_core_is_reported_to_the_artist():
    r = run_blender_binary("addon_checks.py", "core_missing", "/tmp", reports_errors=True, core_on_path=False)
    assert not r["rendered"]
    assert "render core is not installed" in r["error"] and "build.py package" in r["error"]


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


def test_reload_scripts_reloads_every_module(blender):
    """F8: every submodule of the add-on runs its new code (a module missing from the reload list keeps
    the old one: checked by mutation when written, dropping `reuse` made this fail), and it renders."""
    r = blender("reload")
    assert r["loaded"] == r["submodules"] and r["stale"] == [], r
    assert r["error"] is None and r["rendered"]


def test_denoise_replaces_combined_and_keeps_the_noisy_image(blender):
    r = blender("denoising")
    assert r["error"] is None and r["warnings"] == []
    assert r["noisy_pass_is_the_plain_render"] and r["combined_is_the_denoised_image"]
    # Denoised: nearer a 256-sample render than the 16-sample image (relMSE), and as bright.
    assert r["denoised_differs"] > 0 and r["denoised_error"] < 0.5 * r["noisy_error"], r
    assert abs(r["mean_ratio"] - 1) < 0.02
    # No library: the render still succeeds, says why, and keeps the noisy image.
    assert r["missing_error"] is None and r["missing_keeps_noisy"]
    assert len(r["missing_warnings"]) == 1 and "denoiser (Intel Open Image Denoise) is not installed" in \
        r["missing_warnings"][0]
