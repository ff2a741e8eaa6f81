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
from _compare import prepare_renderer, render_multilayer  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

out, samples, mode = _bootstrap.script_args()
scene = build_in_blender(two_rooms.build_open(64, 32))
prepare_renderer(scene, "adrrs", samples, max_depth=16, roulette=mode)
scene.adrrs.seed = 5
scene.view_layers[0].adrrs.use_pass_adrrs_views = True
sockets = render_multilayer(scene, out)
_bootstrap.report(blender=bpy.app.version_string, output=out, sockets=sockets)
