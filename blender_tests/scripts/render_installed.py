"""In a Blender whose user profile has the packaged add-on installed (no repository code on sys.path for
the add-on): load the preferences, render the Cornell box with ADRRS, report where the add-on and core
came from."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

bpy.ops.wm.read_userpref()  # the bpy module does not load preferences by itself
module = next((m for m in ("bl_ext.user_default.adrrs", "adrrs") if m in sys.modules), None)
scene = build_in_blender(cornell_box.build(32, 32))
scene.render.engine = "ADRRS"
scene.adrrs.samples = 16
sys.modules[module].engine.keep_last_render = True  # this script reads the image afterwards
bpy.ops.render.render()
addon = sys.modules[module]
last = addon.engine.last_render
_bootstrap.report(module=module, addon_dir=addon.core_loader.ADDON_DIR, engine=scene.render.engine,
                  spp=last["stats"]["samples_per_pixel"], mean=float(last["image"][..., :3].mean()),
                  core=addon.core_loader.core().__file__)
