"""The Cornell box with transparency, rendered by ADRRS (the add-on) or by Cycles in this Blender, to an EXR
written by Blender (RGBA, Film > Transparent on, the camera's view widened past the box's edges into the
empty world): a pane between the camera and the box mixing a white Diffuse with a tinted Transparent BSDF
(Mix 0.35), reaching past the box's opening (film alpha between 0 and 1 there); a leaf-like cut-out in the
box, a green Principled whose Alpha is an 8-bit image's Alpha output (round holes with soft edges),
casting dappled shadows; a fence under the light, Mix of Transparent and a red Diffuse by a greyscale
image's Color; a cube, a blue Principled with Alpha 0.4. Arguments: renderer (cycles | classic | adrrs),
output path, size, samples, max_depth, seed, tmp."""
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
from _textured import empty_node_material, save_image  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402


def holes(size=32, cells=3):
    """RGBA: green-ish colour, alpha 0 inside round holes on a grid of cells x cells, 1 around them."""
    u = (np.arange(size) + 0.5) / size
    uu, vv = np.meshgrid(u, u)
    fu, fv = (uu * cells) % 1.0 - 0.5, (vv * cells) % 1.0 - 0.5
    alpha = np.clip((np.hypot(fu, fv) - 0.28) / 0.08, 0.0, 1.0)
    colour = np.stack([0.2 + 0.3 * uu, 0.5 + 0.2 * vv, 0.1 * np.ones_like(uu)], axis=-1)
    return np.concatenate([colour, alpha[..., None]], axis=-1)


def stripes(size=16):
    """Greyscale stripes along u, from 0 to 1 and back (the fence's Mix factor)."""
    u = (np.arange(size) + 0.5) / size
    g = np.tile(0.5 + 0.5 * np.cos(2 * math.pi * 2 * u)[None, :], (size, 1))
    return np.concatenate([np.repeat(g[..., None], 3, axis=2), np.ones((size, size, 1))], axis=-1)


def plane(name, location, rotation, size, material):
    bpy.ops.mesh.primitive_plane_add(size=size, location=location, rotation=rotation)
    obj = bpy.context.active_object
    obj.name = name
    obj.data.materials.append(material)
    return obj


def image_node(nodes, image):
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image, "Linear"
    return tex


def pane_material():
    mat, nodes, links, out = empty_node_material("pane")
    diffuse, transparent = nodes.new("ShaderNodeBsdfDiffuse"), nodes.new("ShaderNodeBsdfTransparent")
    diffuse.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    transparent.inputs["Color"].default_value = (0.9, 0.6, 0.3, 1.0)
    mix = nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.65  # 0.35 diffuse, 0.65 transparent
    links.new(diffuse.outputs[0], mix.inputs[1])
    links.new(transparent.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], out.inputs["Surface"])
    return mat


def leaf_material(image):
    mat, nodes, links, out = empty_node_material("leaf")
    principled = nodes.new("ShaderNodeBsdfPrincipled")
    principled.inputs["Roughness"].default_value = 0.6
    tex = image_node(nodes, image)
    links.new(tex.outputs["Color"], principled.inputs["Base Color"])
    links.new(tex.outputs["Alpha"], principled.inputs["Alpha"])
    links.new(principled.outputs[0], out.inputs["Surface"])
    return mat


def fence_material(image):
    mat, nodes, links, out = empty_node_material("fence")
    transparent, diffuse = nodes.new("ShaderNodeBsdfTransparent"), nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.7, 0.15, 0.1, 1.0)
    mix = nodes.new("ShaderNodeMixShader")
    links.new(image_node(nodes, image).outputs["Color"], mix.inputs["Fac"])
    links.new(transparent.outputs[0], mix.inputs[1])
    links.new(diffuse.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], out.inputs["Surface"])
    return mat


def ghost_material():
    mat, nodes, links, out = empty_node_material("ghost")
    principled = nodes.new("ShaderNodeBsdfPrincipled")
    principled.inputs["Base Color"].default_value = (0.3, 0.4, 0.8, 1.0)
    principled.inputs["Roughness"].default_value = 0.4
    principled.inputs["Alpha"].default_value = 0.4
    links.new(principled.outputs[0], out.inputs["Surface"])
    return mat


renderer, out, size, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
scene.render.film_transparent = True
scene.camera.data.angle *= 1.35  # past the box's edges: the empty world, alpha 0 but for the pane
leaf_image = save_image("holes", 32, 32, holes(), False, tmp)
fence_image = save_image("stripes", 16, 16, stripes(), False, tmp)
fence_image.colorspace_settings.name = "Non-Color"
plane("pane", (0.55, -1.6, 1.35), (math.pi / 2, 0.0, 0.2), 0.9, pane_material())
plane("leaf", (0.1, 0.2, 0.9), (math.pi / 2, 0.0, -0.4), 0.9, leaf_material(leaf_image))
plane("fence", (0.0, 0.0, 1.7), (0.0, 0.0, 0.3), 1.2, fence_material(fence_image))
bpy.ops.mesh.primitive_cube_add(size=0.4, location=(0.45, -0.45, 0.45), rotation=(0.0, 0.0, 0.5))
bpy.context.active_object.data.materials.append(ghost_material())
render_and_report(scene, renderer, out, samples, max_depth, seed)
