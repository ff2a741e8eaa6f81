"""Save a scene builder's scene as a .blend of this Blender's version (3.4 cannot open 5.0 files).
Arguments: scene module, output .blend, width, height, last frame. No add-on needed: `-E ADRRS` on the
render command line picks the engine."""
import importlib
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402
import bpy  # noqa: E402

from tools.blender_scene import build_in_blender  # noqa: E402

name, out, width, height, last_frame = _bootstrap.script_args()
scene = build_in_blender(importlib.import_module(f"scenes.{name}").build(int(width), int(height)))
scene.frame_start, scene.frame_end = 1, int(last_frame)
bpy.ops.wm.save_as_mainfile(filepath=out)
_bootstrap.report(blender=bpy.app.version_string, output=out)
