"""The production scene (scenes/production.py) rendered by ADRRS (the add-on) or by Cycles in this
Blender, to an EXR written by Blender. Arguments: renderer (cycles | classic | adrrs | none), output
path, width, height, samples, max_depth, seed, tmp (the scene's images are written there)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402, F401

from scenes import production  # noqa: E402
from _compare import render_and_report  # noqa: E402

renderer, out, width, height, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = production.build_in_blender(int(width), int(height), folder=tmp)
render_and_report(scene, renderer, out, samples, max_depth, seed)
