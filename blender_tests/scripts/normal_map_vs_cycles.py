"""The Cornell box with normal maps, rendered by ADRRS (the add-on) or by Cycles in this Blender, to an
EXR written by Blender. Variant 'tangent': the floor a glossy Principled BSDF with a tangent-space normal
map of bumps (a float image, Non-Color, repeated twice); a smooth UV sphere a Diffuse and a Glossy BSDF
mixed, both with the same map at strength 0.7 (its tangents turn around the sphere). Variant 'spaces':
the same bumps in world space on the floor, and on two glossy panels turned towards the camera in object
space and in Blender's object space (y and z flipped in the image): a map read in the wrong space, or
without the object's rotation, points the panels' normals up or away. Variant 'bump': Bump nodes, the
floor a glossy Principled bumped by a height image (Non-Color float) and the sphere's Diffuse + Glossy by
an inverted Bump at strength 0.7 over the normal map of the same bumps (an 8-bit sRGB height image: the
gradient through the decoding), the map's Color a MixRGB of the image towards flat (a node graph), and the
short block a Diffuse BSDF bumped by a Noise Texture of its Object coordinates (a procedural height: no
image, no UVs). Arguments: variant, renderer (cycles | classic | adrrs), output path,
size, samples, max_depth, seed, tmp."""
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


def bump_heights(size=32, cells=2, amplitude=0.4):
    """The height field 0.5 + amplitude sin(2 pi cells u) sin(2 pi cells v) as grey texels."""
    u = (np.arange(size) + 0.5) / size
    uu, vv = np.meshgrid(u, u)
    h = 0.5 + amplitude * np.sin(2 * math.pi * cells * uu) * np.sin(2 * math.pi * cells * vv)
    return np.concatenate([np.repeat(h[..., None], 3, axis=2), np.ones((size, size, 1))], axis=-1)


def bumped(nodes, links, image, distance, strength=1.0, invert=False, normal=None):
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image, "Linear"
    bump = nodes.new("ShaderNodeBump")
    bump.invert = invert
    bump.inputs["Strength"].default_value, bump.inputs["Distance"].default_value = strength, distance
    links.new(tex.outputs["Color"], bump.inputs["Height"])
    if normal is not None:
        links.new(normal, bump.inputs["Normal"])
    return bump.outputs["Normal"]


def mapped(nodes, links, image, strength, space="TANGENT", flatten=0.0):
    """A Normal Map of the image; flatten > 0: its Color a Mix of the image towards the flat (0.5, 0.5, 1)."""
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image, "Linear"
    normal_map = nodes.new("ShaderNodeNormalMap")
    normal_map.space = space
    normal_map.inputs["Strength"].default_value = strength
    colour = tex.outputs["Color"]
    if flatten > 0.0:
        mix = nodes.new("ShaderNodeMixRGB")
        mix.inputs["Fac"].default_value, mix.inputs["Color2"].default_value = flatten, (0.5, 0.5, 1.0, 1.0)
        links.new(colour, mix.inputs["Color1"])
        colour = mix.outputs["Color"]
    links.new(colour, normal_map.inputs["Color"])
    return normal_map.outputs["Normal"]


def noise_bumped(nodes, links, distance):
    """A Bump whose Height is a Noise Texture of the Object coordinates (procedural: no image, no UVs)."""
    coords, noise, bump = nodes.new("ShaderNodeTexCoord"), nodes.new("ShaderNodeTexNoise"), nodes.new("ShaderNodeBump")
    noise.inputs["Scale"].default_value, noise.inputs["Detail"].default_value = 3.0, 1.0
    bump.inputs["Distance"].default_value = distance
    links.new(coords.outputs["Object"], noise.inputs["Vector"])
    links.new(noise.outputs["Fac"], bump.inputs["Height"])
    return bump.outputs["Normal"]


def glossy_principled(name, color, normal_from):
    mat, nodes, links, out_node = empty_node_material(name)
    principled = nodes.new("ShaderNodeBsdfPrincipled")
    principled.inputs["Base Color"].default_value = (*color, 1.0)
    principled.inputs["Roughness"].default_value = 0.3
    links.new(normal_from(nodes, links), principled.inputs["Normal"])
    links.new(principled.outputs[0], out_node.inputs["Surface"])
    return mat


