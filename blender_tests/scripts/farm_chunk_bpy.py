"""Blender 5 (bpy module) as a farm worker: the Cornell box rendered by the add-on with F12's writer into
a multilayer EXR (Blender writes the file and its header; we do not). Arguments: output path, samples,
sample offset, roulette mode."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender, use_multilayer_exr  # noqa: E402

out, samples, offset, mode = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(40, 40))
enable_addon(prefer_installed=False)
scene.render.engine = "ADRRS"
scene.adrrs.samples, scene.adrrs.sample_offset, scene.adrrs.rr_mode = int(samples), int(offset), mode
use_multilayer_exr(scene, out)
bpy.ops.render.render(write_still=True)
_bootstrap.report(blender=bpy.app.version_string, output=out)
