"""The Cornell box with image textures (_textured.py), rendered by ADRRS (the add-on) or by Cycles in this
Blender, to an EXR written by Blender. Arguments: renderer (cycles | classic | adrrs), output path, size,
samples, max_depth, seed, tmp."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from _textured import texture_cornell_box  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

renderer, out, size, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
texture_cornell_box(tmp)
render_and_report(scene, renderer, out, samples, max_depth, seed)
