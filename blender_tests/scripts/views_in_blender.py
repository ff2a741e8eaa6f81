"""Render the two rooms seen from outside (scenes/two_rooms.build_open) with the ADRRS add-on and its
ADRRS Views on, into a multilayer EXR Blender writes itself. Arguments: output path, samples, roulette
mode (ADRRS | EARS)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import two_rooms  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender, use_multilayer_exr  # noqa: E402

out, samples, mode = _bootstrap.script_args()
scene = build_in_blender(two_rooms.build_open(64, 32))
enable_addon(prefer_installed=False)
scene.render.engine = "ADRRS"
scene.adrrs.samples, scene.adrrs.rr_mode, scene.adrrs.seed = int(samples), mode, 5
scene.view_layers[0].adrrs.use_pass_adrrs_views = True
use_multilayer_exr(scene, out)
bpy.ops.render.render(write_still=True)
sockets = []
if bpy.app.version < (4, 0, 0):  # the compositor's Render Layers node offers the engine's passes
    scene.use_nodes = True
    sockets = [o.name for o in scene.node_tree.nodes["Render Layers"].outputs if o.enabled]
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
