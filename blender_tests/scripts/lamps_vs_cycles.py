"""The Cornell box lit by one Blender lamp instead of its emissive quad, rendered by ADRRS (the add-on)
or Cycles in this Blender, to an EXR written by Blender. Arguments: renderer (cycles | classic | adrrs),
lamp case, output path, size, samples, max_depth, seed."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from scenes.blender_scene import build_in_blender  # noqa: E402

# Each case: light type, location, rotation (radians, XYZ Euler), scale, data settings.
CASES = {
    "point": ("POINT", (0.1, 0.0, 1.5), (0, 0, 0), (1, 1, 1), {"energy": 40.0, "shadow_soft_size": 0.15,
                                                               "color": (1.0, 0.8, 0.6)}),
    "point_sharp": ("POINT", (-0.2, 0.2, 1.4), (0, 0, 0), (1, 1, 1), {"energy": 25.0, "shadow_soft_size": 0.0}),
    "spot": ("SPOT", (0.3, -0.2, 1.9), (0.35, 0.2, 0.0), (1.5, 1.0, 1.0),
             {"energy": 120.0, "spot_size": math.radians(70), "spot_blend": 0.3, "shadow_soft_size": 0.05}),
    "sun": ("SUN", (0, 0, 3), (math.radians(25), math.radians(-15), 0), (1, 1, 1),
            {"energy": 2.5, "angle": math.radians(12), "color": (1.0, 0.95, 0.9)}),
    "area": ("AREA", (0.0, 0.1, 1.95), (0.1, 0, 0), (1.2, 1.0, 1.0),
             {"energy": 60.0, "shape": "RECTANGLE", "size": 0.6, "size_y": 0.3}),
    "area_disk_spread": ("AREA", (0.0, 0.0, 1.95), (0, 0, 0), (1, 1, 1),
                         {"energy": 50.0, "shape": "DISK", "size": 0.5, "spread": math.radians(90)}),
}

renderer, case, out, size, samples, max_depth, seed = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
bpy.data.objects.remove(bpy.data.objects["light"], do_unlink=True)
if case == "sun":  # let the sun in
    bpy.data.objects.remove(bpy.data.objects["ceiling"], do_unlink=True)
kind, location, rotation, scale, settings = CASES[case]
data = bpy.data.lights.new(case, kind)
for key, value in settings.items():
    setattr(data, key, value)
lamp = bpy.data.objects.new(case, data)
lamp.location, lamp.rotation_euler, lamp.scale = location, rotation, scale
scene.collection.objects.link(lamp)

render_and_report(scene, renderer, out, samples, max_depth, seed)
