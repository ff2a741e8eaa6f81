"""The Cornell box with normal maps, rendered by ADRRS (the add-on) or by Cycles in this Blender, to an
EXR written by Blender. The floor: a glossy Principled BSDF with a tangent-space normal map of bumps
(a float image, Non-Color, repeated twice); a smooth UV sphere: a Diffuse and a Glossy BSDF mixed, both
with the same map at strength 0.7 (its tangents turn around the sphere). Arguments: renderer
(cycles | classic | adrrs), output path, size, samples, max_depth, seed, tmp."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from _textured import empty_node_material, save_image, set_floor_uvs  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402


def bump_normals(size=64, cells=4, slope=0.5):
    """Tangent-space normals of the height field sin(2 pi cells u) sin(2 pi cells v) / (2 pi cells), as
    texels (n + 1) / 2: tilts of up to atan(slope) in u and v."""
    u = (np.arange(size) + 0.5) / size
    uu, vv = np.meshgrid(u, u)  # rows are v (bottom to top, as Blender stores them)
    a, b = 2 * math.pi * cells * uu, 2 * math.pi * cells * vv
    n = np.stack([-slope * np.cos(a) * np.sin(b), -slope * np.sin(a) * np.cos(b), np.ones_like(a)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.concatenate([(n + 1.0) / 2.0, np.ones((size, size, 1))], axis=-1)


def mapped(nodes, links, image, strength):
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image, "Linear"
    normal_map = nodes.new("ShaderNodeNormalMap")
    normal_map.space = "TANGENT"
    normal_map.inputs["Strength"].default_value = strength
    links.new(tex.outputs["Color"], normal_map.inputs["Color"])
    return normal_map.outputs["Normal"]


renderer, out, size, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
image = save_image("bumps", 64, 64, bump_normals(), True, tmp)
image.colorspace_settings.name = "Non-Color"

floor = bpy.data.objects["floor"]
set_floor_uvs(floor, 2.0)
floor_mat, nodes, links, out_node = empty_node_material("bumpy_floor")
principled = nodes.new("ShaderNodeBsdfPrincipled")
principled.inputs["Base Color"].default_value = (0.6, 0.55, 0.5, 1.0)
principled.inputs["Roughness"].default_value = 0.3
links.new(mapped(nodes, links, image, 1.0), principled.inputs["Normal"])
links.new(principled.outputs[0], out_node.inputs["Surface"])
floor.data.materials[0] = floor_mat

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.3, location=(-0.4, -0.55, 0.3), segments=48, ring_count=24)
sphere = bpy.context.active_object
bpy.ops.object.shade_smooth()
sphere_mat, nodes, links, out_node = empty_node_material("bumpy_sphere")
diffuse, glossy = nodes.new("ShaderNodeBsdfDiffuse"), nodes.new("ShaderNodeBsdfGlossy")
diffuse.inputs["Color"].default_value = (0.2, 0.35, 0.6, 1.0)
glossy.inputs["Roughness"].default_value = 0.25
glossy.distribution = "GGX"
mix = nodes.new("ShaderNodeMixShader")
mix.inputs["Fac"].default_value = 0.4
normal = mapped(nodes, links, image, 0.7)
links.new(normal, diffuse.inputs["Normal"])
links.new(normal, glossy.inputs["Normal"])
links.new(diffuse.outputs[0], mix.inputs[1])
links.new(glossy.outputs[0], mix.inputs[2])
links.new(mix.outputs[0], out_node.inputs["Surface"])
sphere.data.materials.append(sphere_mat)
render_and_report(scene, renderer, out, samples, max_depth, seed)
