"""Render a bench scene with the light passes on (Diffuse/Glossy/Transmission Direct, Indirect and Color,
Emission, Environment) with Cycles or the ADRRS add-on, into a multilayer EXR Blender writes itself.
Arguments: renderer (cycles | an ADRRS roulette mode), scene (cornell_box | glossy_cornell), output path,
samples, size."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box, glossy_cornell  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender, configure_cycles_reference, use_multilayer_exr  # noqa: E402

renderer, scene_name, out, samples, size = _bootstrap.script_args()
module = {"cornell_box": cornell_box, "glossy_cornell": glossy_cornell}[scene_name]
scene = build_in_blender(module.build(int(size), int(size)))
layer = scene.view_layers[0]
for kind in ("diffuse", "glossy", "transmission"):
    for part in ("direct", "indirect", "color"):
        setattr(layer, f"use_pass_{kind}_{part}", True)
layer.use_pass_emit = layer.use_pass_environment = True
if renderer == "cycles":
    configure_cycles_reference(scene, int(samples), 8, 1)
else:
    enable_addon(prefer_installed=False)
    scene.render.engine = "ADRRS"
    scene.adrrs.samples, scene.adrrs.max_depth, scene.adrrs.rr_mode = int(samples), 8, renderer.upper()
use_multilayer_exr(scene, out)
bpy.ops.render.render(write_still=True)
sockets = []
if bpy.app.version < (4, 0, 0):  # the compositor's Render Layers node offers the engine's passes
    scene.use_nodes = True
    sockets = [o.name for o in scene.node_tree.nodes["Render Layers"].outputs if o.enabled]
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
