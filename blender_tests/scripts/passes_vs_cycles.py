"""Render the Cornell box, plain or textured (_textured.py), with its data passes on (Z, Mist, Normal,
Position, denoising data, Diffuse Color) with Cycles or the ADRRS add-on, into a multilayer EXR Blender
writes itself. Arguments: renderer (cycles | adrrs), output path, samples, scene (plain | textured),
directory for the textures' images."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender, configure_cycles_reference, use_multilayer_exr  # noqa: E402
from _textured import texture_cornell_box  # noqa: E402

renderer, out, samples, variant, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(48, 48))
if variant == "textured":
    texture_cornell_box(tmp)
layer = scene.view_layers[0]
layer.use_pass_z = layer.use_pass_normal = layer.use_pass_position = layer.use_pass_mist = True
layer.use_pass_diffuse_color = True
# The mist rises across the box (the camera is 2.9 to 5 units from its walls), linearly.
scene.world.mist_settings.start, scene.world.mist_settings.depth = 3.0, 2.5
scene.world.mist_settings.falloff = "LINEAR"
if renderer == "cycles":
    configure_cycles_reference(scene, int(samples), 8, 1)
    layer.cycles.denoising_store_passes = True
else:
    enable_addon(prefer_installed=False)
    scene.render.engine = "ADRRS"
    scene.adrrs.samples, scene.adrrs.max_depth = int(samples), 8
    layer.adrrs.use_pass_denoising_data = True
use_multilayer_exr(scene, out)
bpy.ops.render.render(write_still=True)
sockets = []
if bpy.app.version < (4, 0, 0):  # the compositor's Render Layers node offers the engine's passes
    scene.use_nodes = True
    sockets = [o.name for o in scene.node_tree.nodes["Render Layers"].outputs if o.enabled]
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
