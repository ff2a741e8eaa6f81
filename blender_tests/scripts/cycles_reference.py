"""Render a scene builder's scene with Cycles (reference settings) to an EXR.
Arguments: scene module name (in scenes/), output path, width, height, samples, max_depth, seed, and
optionally a time limit in seconds (the benchmarks' equal-time renders; samples 0 = as many as fit).
Reports the seconds the render call took."""
import importlib
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from tools.blender_scene import build_scene_module, configure_cycles_reference, render_to_exr  # noqa: E402

args = _bootstrap.script_args()
name, out, width, height, samples, max_depth, seed = args[:7]
time_limit = float(args[7]) if len(args) > 7 else 0.0
images = tempfile.TemporaryDirectory(prefix="adrrs_scene_")  # a node scene's images, removed at exit
scene = build_scene_module(importlib.import_module(f"scenes.{name}"), width, height, folder=images.name)
# An equal-time benchmark render is Cycles as an artist runs it (light tree on); a reference the
# fastest unbiased way.
configure_cycles_reference(scene, int(samples) or (1 << 24), int(max_depth), int(seed), light_tree=time_limit > 0)
if time_limit > 0:
    scene.cycles.time_limit = time_limit
    scene.render.threads_mode = "AUTO"
t0 = time.monotonic()
render_to_exr(scene, out)
_bootstrap.report(blender=bpy.app.version_string, output=out, seconds=time.monotonic() - t0)
