"""For test_script_worker.py: reports what the script finds in Blender, then leaves data behind (an
object, a material, a text block, a changed render setting) for the next script to find or not.
Argument: what to do after reporting ('leave', 'raise' or 'crash': a native abort, as a segfault would)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

import bpy  # noqa: E402

(action,) = _bootstrap.script_args()
_bootstrap.report(objects=sorted(o.name for o in bpy.data.objects), texts=len(bpy.data.texts),
                  materials=sorted(m.name for m in bpy.data.materials),
                  resolution_x=bpy.context.scene.render.resolution_x)
if action == "raise":
    raise RuntimeError("worker_probe raised on purpose")
if action == "crash":
    os.abort()
bpy.data.objects.new("left_behind", None)
bpy.data.materials.new("left_behind")
bpy.data.texts.new("left_behind")
bpy.context.scene.render.resolution_x = 77
