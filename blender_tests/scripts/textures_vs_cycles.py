"""The Cornell box with image textures (_textured.py), rendered by ADRRS (the add-on) or by Cycles in this
Blender, to an EXR written by Blender. Arguments: renderer (cycles | classic | adrrs), output path, size,
samples, max_depth, seed, tmp; optionally first the case "cubic" (Cubic and Smart interpolation, Mirror and Clip
extension) or "projection" (Box, Sphere and Tube projections)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from _textured import project_cornell_box, texture_cornell_box  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

args = _bootstrap.script_args()
# An optional first argument names the filtering case: "cubic". Blender 3.4: the floor (8-bit) Cubic,
# Repeat, the back wall (float) Smart, Clip. Blender 5.0 (which has Mirror): the floor Smart, Mirror, the
# back wall Closest, Clip - Cycles 5.0 filters float images sharper than any spline (README: a known
# difference), so its float wall keeps Closest.
case = args.pop(0) if args and args[0] in ("cubic", "projection") else "default"
renderer, out, size, samples, max_depth, seed, tmp = args
scene = build_in_blender(cornell_box.build(int(size), int(size)))
if case == "cubic":
    import bpy
    mirror = "MIRROR" in {i.identifier for i in bpy.types.ShaderNodeTexImage.bl_rna.properties["extension"].enum_items}
    if mirror:
        texture_cornell_box(tmp, floor_filter=("Smart", "MIRROR"), back_filter=("Closest", "CLIP"))
    else:
        texture_cornell_box(tmp, floor_filter=("Cubic", "REPEAT"), back_filter=("Smart", "CLIP"))
elif case == "projection":
    project_cornell_box(tmp)
else:
    texture_cornell_box(tmp)
render_and_report(scene, renderer, out, samples, max_depth, seed)
