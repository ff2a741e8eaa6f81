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
from _compare import prepare_renderer, render_multilayer  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402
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
prepare_renderer(scene, renderer, samples)
if renderer == "cycles":
    layer.cycles.denoising_store_passes = True
else:
    layer.adrrs.use_pass_denoising_data = True
sockets = render_multilayer(scene, out)
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
