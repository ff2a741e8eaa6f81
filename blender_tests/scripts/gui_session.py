"""An artist's session in Blender 3.4 *with a window* (under a virtual X server), driven from a timer:
the installed ADRRS add-on, the Properties tabs an artist opens, Rendered shading in the viewport, F12
and Esc. Started by blender_tests/test_gui.py as

    blender FILE.blend --python gui_session.py -- OUT_DIR

Esc is a real key press on the X server (xdotool, through the X test extension), so it reaches Blender
the way a keyboard's does (Blender stops renders on Esc as it reads X events). Every step prints
'ADRRS_STEP <name>' to stderr before it runs, so the test can attribute the Python errors Blender prints
while drawing (it prints them and carries on) to the step that drew. Screenshots go to OUT_DIR; the facts
go to stdout as one 'ADRRS_RESULT <json>' line, and Blender quits (exit code 1 if the script failed).
"""
import json
import os
import struct
import subprocess
import sys
import threading
import time
import traceback

import bpy
import numpy as np

OUT = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else os.getcwd()
ENGINE = "ADRRS"
RESULT = {"steps": [], "errors": []}
REDRAW_SECONDS = 0.8  # a window redraw under software OpenGL takes 0.1-0.4 s; give it a few


def step(name):
    print(f"ADRRS_STEP {name}", file=sys.stderr, flush=True)
    RESULT["steps"].append(name)


def addon_module():
    for name in ("adrrs", "bl_ext.user_default.adrrs"):
        if name in sys.modules:
            return sys.modules[name]
    raise RuntimeError("the ADRRS add-on is not loaded (installed and enabled in this profile?)")


def main_window():
    return bpy.context.window_manager.windows[0]


def area_of(kind, window=None):
    window = window or main_window()
    return next((a for a in window.screen.areas if a.type == kind), None)


def screenshot(name, window=None, area=None):
    """Save a screenshot of a window (or one of its areas) as OUT/name.png; returns it as an RGB array."""
    window = window or main_window()
    path = os.path.join(OUT, f"{name}.png")
    override = {"window": window, "screen": window.screen}
    if area is not None:
        override.update(area=area, region=next(r for r in area.regions if r.type == "WINDOW"))
        with bpy.context.temp_override(**override):
            bpy.ops.screen.screenshot_area(filepath=path)
    else:
        area = window.screen.areas[0]
        override.update(area=area)
        with bpy.context.temp_override(**override):
            bpy.ops.screen.screenshot(filepath=path)
    return load_png(path)


# Blender 3.4 (on Python 3.11) corrupts the interpreter when an operator runs under a context override
# while another Python thread holds the GIL: bpy.ops releases the GIL for the operator, whose context
# lookups then ask "is Python active?" of the GIL holder's thread state and read the override's dict
# without the lock. An F12 render runs the engine's Python on the render thread (for about 1% of the
# render: polls and image copies), so this session's override screenshots of the Render window crashed
# it one run in about ten; with a thread that holds the GIL all the time, every run. While F12 renders,
# this session therefore calls no operator: F12 is a key press, and the Render window is read from the
# virtual X server's screen (what the artist would see), outside Blender.
def x_window_pixels(name, window_title):
    """The top-level X window titled window_title as the X server shows it, from Xvfb's screen file
    ($ADRRS_XVFB_SCREEN, an XWD image Xvfb keeps current); saved as OUT/name.png. RGB 0..255, rows top
    to bottom, as screenshot()."""
    geometry = dict(line.split("=") for line in xdotool("getwindowgeometry", "--shell", x_window(window_title)).split())
    x, y, w, h = (int(geometry[k]) for k in ("X", "Y", "WIDTH", "HEIGHT"))
    with open(os.environ["ADRRS_XVFB_SCREEN"], "rb") as f:
        data = f.read()
    header = struct.unpack(">25I", data[:100])  # XWD: 25 big-endian words, then name and colour map
    header_size, depth, width, height, byte_order = header[0], header[3], header[4], header[5], header[7]
    bits_per_pixel, bytes_per_line, colours = header[11], header[12], header[19]
    if depth != 24 or bits_per_pixel != 32 or byte_order != 0:
        raise RuntimeError(f"unexpected Xvfb screen format (depth {depth}, {bits_per_pixel} bits, order {byte_order})")
    start = header_size + 12 * colours
    screen = np.frombuffer(data, np.uint8, height * bytes_per_line, start).reshape(height, bytes_per_line)
    bgrx = screen[:, :4 * width].reshape(height, width, 4)[max(0, y):y + h, max(0, x):x + w]
    rgb = bgrx[..., 2::-1].astype(np.float64)
    save_png(os.path.join(OUT, f"{name}.png"), rgb)
    return rgb