def diffuse_bumped(name, color, distance):
    """A Diffuse BSDF whose Normal is a Bump of a Noise Texture (its brightness follows each tilt)."""
    mat, nodes, links, out_node = empty_node_material(name)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*color, 1.0)
    links.new(noise_bumped(nodes, links, distance), diffuse.inputs["Normal"])
    links.new(diffuse.outputs[0], out_node.inputs["Surface"])
    return mat


def image_of(name, texels):
    image = save_image(name, texels.shape[1], texels.shape[0], texels, True, tmp)
    image.colorspace_settings.name = "Non-Color"
    return image


def panel(name, location, turn, material):
    """A 0.5 x 0.5 plane stood up to face the camera (-y), turned by `turn` radians about z."""
    bpy.ops.mesh.primitive_plane_add(size=0.5, location=location, rotation=(math.pi / 2, 0.0, turn))
    obj = bpy.context.active_object
    obj.name = name
    obj.data.materials.append(material)


def mixed_sphere(normal_from):
    """A smooth UV sphere, Diffuse and Glossy mixed, both with the Normal that normal_from builds."""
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
    normal = normal_from(nodes, links)
    links.new(normal, diffuse.inputs["Normal"])
    links.new(normal, glossy.inputs["Normal"])
    links.new(diffuse.outputs[0], mix.inputs[1])
    links.new(glossy.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], out_node.inputs["Surface"])
    sphere.data.materials.append(sphere_mat)


variant, renderer, out, size, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
bumps = bump_normals()
image = image_of("bumps", bumps)
floor = bpy.data.objects["floor"]
set_floor_uvs(floor, 1.0 if variant == "bump" else 2.0)

if variant == "tangent":
    floor.data.materials[0] = glossy_principled("bumpy_floor", (0.6, 0.55, 0.5),
                                                lambda nodes, links: mapped(nodes, links, image, 1.0))
    mixed_sphere(lambda nodes, links: mapped(nodes, links, image, 0.7))
elif variant == "bump":
    heights = image_of("heights", bump_heights())
    srgb_heights = save_image("heights_srgb", 32, 32, bump_heights(32), False, tmp)  # 8 bits, left sRGB
    floor.data.materials[0] = glossy_principled("bumpy_floor", (0.6, 0.55, 0.5),
                                                lambda nodes, links: bumped(nodes, links, heights, 0.2))
    mixed_sphere(lambda nodes, links: bumped(nodes, links, srgb_heights, 0.15, 0.7, True,
                                             mapped(nodes, links, image, 1.0, flatten=0.6)))
    bpy.data.objects["short_block"].data.materials[0] = diffuse_bumped("noise_bumped", (0.8, 0.75, 0.6), 0.4)
elif variant == "spaces":
    # The floor's normal is world +z and the planes' object +z, as the bumps' blue channel is.
    flipped = bumps.copy()
    flipped[..., 1:3] = 1.0 - flipped[..., 1:3]  # 2t - 1 negated in y and z
    flipped_image = image_of("bumps_flipped", flipped)
    floor.data.materials[0] = glossy_principled("world_floor", (0.6, 0.55, 0.5),
                                                lambda nodes, links: mapped(nodes, links, image, 1.0, "WORLD"))
    panel("object_panel", (-0.45, -0.3, 0.45), 0.5,
          glossy_principled("object_map", (0.2, 0.35, 0.6), lambda n, lk: mapped(n, lk, image, 1.0, "OBJECT")))
    panel("blender_object_panel", (0.45, -0.4, 0.45), -0.4,
          glossy_principled("blender_object_map", (0.6, 0.5, 0.2),
                            lambda n, lk: mapped(n, lk, flipped_image, 0.8, "BLENDER_OBJECT")))
else:
    raise ValueError(f"unknown variant {variant!r}")
render_and_report(scene, renderer, out, samples, max_depth, seed)
