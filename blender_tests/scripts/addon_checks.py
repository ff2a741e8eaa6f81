"""Checks of the add-on inside Blender (the bpy 5.0 module or `blender -b` 3.4): the engine, panels,
settings, cancel, progress, errors, reload; and the helpers the other check scripts share (cornell,
render, load_pixels). Usage: addon_checks.py CHECK TMPDIR. Each check reports facts as JSON; the
assertions live in test_addon.py."""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon, engine_module  # noqa: E402
from tools.blender_scene import build_in_blender, use_multilayer_exr  # noqa: E402

checks = _bootstrap.Checks()
check = checks.add


def cornell(width=32, height=32, samples=8):
    scene = build_in_blender(cornell_box.build(width, height))
    scene.render.engine = "ADRRS"
    scene.adrrs.samples = samples
    return scene


def render(scene, path=None):
    """Render with F12's operator; returns (last_render or None, error message or None, seconds)."""
    t0 = time.monotonic()
    error = None
    if path:
        scene.render.filepath = str(path)
        scene.render.image_settings.file_format = "OPEN_EXR"
        scene.render.image_settings.color_depth = "32"
    try:
        bpy.ops.render.render(write_still=bool(path))
    except RuntimeError as e:
        error = str(e)
    return engine_module().last_render, error, time.monotonic() - t0


def load_pixels(path):
    """An EXR read by Blender itself, as (H, W, 4) rows top to bottom."""
    image = bpy.data.images.load(str(path))
    w, h = image.size
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[::-1]


