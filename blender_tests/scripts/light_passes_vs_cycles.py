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
from _compare import prepare_renderer, render_multilayer  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

renderer, scene_name, out, samples, size = _bootstrap.script_args()
module = {"cornell_box": cornell_box, "glossy_cornell": glossy_cornell}[scene_name]
scene = build_in_blender(module.build(int(size), int(size)))
layer = scene.view_layers[0]
for kind in ("diffuse", "glossy", "transmission"):
    for part in ("direct", "indirect", "color"):
        setattr(layer, f"use_pass_{kind}_{part}", True)
layer.use_pass_emit = layer.use_pass_environment = True
prepare_renderer(scene, renderer, samples, roulette=renderer.upper())
sockets = render_multilayer(scene, out)
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
