"""The artist's window: Debian's Blender 3.4 started *with a window* under a virtual X server, with the
ADRRS add-on installed from the packaged zip into a fresh profile, driven through one session by
scripts/gui_session.py (Properties tabs with every panel open, Rendered shading in the viewport, F12,
Esc). Blender prints Python errors raised while drawing to stderr and carries on, so every test here
also reads stderr, step by step. Screenshots land in the session's output folder (and, through
`build.py screenshots`, in the README).

Panel contents are also checked without a window, in both Blenders (bpy 5.0 and `blender -b` 3.4): each
ADRRS panel's draw() runs against a recording layout (scripts/panel_layout_probe.py)."""
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import BLENDERS, VirtualDisplay, blender_binary, run_blender_binary
from test_install import build_py, profile_env

SCRIPTS = Path(__file__).resolve().parent / "scripts"
ERROR_PATTERNS = re.compile(r"Traceback|Error|rna_uiItem|property not found|could not be found", re.IGNORECASE)


def run_gui_session(out_dir: Path, tmp: Path) -> tuple:
    """Install the zip into a fresh 3.4 profile, save the Cornell box, run the GUI session; returns
    (result dict, stderr split by step)."""
    exe = blender_binary()
    if not shutil.which("xdotool"):
        message = "no xdotool (Debian: apt-get install xdotool): the GUI tests press keys with it"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must install it")
        pytest.skip(message)
    env = profile_env(tmp / "profile")
    build_py("install", "--blender", exe, env=env)
    blend = tmp / "cornell.blend"
    run_blender_binary("save_scene.py", "cornell_box", blend, 256, 256, 1)
    out_dir.mkdir(parents=True, exist_ok=True)
    xserver = VirtualDisplay(screen_dir=tmp)  # the session reads the Render window off its screen
    with xserver as display:
        env = dict(env, DISPLAY=display, ADRRS_XVFB_SCREEN=xserver.screen_file)
        proc = subprocess.run([exe, str(blend), "--python", str(SCRIPTS / "gui_session.py"), "--", str(out_dir)],
                              capture_output=True, text=True, env=env, timeout=600, cwd=tmp)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("ADRRS_RESULT ")]
    if not lines:
        raise AssertionError(f"the GUI session reported nothing (exit {proc.returncode}):\n{proc.stdout[-3000:]}\n"
                             f"--- stderr ---\n{proc.stderr[-3000:]}")
    result = json.loads(lines[-1][len("ADRRS_RESULT "):])
    by_step, current = {"start": []}, "start"
    for line in proc.stderr.splitlines():
        if line.startswith("ADRRS_STEP "):
            current = line[len("ADRRS_STEP "):]
            by_step.setdefault(current, [])
        else:
            by_step.setdefault(current, []).append(line)
    result["exit_code"] = proc.returncode
    return result, by_step


