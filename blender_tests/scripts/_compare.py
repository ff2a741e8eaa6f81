"""The common end of the *_vs_cycles scripts: render the built scene with Cycles (reference settings) or
the ADRRS add-on to an EXR Blender writes itself, and report what the tests check."""
import bpy

import _bootstrap
from tools.blender_addon import enable_addon, engine_module
from tools.blender_scene import configure_cycles_reference


def render_and_report(scene, renderer: str, out: str, samples, max_depth, seed, **extra):
    """renderer: 'cycles', or an ADRRS roulette mode ('none' / 'classic' / 'adrrs')."""
    if renderer == "cycles":
        configure_cycles_reference(scene, int(samples), int(max_depth), int(seed))
    else:
        enable_addon(prefer_installed=False)
        scene.render.engine = "ADRRS"
        props = scene.adrrs
        props.samples, props.max_depth, props.seed = int(samples), int(max_depth), int(seed)
        props.rr_mode = renderer.upper()
        scene.render.image_settings.file_format = "OPEN_EXR"
        scene.render.image_settings.color_depth = "32"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    stats = engine_module().last_render["stats"] if renderer != "cycles" else {}
    _bootstrap.report(blender=bpy.app.version_string, output=out, engine=scene.render.engine,
                      spp=stats.get("samples_per_pixel"), lamps=stats.get("scene", {}).get("lamps"),
                      warnings=stats.get("warnings"), **extra)
