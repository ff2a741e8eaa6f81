"""The common end of the *_vs_cycles scripts: render the built scene with Cycles (reference settings) or
the ADRRS add-on to an EXR Blender writes itself, and report what the tests check."""
import bpy

import _bootstrap
from tools.blender_addon import enable_addon, engine_module
from tools.blender_scene import configure_cycles_reference, use_multilayer_exr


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


def prepare_renderer(scene, renderer: str, samples, max_depth=8, roulette="CLASSIC"):
    """The pass scripts' renderer: Cycles with the reference settings, or the ADRRS add-on."""
    if renderer == "cycles":
        configure_cycles_reference(scene, int(samples), int(max_depth), 1)
        return
    enable_addon(prefer_installed=False)
    scene.render.engine = "ADRRS"
    scene.adrrs.samples, scene.adrrs.max_depth, scene.adrrs.rr_mode = int(samples), int(max_depth), roulette


def render_multilayer(scene, out) -> list:
    """F12 into a multilayer EXR Blender writes itself; the Render Layers node's enabled sockets (Blender
    3.x, where a script can read the compositor's node tree; empty elsewhere)."""
    use_multilayer_exr(scene, out)
    bpy.ops.render.render(write_still=True)
    if bpy.app.version >= (4, 0, 0):
        return []
    scene.use_nodes = True
    return [o.name for o in scene.node_tree.nodes["Render Layers"].outputs if o.enabled]