@pytest.fixture(scope="module")
def gui(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gui")
    out = Path(os.environ.get("ADRRS_GUI_OUT") or tmp / "screenshots")
    result, stderr = run_gui_session(out, tmp)
    (out / "result.json").write_text(json.dumps({"result": result, "stderr": stderr}, indent=1))
    return result, stderr, out


def errors_in(lines):
    return [line for line in lines if ERROR_PATTERNS.search(line)]


def test_session_ran_every_step_with_the_installed_addon(gui):
    result, stderr, _ = gui
    assert result["errors"] == [] and result["exit_code"] == 0, result["errors"]
    assert result["steps"][-1] == "done"
    assert result["engine"] == "ADRRS" and result["blender"].startswith("3.4")
    assert "/profile/scripts/addons/adrrs/" in result["addon_file"]  # the zip's copy, not the repository


def test_every_tab_draws_without_python_errors(gui):
    result, stderr, out = gui
    # Our panels that start closed were opened, so their draw() ran too.
    assert {"ADRRS_PT_advanced", "ADRRS_PT_film", "ADRRS_PT_performance"} <= set(result["opened_panels"])
    tabs = [s for s in result["steps"] if s.startswith("tab ") or s == "render tab again"]
    assert len(tabs) == 8
    for name in tabs:
        assert errors_in(stderr.get(name, [])) == [], f"{name}: " + "\n".join(stderr[name][-20:])
    assert [t["shown"] for t in result["tabs"]] == ["RENDER", "OUTPUT", "VIEW_LAYER", "WORLD", "DATA", "DATA",
                                                     "MATERIAL"]
    assert all(errors_in(lines) == [] for lines in stderr.values()), {k: errors_in(v) for k, v in stderr.items()}
    panels = np.asarray(load_rgb(out / "properties_render_panels.png"))
    assert panels.std() > 10  # panels with widgets, not an empty editor


def test_labels_fit_the_default_properties_width(gui):
    """Blender's property split gives labels 40% of the panel's width; at the default Properties editor
    width, every label we draw must fit there (measured with Blender's UI font at this UI scale). The
    budget: 0.4 x (editor width - 2 x 20 px panel margins) - 8 px padding, in pixels."""
    result, _, _ = gui
    width = result["properties_width"]
    budget = 0.4 * (width - 40) - 8
    too_wide = {label: w for label, w in result["label_widths"].items() if w > budget}
    assert not too_wide, f"labels wider than {budget:.0f} px at a {width} px wide editor: {too_wide}"


def test_viewport_renders_the_cornell_box_through_the_camera(gui):
    result, stderr, _ = gui
    first = result["viewport_first"]
    assert first["error"] is None and first["first_image_seconds"] is not None
    assert first["first_draw_seconds"] is not None and first["first_draw_seconds"] < 1.0
    walls = result["walls"]
    # The red wall on the left, the green one on the right, each a sizeable share of the view.
    assert walls["red"] > 0.02 * walls["pixels"] and walls["green"] > 0.02 * walls["pixels"], walls
    assert walls["red_x"] < walls["width"] / 2 < walls["green_x"], walls
    assert first["updates"][0]["core_scene"] == "built" and first["updates"][0]["meshes_read"] == 7
    assert errors_in(stderr.get("viewport rendered", [])) == []


def test_view_changes_restart_without_exporting(gui):
    result, _, _ = gui
    changes = result["view_changes"]
    assert changes["syncs"] == 0  # orbiting never calls view_update: nothing is exported again
    assert changes["restarts"] >= 1 + len(changes["timings"])
    for t in changes["timings"]:
        # The coarse first level is ready within milliseconds and drawn in the same redraw.
        assert t["restart_to_image"] is not None and t["restart_to_image"] < 0.1, t
        assert t["restart_to_draw"] is not None and t["restart_to_draw"] < 0.1, t


def test_moved_light_and_material_change_update_the_viewport(gui):
    result, _, _ = gui
    move = result["light_move"]
    update = move["update"]
    assert update["meshes_read"] == 0 and update["meshes_reused"] == 7 and update["restarted"], update
    # The emitter moved towards the green (right) wall: the right half brightens relative to the left.
    before, after = move["before"], move["after"]
    assert after["right_mean"] / after["left_mean"] > 1.03 * before["right_mean"] / before["left_mean"], move
    change = result["material_change"]
    assert change["update"]["meshes_read"] == 0 and change["update"]["restarted"], change
    walls = change["walls"]
    assert walls["blue"] > 0.02 * walls["pixels"] and walls["red"] < 0.005 * walls["pixels"], walls
    assert walls["blue_x"] < walls["width"] / 2, walls


def test_leaving_rendered_mode_stops_the_core(gui):
    result, _, _ = gui
    leave = result["leave"]
    assert leave["while_rendering"]["running"] >= 1
    assert leave["after"] == {"alive": 0, "running": 0}, leave
    assert leave["live_renders_with_scene"] == 0


def test_loading_a_file_or_disabling_the_addon_stops_the_viewport(gui):
    result, stderr, _ = gui
    for what in ("reload", "disable"):
        counts = result[what]
        assert counts["while_rendering"]["running"] >= 1, (what, counts)
        assert counts["after"] == {"alive": 0, "running": 0}, (what, counts)
    for name in ("viewport then open file", "viewport then disable add-on"):
        assert errors_in(stderr.get(name, [])) == [], stderr.get(name)


def test_f12_refines_in_the_render_window_and_esc_keeps_the_image(gui):
    result, stderr, out = gui
    assert result["render_window"], "F12 opened no render window"
    f12 = result["f12"]
    assert result["f12_running_before_esc"]
    assert result["busy_thread_loops"] > 0  # the other Python thread ran all through (it must not crash)
    # The middle of the Render window as the X server shows it (mean absolute 8-bit differences): while
    # rendering it shows a new picture twice (the session waits for each, at most 20 s), and each is the
    # Render Result refined, its noise changed (2.4-9.9 measured; a window whose image stayed black, only
    # its text changing, reads 0).
    assert all(d > 0.5 for d in f12["frames_differ"]), f12
    # Esc reaches the engine when Blender's main thread reads the X event (it is busy redrawing under
    # software OpenGL: tenths of a second on a fast machine, seconds on a slow one - measured 4.2 s on
    # this shared machine on a day its rays per second were half the usual); from there the core stops
    # and the image is handed back within a second (ours, held to 1 s). The whole Esc -> job ended
    # includes Blender's own end of the render job.
    assert f12["break_seen_to_finished"] is not None and f12["break_seen_to_finished"] < 1.0, f12
    assert not result["f12_running_after_esc"] and result["esc_to_stop_seconds"] < 6.0, result["esc_to_stop_seconds"]
    assert f12["cancelled"] is True and f12["spp"] >= 1 and f12["display_updates"] >= 2, f12
    assert f12["image_mean"] > 0.05 and f12["kept_mean"] > 30  # the Cornell box, not a black window
    # The image stays on screen after Esc: the last picture, or the pass completed after it (a refinement
    # differs by 2.4-9.9, as above; a black window by about 100).
    assert f12["kept_vs_last"] < 20.0
    assert errors_in(stderr.get("f12", []) + stderr.get("esc", [])) == []


def load_rgb(path):
    import matplotlib.image
    return (matplotlib.image.imread(str(path))[..., :3] * 255.0).round()


# ---- panels without a window, both Blenders --------------------------------------------------------



@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_panels_hold_every_setting(blender, tmp_path):
    r = BLENDERS[blender]("addon_checks.py", "panels_draw", tmp_path)
    drawn = r["drawn"]
    assert set(drawn) == {"ADRRS_PT_sampling", "ADRRS_PT_roulette", "ADRRS_PT_cache", "ADRRS_PT_advanced",
                          "ADRRS_PT_film", "ADRRS_PT_performance", "ADRRS_PT_passes"}
    # The view layer's pass toggles, as Cycles labels them.
    assert [(i["property"], i["label"]) for i in drawn["ADRRS_PT_passes"] if i["kind"] == "prop"] == [
        ("use_pass_z", "Z"), ("use_pass_mist", "Mist"), ("use_pass_normal", "Normal"),
        ("use_pass_position", "Position"), ("use_pass_denoising_data", "Denoising Data"),
        *[(f"use_pass_{kind}_{part}", part.title()) for kind in ("diffuse", "glossy", "transmission")
          for part in ("direct", "indirect", "color")],
        ("use_pass_emit", "Emission"), ("use_pass_environment", "Environment"),
        ("use_pass_cryptomatte_object", "Object"), ("use_pass_cryptomatte_material", "Material"),
        ("use_pass_adrrs_views", "Views")]
    assert all(drawn.values()), {k: v for k, v in drawn.items() if not v}  # no empty panel
    shown = [(i["data"], i["property"]) for items in drawn.values() for i in items if i["kind"] == "prop"]
    ours = sorted(p for d, p in shown if d == "ADRRSRenderSettings")
    assert ours == r["settings"], "every scene.adrrs setting is drawn exactly once"
    # The two settings the product exists to expose, in the panels that open by default.
    assert [i["property"] for i in drawn["ADRRS_PT_roulette"]][:2] == ["rr_mode", "window_width"]
    assert [i["property"] for i in drawn["ADRRS_PT_cache"]][0] == "cache_resolution"
    assert all(i["split"] for items in drawn.values() for i in items if i["kind"] == "prop")  # labels left
    assert r["with_other_engine"] == []  # our panels stay out of other engines' Render tab
