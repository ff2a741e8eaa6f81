"""Object visibility against Cycles: the Cornell box (48 x 48) with its short block a holdout (a black,
transparent hole where the camera sees it, still casting shadows and reflecting light), its tall block
hidden from the camera (its shadow and its light stay), and, in the second case, the tall block casting
no shadow; in the third hidden from diffuse rays; in the fourth the floor a mirror and the tall
block (black) hidden from glossy (and transmission) rays. Arguments: case (holdout_camera | shadow | diffuse |
glossy), renderer (cycles | classic | adrrs | none), output,
samples, max_depth, seed."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

case, renderer, out, samples, max_depth, seed = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(48, 48))
short, tall = bpy.data.objects["short_block"], bpy.data.objects["tall_block"]
if case == "holdout_camera":
    short.is_holdout = True
    tall.visible_camera = False
elif case == "shadow":
    tall.visible_shadow = False
elif case == "diffuse":  # bounces pass the tall block (no light from it, none blocked by it); shadows stay
    tall.visible_diffuse = False
elif case == "glossy":  # the floor a mirror that does not show the (black) tall block
    from tools.blender_scene import node_material  # noqa: E402

    def mirror(tree):
        node = tree.nodes.new("ShaderNodeBsdfGlossy")
        node.inputs["Color"].default_value = (0.9, 0.9, 0.9, 1.0)
        node.inputs["Roughness"].default_value = 0.0
        return node
    floor = bpy.data.objects["floor"]
    floor.data = floor.data.copy()
    floor.data.materials.clear()
    floor.data.materials.append(node_material("mirror", mirror))
    def black(tree):  # against the lit room behind it, the block's reflection (or its absence) shows
        node = tree.nodes.new("ShaderNodeBsdfDiffuse")
        node.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        return node
    tall.data = tall.data.copy()
    tall.data.materials.clear()
    tall.data.materials.append(node_material("black", black))
    tall.visible_glossy = False
    tall.visible_transmission = False
else:
    raise SystemExit(f"unknown case {case}")
render_and_report(scene, renderer, out, samples, max_depth, seed)
