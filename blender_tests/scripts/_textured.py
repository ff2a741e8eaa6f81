"""The textured Cornell box the texture and pass comparisons share: the floor with an 8-bit sRGB image
(Diffuse BSDF Color) whose UVs repeat it twice, Linear interpolation; the back wall with a float (linear)
image through a UV Map node, Closest, Extend, UVs reaching past the image."""
import os

import bpy
import numpy as np


def save_image(name, width, height, pixels, float_buffer, tmp):
    image = bpy.data.images.new(name, width, height, alpha=True, float_buffer=float_buffer)
    image.pixels.foreach_set(pixels.astype(np.float32).ravel())
    path = os.path.join(tmp, name + (".exr" if float_buffer else ".png"))
    image.filepath_raw = path
    image.file_format = "OPEN_EXR" if float_buffer else "PNG"
    image.save()
    bpy.data.images.remove(image)
    return bpy.data.images.load(path)


def set_floor_uvs(obj, repeat):
    """The floor lies in z = 0: UVs from x and y, the image repeated `repeat` times."""
    mesh = obj.data
    layer = mesh.uv_layers.new(name="UVMap")
    for loop in mesh.loops:
        co = mesh.vertices[loop.vertex_index].co
        layer.data[loop.index].uv = (repeat * (co.x + 1) / 2, repeat * (co.y + 1) / 2)


def empty_node_material(name):
    """A new material whose node tree holds only its output node: (material, nodes, links, output)."""
    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    return mat, nodes, links, nodes.new("ShaderNodeOutputMaterial")


def textured_material(name, image, interpolation, extension, with_uv_node):
    mat, nodes, links, out_node = empty_node_material(name)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation, tex.extension = image, interpolation, extension
    links.new(tex.outputs["Color"], diffuse.inputs["Color"])
    links.new(diffuse.outputs[0], out_node.inputs["Surface"])
    if with_uv_node:
        uv = nodes.new("ShaderNodeUVMap")
        uv.uv_map = "UVMap"
        links.new(uv.outputs["UV"], tex.inputs["Vector"])
    return mat


def texture_cornell_box(tmp, floor_filter=("Linear", "REPEAT"), back_filter=("Closest", "EXTEND")):
    """Put the two textures on the built Cornell box's floor and back wall (images saved into tmp), with
    these (interpolation, extension) pairs."""
    rng = np.random.default_rng(3)
    pixels8 = np.concatenate([rng.integers(20, 235, size=(16, 16, 3)) / 255.0, np.ones((16, 16, 1))], axis=2)
    floor_image = save_image("floor_tex", 16, 16, pixels8, False, tmp)
    pixelsf = np.concatenate([rng.random((4, 6, 3)) * 0.9, np.ones((4, 6, 1))], axis=2)
    back_image = save_image("back_tex", 6, 4, pixelsf, True, tmp)
    floor, back = bpy.data.objects["floor"], bpy.data.objects["back"]
    set_floor_uvs(floor, 2.0)
    # The back wall lies in the plane y = 1 (x and z vary): UVs from x and z, reaching past [0, 1].
    mesh = back.data
    layer = mesh.uv_layers.new(name="UVMap")
    for loop in mesh.loops:
        co = mesh.vertices[loop.vertex_index].co
        layer.data[loop.index].uv = (-0.2 + 1.4 * (co.x + 1) / 2, -0.1 + 1.2 * co.z / 2)
    floor.data.materials[0] = textured_material("floor_mat", floor_image, *floor_filter, False)
    back.data.materials[0] = textured_material("back_mat", back_image, *back_filter, True)


def projected_material(name, image, projection, coordinates, blend=0.0, scale=1.0):
    """A Diffuse BSDF coloured by an image (Closest, Repeat) under a projection, read at a Texture
    Coordinate output times `scale` (a Mapping node)."""
    mat, nodes, links, out_node = empty_node_material(name)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation, tex.extension = image, "Closest", "REPEAT"
    tex.projection, tex.projection_blend = projection, blend
    coords = nodes.new("ShaderNodeTexCoord")
    if scale == 1.0:
        links.new(coords.outputs[coordinates], tex.inputs["Vector"])
    else:
        mapping = nodes.new("ShaderNodeMapping")
        mapping.inputs["Scale"].default_value = (scale, scale, scale)
        links.new(coords.outputs[coordinates], mapping.inputs["Vector"])
        links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    links.new(tex.outputs["Color"], diffuse.inputs["Color"])
    links.new(diffuse.outputs[0], out_node.inputs["Surface"])
    return mat


def project_cornell_box(tmp):
    """Box, Sphere and Tube projections on the built Cornell box: the turned tall block Box (Object
    coordinates, its faces each one image), a large smooth turned sphere in front Box with a wide blend
    (every blending region of the normal, over texels a few pixels wide), the short block Sphere and the
    floor Tube (Generated). The image
    is 7 x 5 texels, so that no coordinate these surfaces hold everywhere (0.5 on the flat floor's Generated
    z) falls on a texel edge, where rounding would decide the texel."""
    rng = np.random.default_rng(5)
    # Each channel dark or bright: the blend's mixtures differ from either texel.
    pixels = np.concatenate([rng.choice([0.04, 0.9], size=(5, 7, 3)), np.ones((5, 7, 1))], axis=2)
    image = save_image("projected_tex", 7, 5, pixels, False, tmp)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=0.42, location=(0.05, -0.45, 0.45),
                                          rotation=(0.3, 0.0, 0.6))
    sphere = bpy.context.active_object
    sphere.name = "ball"
    for polygon in sphere.data.polygons:
        polygon.use_smooth = True
    sphere.data.materials.append(projected_material("ball_mat", image, "BOX", "Object", 0.6))
    for name in ("tall_block", "short_block"):
        block = bpy.data.objects[name]
        block.data = block.data.copy()  # the blocks share one mesh
    bpy.data.objects["tall_block"].data.materials[0] = projected_material("box_mat", image, "BOX", "Object")
    bpy.data.objects["short_block"].data.materials[0] = projected_material("sphere_mat", image, "SPHERE",
                                                                           "Generated")
    bpy.data.objects["floor"].data.materials[0] = projected_material("tube_mat", image, "TUBE", "Generated")