@check
def engine(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    last, error, _ = render(scene, os.path.join(tmp, "cornell.exr"))
    written = load_pixels(os.path.join(tmp, "cornell.exr"))
    import panel_layout_probe  # (lists the panels ADRRS shows)
    return {"engine": scene.render.engine, "error": error, "rendered": last is not None,
            "stats_spp": last["stats"]["samples_per_pixel"] if last else None,
            "max_abs_diff_written_vs_engine": float(np.abs(written - last["image"]).max()) if last else None,
            "image_mean": float(last["image"][..., :3].mean()) if last else None,
            "panels": panel_layout_probe.panels_for("ADRRS"),
            "defaults": {k: getattr(bpy.types.Scene.bl_rna.properties["adrrs"].fixed_type.properties[k], "default",
                                    None)
                         for k in ("samples", "time_limit", "max_depth", "rr_mode", "cache_resolution",
                                   "window_width", "training_budget", "seed", "sample_pattern")}}


@check
def panels_draw(tmp):
    """What each ADRRS panel draws (a recording layout), and the settings it should show."""
    enable_addon(prefer_installed=False)
    scene = cornell()
    import panel_layout_probe
    drawn = panel_layout_probe.draw_adrrs_panels(bpy.context)
    settings = bpy.types.Scene.bl_rna.properties["adrrs"].fixed_type.properties
    engines = bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items.keys()
    scene.render.engine = "CYCLES" if "CYCLES" in engines else "BLENDER_WORKBENCH"
    other_engine = panel_layout_probe.draw_adrrs_panels(bpy.context)
    return {"engine": "ADRRS", "drawn": drawn, "with_other_engine": sorted(other_engine),
            "settings": sorted(k for k in settings.keys() if k not in ("rna_type", "name"))}  # PropertyGroup builtins


@check
def reload(tmp):
    """F8 (Reload Scripts): unregister, reload the package (its submodules in dependency order), register,
    render. Every submodule of the add-on must be reloaded: a stale one keeps old code alive."""
    import pkgutil
    enable_addon(prefer_installed=False)
    package = sys.modules["adrrs"]
    # viewport_draw imports the GPU module, which only view_draw (a window) needs: imported there;
    # oidn_worker is a script the denoiser runs in a child process, never imported into Blender.
    submodules = sorted(m.name for m in pkgutil.iter_modules(package.__path__)
                        if m.name not in ("viewport_draw", "oidn_worker"))
    loaded = [name for name in submodules if f"adrrs.{name}" in sys.modules]

    def defined(name):  # the module's own functions and classes: re-running its code makes new ones
        module = sys.modules[f"adrrs.{name}"]
        return {k: v for k, v in vars(module).items()
                if callable(v) and getattr(v, "__module__", None) == module.__name__}
    before = {name: defined(name) for name in loaded}
    package.unregister()
    package.__spec__.loader.exec_module(package)  # what importlib.reload does, for a module found by path
    package.register()
    stale = [name for name in loaded
             if any(defined(name).get(k) is v for k, v in before[name].items())]
    sys.modules["adrrs.engine"].keep_last_render = True
    last, error, _ = render(cornell())
    return {"submodules": submodules, "loaded": loaded, "stale": stale, "error": error, "rendered": last is not None}


@check
def denoising(tmp):
    """F12 with Denoise on, into a multilayer EXR; then with the denoiser's library made missing."""
    enable_addon(prefer_installed=False)
    exr_file = sys.modules["adrrs"].exr_file
    # 64 x 64: on 32 x 32 the denoiser has too little image around each pixel (its relMSE against the
    # reference only 0.50 of the noisy image's, against 0.16 here, either Blender).
    scene = cornell(64, 64, 256)
    reference = render(scene)[0]["image"][..., :3]
    scene.adrrs.samples = 16
    plain, plain_error, _ = render(scene)
    scene.adrrs.use_denoising = True
    use_multilayer_exr(scene, os.path.join(tmp, "denoised"))
    bpy.ops.render.render(write_still=True)
    last = engine_module().last_render
    channels = {}
    for part in exr_file.read(scene.render.filepath + ".exr"):
        channels.update(part.channels)

    def image(name):  # (H, W, 4), rows top to bottom as the core's
        return np.stack([channels[f"ViewLayer.{name}.{c}"] for c in "RGBA"], axis=-1)

    written_noisy, written_combined = image("Noisy Image"), image("Combined")
    os.environ["ADRRS_OIDN_LIBRARY"] = os.path.join(tmp, "no_such_library.so")
    try:
        missing, missing_error, _ = render(scene)
    finally:
        del os.environ["ADRRS_OIDN_LIBRARY"]
    return {"error": plain_error, "warnings": last["stats"]["warnings"],
            "noisy_pass_is_the_plain_render": bool(np.array_equal(written_noisy, plain["image"])),
            "combined_is_the_denoised_image": bool(np.array_equal(written_combined, last["image"])),
            "denoised_differs": float(np.abs(last["image"][..., :3] - plain["image"][..., :3]).mean()),
            "noisy_error": float(np.mean((plain["image"][..., :3] - reference) ** 2 / (reference ** 2 + 0.01))),
            "denoised_error": float(np.mean((last["image"][..., :3] - reference) ** 2 / (reference ** 2 + 0.01))),
            "mean_ratio": float(last["image"][..., :3].mean() / plain["image"][..., :3].mean()),
            "missing_error": missing_error, "missing_warnings": missing["stats"]["warnings"],
            "missing_keeps_noisy": bool(np.array_equal(missing["image"], plain["image"]))}


@check
def roundtrip(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    values = {"samples": 77, "time_limit": 12.5, "max_depth": 9, "rr_mode": "CLASSIC", "cache_resolution": 123,
              "window_width": 2.5, "training_budget": 0.3, "seed": 42, "max_split": 4.0, "min_survival": 0.1,
              "max_tree_copies": 50, "pixel_filter": "BLACKMAN_HARRIS", "filter_width": 2.0,
              "sample_pattern": "INDEPENDENT", "cache_max_megabytes": 64.0, "use_guiding": True,
              "use_adaptive_sampling": True,
              "adaptive_threshold": 0.05, "adaptive_min_samples": 8}
    for k, v in values.items():
        setattr(scene.adrrs, k, v)
    path = os.path.join(tmp, "roundtrip.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=path)
    loaded = bpy.context.scene
    back = {k: getattr(loaded.adrrs, k) for k in values}
    loaded.adrrs.samples, loaded.adrrs.time_limit = 2, 0.0
    last, error, _ = render(loaded)
    return {"saved": values, "loaded": back, "engine": loaded.render.engine, "error": error,
            "settings": last["settings"] if last else None,
            "guided_samples": last["stats"].get("guided_samples") if last else None}


@check
def adaptive(tmp):
    """F12 with Noise Threshold on (Render -> Sampling), then off: the samples each pixel got."""
    enable_addon(prefer_installed=False)
    scene = cornell(48, 48, samples=256)
    out = {}
    for on in (True, False):
        scene.adrrs.use_adaptive_sampling = on
        scene.adrrs.adaptive_threshold = 0.05
        last, error, seconds = render(scene)
        out["on" if on else "off"] = {"error": error, "seconds": seconds, "adaptive": last["stats"]["adaptive"],
                                      "mean": float(last["image"][..., :3].mean()),
                                      "threshold": last["settings"]["adaptive_threshold"]}
    return out


@check
def cancel(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell(48, 48, samples=1 << 20)
    os.environ["ADRRS_TEST_BREAK_AFTER"] = "2.0"
    try:
        last, error, seconds = render(scene)
    finally:
        del os.environ["ADRRS_TEST_BREAK_AFTER"]
    image = last["image"] if last else None
    return {"error": error, "seconds": seconds, "cancelled": last["cancelled"] if last else None,
            "spp": last["stats"]["samples_per_pixel"] if last else None,
            "min_alpha": float(image[..., 3].min()) if image is not None else None,
            "mean": float(image[..., :3].mean()) if image is not None else None}


@check
def progress(tmp):
    """A 4 s ADRRS render (time limit) with half of it training: what the artist sees meanwhile."""
    enable_addon(prefer_installed=False)
    scene = cornell(64, 64, samples=1 << 16)
    scene.adrrs.time_limit = 4.0
    scene.adrrs.training_budget = 0.5
    last, error, seconds = render(scene)
    timed = {"error": error, "seconds": seconds, "status_log": last["status_log"],
             "display_updates": last["display_updates"], "time_limit_reached": last["stats"]["time_limit_reached"],
             "training_samples": last["stats"]["adrrs"]["training_samples"]}
    # Sample-limited: 2048 samples, half of them training.
    scene = cornell(32, 32, samples=2048)
    scene.adrrs.training_budget, scene.adrrs.time_limit = 0.5, 0.0
    last, error, seconds = render(scene)
    counted = {"error": error, "status_log": last["status_log"],
               "training_samples": last["stats"]["adrrs"]["training_samples"]}
    return {"timed": timed, "counted": counted}


@check
def core_missing(tmp):
    """The repository add-on in a Blender where the core is not importable and no wheels are bundled."""
    enable_addon(prefer_installed=False)
    scene = cornell()
    last, error, _ = render(scene)
    return {"error": error, "rendered": last is not None}


@check
def empty_and_unlit(tmp):
    enable_addon(prefer_installed=False)
    out = {}
    # Only a camera, black world: black image and a warning, no exception.
    scene = cornell()
    for obj in [o for o in scene.objects if o.type != "CAMERA"]:
        bpy.data.objects.remove(obj, do_unlink=True)
    last, error, _ = render(scene)
    out["empty"] = {"error": error, "rendered": last is not None, "max": float(last["image"][..., :3].max()),
                    "skipped": last["stats"].get("skipped"), "warnings": last["stats"]["warnings"]}
    # Only a camera and a grey world: the image is the world's radiance (analytic).
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.25, 0.5, 0.75, 1.0)
    background.inputs["Strength"].default_value = 2.0
    last, error, _ = render(scene)
    out["world_only"] = {"error": error, "mean_rgb": last["image"][..., :3].mean(axis=(0, 1)).tolist(),
                         "std_rgb": last["image"][..., :3].std(axis=(0, 1)).tolist()}
    # The Cornell box with its lamp material made black and a lamp of zero power: black, with a warning.
    scene = cornell()
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    for mat in bpy.data.materials:
        for node in mat.node_tree.nodes if mat.node_tree else ():
            if node.type == "EMISSION":
                node.inputs["Strength"].default_value = 0.0
    dark = bpy.data.lights.new("Point", "POINT")
    dark.energy = 0.0
    light = bpy.data.objects.new("Point", dark)
    scene.collection.objects.link(light)
    last, error, _ = render(scene)
    out["unlit"] = {"error": error, "max": float(last["image"][..., :3].max()), "warnings": last["stats"]["warnings"],
                    "skipped": last["stats"].get("skipped"), "alpha_mean": float(last["image"][..., 3].mean())}
    # No camera: a clear error, the render stops.
    scene.camera = None
    for obj in [o for o in scene.objects if o.type == "CAMERA"]:
        bpy.data.objects.remove(obj, do_unlink=True)
    engine_module().last_render = None
    last, error, _ = render(scene)
    out["no_camera"] = {"error": error, "rendered": last is not None}
    return out


@check
def bad_geometry(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    mesh = bpy.data.meshes.new("broken")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0)], [], [(0, 1, 2), (3, 4, 5)])
    mesh.vertices[1].co = (float("nan"), 0.0, 0.0)
    obj = bpy.data.objects.new("BrokenObject", mesh)
    scene.collection.objects.link(obj)
    last, nan_error, _ = render(scene)
    mesh.vertices[1].co = (1.0, 0.0, 0.0)  # now only a zero-area triangle is left: renders, counted
    last, error, _ = render(scene)
    return {"nan_error": nan_error, "error": error, "rendered": last is not None,
            "degenerate": last["stats"]["scene"]["degenerate_triangles"] if last else None,
            "finite": bool(np.isfinite(last["image"]).all()) if last else None}


if __name__ == "__main__":
    checks.run()
