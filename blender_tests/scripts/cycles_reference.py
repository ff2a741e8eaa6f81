"""Render a scene builder's scene with Cycles (reference settings) to an EXR.
Arguments: scene module name (in scenes/), output path, width, height, samples, max_depth, seed."""
import importlib
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from tools.blender_scene import build_in_blender, configure_cycles_reference, render_to_exr  # noqa: E402

name, out, width, height, samples, max_depth, seed = _bootstrap.script_args()
spec = importlib.import_module(f"scenes.{name}").build(int(width), int(height))
scene = build_in_blender(spec)
configure_cycles_reference(scene, int(samples), int(max_depth), int(seed))
render_to_exr(scene, out)
_bootstrap.report(blender=bpy.app.version_string, output=out)
