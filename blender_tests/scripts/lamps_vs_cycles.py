"""The Cornell box lit by one Blender lamp instead of its emissive quad, rendered by ADRRS (the add-on)
or Cycles in this Blender, to an EXR written by Blender. Arguments: renderer (cycles | classic | adrrs),
lamp case, output path, size, samples, max_depth, seed. A case ending in "_mirror" also makes the tall
block a perfect mirror and the short block a sharp glossy (GGX, roughness 0.15): lamps must then be seen
by BSDF rays (in the mirror) and weighted by MIS against light sampling (in the highlight)."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from tools.blender_scene import build_in_blender, node_material  # noqa: E402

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
# Cases of several lamps: a negative strength subtracts light in Cycles (a darkening lamp an artist
# places by hand); here beside the area lamp it darkens.
GROUPS = {
    "area_and_negative_point": [CASES["area"], ("POINT", (0.3, 0.3, 0.9), (0, 0, 0), (1, 1, 1),
                                                {"energy": -12.0, "shadow_soft_size": 0.1})],
    # A point lamp whose nodes give it a 2700 K Blackbody colour at Emission Strength 1.5, and an area lamp
    # at a Temperature of 4500 K (Blender 4.5+; a plain white one before).
    "blackbody": [("POINT", (-0.3, 0.2, 1.3), (0, 0, 0), (1, 1, 1), {"energy": 20.0, "shadow_soft_size": 0.1}),
                  ("AREA", (0.2, 0.0, 1.95), (0, 0, 0), (1, 1, 1),
                   {"energy": 30.0, "shape": "SQUARE", "size": 0.4, "use_temperature": True, "temperature": 4500.0})],
}


def blackbody_nodes(light, kelvin, strength):
    light.use_nodes = True
    tree = light.node_tree
    emission = next(n for n in tree.nodes if n.type == "EMISSION")
    blackbody = tree.nodes.new("ShaderNodeBlackbody")
    blackbody.inputs["Temperature"].default_value = kelvin
    tree.links.new(blackbody.outputs["Color"], emission.inputs["Color"])
    emission.inputs["Strength"].default_value = strength


renderer, case, out, size, samples, max_depth, seed = _bootstrap.script_args()
mirror = case.endswith("_mirror")
case = case[: -len("_mirror")] if mirror else case
scene = build_in_blender(cornell_box.build(int(size), int(size)))


def glossy_material(name, roughness):
    def build(tree):
        node = tree.nodes.new("ShaderNodeBsdfGlossy")
        node.distribution = "GGX"
        node.inputs["Color"].default_value = (0.9, 0.9, 0.9, 1.0)
        node.inputs["Roughness"].default_value = roughness
        return node
    return node_material(name, build)


if mirror:
    for obj_name, mat in (("tall_block", glossy_material("mirror", 0.0)),
                          ("short_block", glossy_material("sharp", 0.15))):
        obj = bpy.data.objects[obj_name]
        obj.data = obj.data.copy()
        obj.data.materials.clear()
        obj.data.materials.append(mat)
bpy.data.objects.remove(bpy.data.objects["light"], do_unlink=True)
if case == "sun":  # let the sun in
    bpy.data.objects.remove(bpy.data.objects["ceiling"], do_unlink=True)
for n, (kind, location, rotation, scale, settings) in enumerate(GROUPS.get(case, [CASES.get(case)])):
    data = bpy.data.lights.new(f"{case}_{n}", kind)
    for key, value in settings.items():
        if hasattr(data, key) or key not in ("use_temperature", "temperature"):  # (Blender 4.5+)
            setattr(data, key, value)
    if case == "blackbody" and kind == "POINT":
        blackbody_nodes(data, 2700.0, 1.5)
    lamp = bpy.data.objects.new(f"{case}_{n}", data)
    lamp.location, lamp.rotation_euler, lamp.scale = location, rotation, scale
    scene.collection.objects.link(lamp)

render_and_report(scene, renderer, out, samples, max_depth, seed)