def image_part(rgb):
    """The middle of a Render window picture: inside the Render Result, away from the header and text."""
    h, w = rgb.shape[:2]
    return rgb[h // 4:3 * h // 4, w // 4:3 * w // 4]


def save_png(path, rgb):
    h, w = rgb.shape[:2]
    image = bpy.data.images.new("adrrs_capture", w, h)
    rgba = np.concatenate([rgb[::-1] / 255.0, np.ones((h, w, 1))], axis=2).astype(np.float32)
    image.pixels.foreach_set(rgba.ravel())
    image.filepath_raw, image.file_format = path, "PNG"
    image.save()
    bpy.data.images.remove(image)


def load_png(path):
    image = bpy.data.images.load(path)
    w, h = image.size
    pixels = np.empty(w * h * image.channels, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return (pixels.reshape(h, w, -1)[::-1, :, :3] * 255.0).round()  # rows top to bottom, 0..255


def redraw_all():
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            area.tag_redraw()


def open_all_panels():
    """Re-register the Properties panels ADRRS shows without DEFAULT_CLOSED, so their draw() runs.

    Blender draws the contents of open panels only; several of ours (Advanced, Film, Performance) and
    many of Blender's start closed. The draw code is unchanged, only the panels' initial state."""
    panels = [p for p in bpy.types.Panel.__subclasses__() if getattr(p, "bl_space_type", "") == "PROPERTIES"
              and ENGINE in (getattr(p, "COMPAT_ENGINES", None) or ())]
    by_id = {getattr(p, "bl_idname", p.__name__): p for p in bpy.types.Panel.__subclasses__()}

    def depth(panel):
        parent = getattr(panel, "bl_parent_id", "")
        return 0 if not parent or parent not in by_id else 1 + depth(by_id[parent])

    closed = {p for p in panels if "DEFAULT_CLOSED" in getattr(p, "bl_options", set())}
    # Children of a re-registered panel must be registered again after it.
    todo = set(closed)
    for p in bpy.types.Panel.__subclasses__():
        parent = getattr(p, "bl_parent_id", "")
        while parent in by_id:
            if by_id[parent] in closed:
                todo.add(p)
                break
            parent = getattr(by_id[parent], "bl_parent_id", "")
    ordered = sorted(todo, key=depth)
    for panel in reversed(ordered):
        bpy.utils.unregister_class(panel)
    for panel in ordered:
        if panel in closed:
            panel.bl_options = set(panel.bl_options) - {"DEFAULT_CLOSED"}
        bpy.utils.register_class(panel)
    return sorted(p.__name__ for p in closed)


def label_widths():
    """Widths in pixels of the labels our panels draw (recorded by the panel-draw probe), with Blender's
    UI font at this UI scale, and of Cycles-length reference labels."""
    import blf
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import panel_layout_probe
    scale = bpy.context.preferences.system.ui_scale
    blf.size(0, 11 * scale)  # the UI font size at this scale (the dpi argument of 3.x is deprecated)
    labels = sorted({item["label"] for items in panel_layout_probe.draw_adrrs_panels(bpy.context).values()
                     for item in items if item.get("label")})
    return {label: blf.dimensions(0, label)[0] for label in labels}, scale


def steps():
    """The session, one step after another; each `yield seconds` lets Blender run (draw) meanwhile."""
    yield 1.0
    addon = addon_module()
    core = addon.core_loader.core()
    scene = bpy.context.scene
    RESULT["addon_file"] = addon.__file__
    RESULT["blender"] = bpy.app.version_string
    scene.render.engine = ENGINE  # what picking it in the Render Engine menu does
    RESULT["engine"] = scene.render.engine

    # A lamp (the Cornell box is lit by an emissive quad) so the Light tab has something to draw.
    light_data = bpy.data.lights.new("lamp", "POINT")
    light_data.energy = 5.0
    lamp = bpy.data.objects.new("lamp", light_data)
    lamp.location = (0.0, -0.5, 1.7)
    scene.collection.objects.link(lamp)
    mesh = bpy.data.objects["tall_block"]

    # ---- 1. The Properties editor: every tab ADRRS touches, all panels open ------------------------
    step("open panels")
    RESULT["opened_panels"] = open_all_panels()
    props_area = area_of("PROPERTIES")
    RESULT["properties_width"] = props_area.width
    space = props_area.spaces.active
    tabs = [("RENDER", None), ("OUTPUT", None), ("VIEW_LAYER", None), ("WORLD", None), ("DATA", lamp),
            ("DATA", scene.camera), ("MATERIAL", mesh)]
    for context, obj in tabs:
        name = f"tab {context.lower()}" + (f" ({obj.type.lower()})" if obj else "")
        step(name)
        if obj is not None and bpy.context.view_layer.objects.active != obj:
            bpy.context.view_layer.objects.active = obj
            obj.select_set(True)
            props_area.tag_redraw()
            yield REDRAW_SECONDS  # the editor lists an object's tabs once it has redrawn with it active
        space.context = context
        props_area.tag_redraw()
        yield REDRAW_SECONDS
        shot = name.replace(" ", "_").replace("(", "").replace(")", "")
        screenshot(f"properties_{shot}", area=props_area)
        RESULT.setdefault("tabs", []).append({"tab": context, "shown": space.context})
    step("render tab again")
    space.context = "RENDER"
    props_area.tag_redraw()
    yield REDRAW_SECONDS
    screenshot("properties_render_panels", area=props_area)
    widths, scale = label_widths()
    RESULT["label_widths"], RESULT["ui_scale"] = widths, scale

    # ---- 2. The viewport in Rendered shading, looking through the camera ----------------------------
    step("viewport rendered")
    # Refine until stopped: the checks below probe a running core session, which a render that has
    # reached its samples (1024 by default, seconds on this small box) no longer is.
    scene.adrrs.viewport_samples = 0
    view = area_of("VIEW_3D")
    view_space = view.spaces.active
    view_space.region_3d.view_perspective = "CAMERA"
    view_space.shading.type = "RENDERED"
    view.tag_redraw()
    viewport = addon.viewport
    t0 = time.monotonic()
    while time.monotonic() - t0 < 20.0:
        yield 0.5
        renders = viewport.live()
        if renders and renders[0].session is not None and renders[0].divisor == 1 and \
                renders[0].session.stats()["samples_per_pixel"] >= 2:
            break
    yield REDRAW_SECONDS
    render = viewport.live()[0]
    RESULT["viewport_first"] = {"first_image_seconds": render.first_image_seconds,
                                "first_draw_seconds": render.first_draw_seconds, "status": render.status(),
                                "error": render.error, "updates": list(render.update_log)}
    before = screenshot("viewport_cornell", area=view)
    RESULT["viewport_region"] = region_box(view)
    RESULT["walls"] = wall_stats(before)

    # View changes: orbit a little (out of the camera), several times; nothing is exported again.
    step("viewport view changes")
    from mathutils import Quaternion
    view_space.region_3d.view_perspective = "PERSP"
    yield REDRAW_SECONDS
    syncs_before = len(render.update_log)
    timings = []
    for _ in range(6):
        region_3d = view_space.region_3d
        region_3d.view_rotation = Quaternion((0.0, 0.0, 1.0), 0.04) @ region_3d.view_rotation
        changed = time.monotonic()
        view.tag_redraw()
        yield REDRAW_SECONDS
        timings.append({"restart_to_image": render.first_image_seconds,
                        "restart_to_draw": render.first_draw_seconds,
                        "change_to_draw": (render.first_drawn_at - changed) if render.first_drawn_at else None})
    RESULT["view_changes"] = {"timings": timings, "syncs": len(render.update_log) - syncs_before,
                              "restarts": render.restarts}
    view_space.region_3d.view_perspective = "CAMERA"
    yield 3.0

    # A moved light (the ceiling's emitter) re-exports no mesh and changes the image.
    step("viewport move light")
    before = screenshot("viewport_before_move", area=view)
    emitter = bpy.data.objects["light"]
    emitter.location.x += 0.6
    t0 = time.monotonic()
    yield 4.0
    after = screenshot("viewport_light_moved", area=view)
    RESULT["light_move"] = {"update": render.update_log[-1] if render.update_log else None,
                            "before": wall_stats(before), "after": wall_stats(after),
                            "first_image_seconds": render.first_image_seconds}
    emitter.location.x -= 0.6

    # A material tweak: the red wall turns blue.
    step("viewport material change")
    material = bpy.data.materials["red"]
    node = next(n for n in material.node_tree.nodes if n.type in ("BSDF_DIFFUSE", "BSDF_PRINCIPLED"))
    node.inputs[0].default_value = (0.05, 0.1, 0.7, 1.0)
    yield 4.0
    blue = screenshot("viewport_material_changed", area=view)
    RESULT["material_change"] = {"update": render.update_log[-1] if render.update_log else None,
                                 "walls": wall_stats(blue)}
    node.inputs[0].default_value = (0.63, 0.065, 0.05, 1.0)
    yield 2.0

    # Leaving Rendered shading stops the core and frees what the viewport held.
    step("viewport leave")
    yield from until_running(core)  # the restart after the material is restored has begun
    counts_rendering = core.session_counts()
    view_space.shading.type = "SOLID"
    view.tag_redraw()
    yield 1.5
    RESULT["leave"] = {"while_rendering": counts_rendering, "after": core.session_counts(),
                       "live_renders_with_scene": sum(r.core_scene is not None for r in viewport.live())}

    # ---- 3. F12: the Render Result refines in its window; Esc stops it, the image stays -------------
    step("f12")
    addon.engine.keep_last_render = True  # the checks below read the render's image and statistics
    scene.adrrs.samples = 1 << 16  # far more than the seconds this step waits
    scene.adrrs.time_limit = 0.0
    window = main_window()
    # Another add-on's Python thread, busy all through the render: Blender must not crash (an operator
    # under an override in this step crashed it in every run with this thread; see x_window_pixels).
    busy = {"run": True, "loops": 0}

    def busy_thread():
        while busy["run"]:
            {str(i): [i] for i in range(1000)}
            busy["loops"] += 1
    threading.Thread(target=busy_thread, daemon=True).start()
    yield REDRAW_SECONDS
    # The key an artist presses, over the 3D view (no operator call while it renders: see x_window_pixels).
    press_key(os.path.basename(bpy.data.filepath), "F12", at=(view.x + view.width // 2,
                                                              window.height - view.y - view.height // 2))
    t0 = time.monotonic()
    while len(bpy.context.window_manager.windows) < 2 and time.monotonic() - t0 < 10.0:
        yield 0.1
    render_window = next((w for w in bpy.context.window_manager.windows if w != window), window)
    RESULT["render_window"] = render_window != window
    pointer_to_screen_corner()  # the Render window opens under the pointer: out of its pictures
    yield 2.5
    shots, waits = [x_window_pixels("render_window_0", "Blender Render")], []
    for k in (1, 2):
        # The Render Result shows each pass once every pixel has it, and passes double up to 16 samples:
        # seconds apart on a slow machine. Wait for the next picture (at most 20 s).
        t0 = time.monotonic()
        while True:
            yield 1.0
            shot = x_window_pixels(f"render_window_{k}", "Blender Render")
            if np.any(image_part(shot) != image_part(shots[-1])) or time.monotonic() - t0 > 20.0:
                break
        shots.append(shot)
        waits.append(time.monotonic() - t0)
    RESULT["f12_running_before_esc"] = bpy.app.is_job_running("RENDER")
    step("esc")
    pressed = time.monotonic()
    press_key("Blender Render", "Escape")
    while bpy.app.is_job_running("RENDER") and time.monotonic() - pressed < 5.0:
        yield 0.05
    RESULT["esc_to_stop_seconds"] = time.monotonic() - pressed
    RESULT["f12_running_after_esc"] = bpy.app.is_job_running("RENDER")
    yield REDRAW_SECONDS
    kept = x_window_pixels("render_window_after_esc", "Blender Render")
    busy["run"] = False
    RESULT["busy_thread_loops"] = busy["loops"]
    last = addon.engine.last_render
    shots, kept = [image_part(shot) for shot in shots], image_part(kept)
    RESULT["f12"] = {
        "frames_differ": [float(np.abs(shots[k + 1] - shots[k]).mean()) for k in range(len(shots) - 1)],
        "seconds_to_next_picture": waits,
        "kept_vs_last": float(np.abs(kept - shots[-1]).mean()),
        "kept_mean": float(kept.mean()),
        "cancelled": None if last is None else last["cancelled"],
        "spp": None if last is None else last["stats"]["samples_per_pixel"],
        "display_updates": None if last is None else last["display_updates"],
        "image_mean": None if last is None else float(last["image"][..., :3].mean()),
        "status_log_tail": [] if last is None else last["status_log"][-3:],
        "esc_to_break_seen": None if last is None or last["break_seen_at"] is None else last["break_seen_at"] - pressed,
        "break_seen_to_finished": None if last is None or last["break_seen_at"] is None
        else last["finished_at"] - last["break_seen_at"],
    }
    if not bpy.app.is_job_running("RENDER"):  # the render thread is done with Python: operators are safe
        screenshot("window_after_render")

    # ---- 4. Nothing keeps running: loading a file, disabling the add-on ----------------------------
    step("viewport then open file")
    yield from rendered_viewport()
    RESULT["reload"] = {"while_rendering": core.session_counts()}
    bpy.ops.wm.open_mainfile(filepath=bpy.data.filepath)
    yield 1.0
    RESULT["reload"]["after"] = core.session_counts()
    step("viewport then disable add-on")
    bpy.context.scene.render.engine = ENGINE
    yield from rendered_viewport()
    RESULT["disable"] = {"while_rendering": core.session_counts()}
    module = addon.__name__
    bpy.ops.preferences.addon_disable(module=module)
    yield 1.0
    RESULT["disable"]["after"] = core.session_counts()
    RESULT["disable"]["engine_after"] = bpy.context.scene.render.engine
    step("done")


def rendered_viewport():
    """Switch the 3D view to Rendered shading and wait until a render runs."""
    view = area_of("VIEW_3D")
    view.spaces.active.shading.type = "RENDERED"
    view.tag_redraw()
    viewport = addon_module().viewport
    t0 = time.monotonic()
    while time.monotonic() - t0 < 15.0:
        yield 0.3
        if any(r.session is not None and r.divisor == 1 for r in viewport.live()):
            break  # the full-resolution render runs (not between two coarse levels)


def until_running(core, seconds=10.0):
    """Wait until a core session is rendering (at most `seconds`)."""
    t0 = time.monotonic()
    while core.session_counts()["running"] < 1 and time.monotonic() - t0 < seconds:
        yield 0.1


def xdotool(*args):
    """Runs xdotool on this session's X server; its output."""
    return subprocess.run(["xdotool", *args], capture_output=True, text=True, check=True, timeout=10).stdout


def x_window(title):
    """The newest top-level X window whose title matches `title`."""
    return xdotool("search", "--name", title).split()[-1]


def press_key(window_title, key, at=None):
    """A real key press on the X server, in the newest top-level window titled window_title; with `at`
    (x, y from the window's top left) the pointer moves there first (Blender sends keys to the area
    under the pointer)."""
    window = x_window(window_title)
    if at is not None:
        xdotool("mousemove", "--window", window, str(at[0]), str(at[1]))
    xdotool("windowfocus", "--sync", window, "key", key)


def pointer_to_screen_corner():
    width, height = xdotool("getdisplaygeometry").split()
    xdotool("mousemove", str(int(width) - 1), str(int(height) - 1))


def region_box(area):
    region = next(r for r in area.regions if r.type == "WINDOW")
    return {"x": region.x - area.x, "y": region.y - area.y, "width": region.width, "height": region.height}


def wall_stats(rgb):
    """Where the red and the green wall are in a screenshot: pixel counts and mean x of each."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    red = (r > 90) & (r > 2.0 * g) & (r > 2.0 * b)
    green = (g > 70) & (g > 1.6 * r) & (g > 1.3 * b)
    blue = (b > 70) & (b > 1.6 * r) & (b > 1.3 * g)
    xs = np.arange(rgb.shape[1])[None, :]

    def centre(mask):
        return float((mask * xs).sum() / mask.sum()) if mask.any() else None
    h, w = rgb.shape[:2]
    left, right = rgb[:, : w // 2].mean(), rgb[:, w // 2:].mean()
    return {"red": int(red.sum()), "green": int(green.sum()), "blue": int(blue.sum()), "red_x": centre(red),
            "green_x": centre(green), "blue_x": centre(blue), "width": w, "pixels": h * w,
            "left_mean": float(left), "right_mean": float(right), "mean": float(rgb.mean())}


def run():
    runner = steps()

    def tick():
        try:
            return next(runner)
        except StopIteration:
            finish(0)
        except Exception:
            RESULT["errors"].append(traceback.format_exc())
            traceback.print_exc()
            finish(1)
        return None

    bpy.app.timers.register(tick, first_interval=0.5, persistent=True)  # survives the file load of step 4


def finish(code):
    print("ADRRS_RESULT " + json.dumps(RESULT, default=str), flush=True)
    sys.stdout.flush()
    os._exit(code)  # at once: quitting through the UI would ask about the unsaved file


run()
