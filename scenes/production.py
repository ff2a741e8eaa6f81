"""The production scene: a small furnished room that uses the artist-facing features together, built with
Blender's own nodes (so it exists only inside Blender: ``build_in_blender``; the core gets it through the
add-on's export, as an artist's scene does).

- Floor: wooden planks, a Principled BSDF whose Base Color is an 8-bit sRGB image and whose Normal is a
  Normal Map node reading a tangent-space normal image (the planks' bevelled edges and grain).
- Back wall: wallpaper, an image repeated along its UV map; side walls plain, the right one Oren-Nayar.
- A car-paint sphere: a red half-metallic Principled BSDF under a smooth coat (Blender 4+; 3.x's
  clearcoat is not rendered, so there the sphere is left uncoated).
- A cushion with sheen: a dark blue Principled with the microfiber sheen (4+; 3.x: its Disney sheen).
- A plant: leaves cut out of quads by an image's alpha (Principled Alpha), on a stem, in a pot.
- Lit by a ceiling area lamp and a small warm point lamp; the camera a 35 mm lens at f/0.5 focused on the
  sphere (a depth of field that blurs the wall and the near floor by a few pixels even at 96 x 64).

Every image is computed here (numpy), saved into a folder and loaded, so both renderers read the same
bytes. Coordinates: metres, Z up; the room spans x in [-2, 2], y in [-1, 3], z in [0, 2.6].
"""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from .spec import look_at

WIDTH, HEIGHT = 192, 128
CAMERA_EYE, SPHERE_CENTRE, SPHERE_RADIUS = (0.25, -0.85, 1.05), (0.45, 1.35, 0.36), 0.36
F_STOP, LENS_MM = 0.5, 35.0
_IMAGE_FOLDERS = []  # default image folders, removed when the process ends


# ---- Images ---------------------------------------------------------------------------------------------

def plank_images(size=256, planks=8):
    """(colour, tangent-space normal) images of planks running along u: rows of warm wood, each plank's
    shade its own, grain stripes along it, bevelled edges between planks (the normal tilts towards v
    there). RGBA floats, rows bottom to top."""
    v, u = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij")
    plank = np.floor(v * planks)
    across = v * planks - plank  # 0..1 across a plank
    shade = 0.75 + 0.25 * np.sin(plank * 2.7 + 1.3)
    grain = 0.85 + 0.15 * np.sin(u * 40.0 + 6.0 * np.sin(plank * 1.9 + v * 9.0))
    colour = np.stack([0.55 * shade * grain, 0.33 * shade * grain, 0.17 * shade * grain], axis=-1)
    edge = 0.15
    tilt = np.where(across < edge, -(1.0 - across / edge),
                    np.where(across > 1.0 - edge, (across - 1.0 + edge) / edge, 0.0))
    tilt_v = 1.5 * tilt + 0.15 * np.sin(u * 40.0 + 6.0 * np.sin(plank * 1.9 + v * 9.0))
    n = np.stack([np.zeros_like(tilt_v), -tilt_v, np.ones_like(tilt_v)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    ones = np.ones((size, size, 1))
    return np.concatenate([colour, ones], axis=-1), np.concatenate([0.5 + 0.5 * n, ones], axis=-1)


def wallpaper_image(size=64):
    """Soft vertical stripes with a small diamond pattern: RGBA floats."""
    v, u = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij")
    stripe = 0.5 + 0.5 * np.cos(2.0 * np.pi * u * 2.0)
    diamond = (np.abs(u * 4 % 1 - 0.5) + np.abs(v * 4 % 1 - 0.5)) < 0.18
    r = 0.62 + 0.12 * stripe - 0.15 * diamond
    g = 0.58 + 0.10 * stripe - 0.10 * diamond
    b = 0.48 + 0.05 * stripe + 0.05 * diamond
    return np.stack([r, g, b, np.ones_like(r)], axis=-1)


def leaf_image(size=128):
    """A leaf on a transparent background: a pointed oval along u in alpha, green with a lighter vein."""
    v, u = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij")
    half_width = 0.42 * np.sin(np.pi * np.clip(u, 0.0, 1.0)) ** 0.8
    inside = np.abs(v - 0.5) < half_width
    vein = np.abs(v - 0.5) < 0.02
    r = np.where(vein, 0.35, 0.12)
    g = np.where(vein, 0.55, 0.38)
    b = np.where(vein, 0.2, 0.08)
    return np.stack([r, g, b, inside.astype(float)], axis=-1)


def _save_image(bpy, name, pixels, colour_space, folder):
    """An 8-bit PNG of RGBA float pixels in folder, loaded back (the bytes both renderers read)."""
    h, w = pixels.shape[:2]
    image = bpy.data.images.new(name, w, h, alpha=True, float_buffer=False)
    image.pixels.foreach_set(np.clip(pixels, 0.0, 1.0).astype(np.float32).ravel())
    path = os.path.join(folder, name + ".png")
    image.filepath_raw = path
    image.file_format = "PNG"
    image.save()
    bpy.data.images.remove(image)
    image = bpy.data.images.load(path)
    image.colorspace_settings.name = colour_space
    image.alpha_mode = "STRAIGHT"
    return image


# ---- Geometry ---------------------------------------------------------------------------------------------

def _mesh_object(bpy, scene, name, positions, faces, uvs=None, smooth=False, material=None):
    """An object of a polygon mesh; uvs: one (u, v) per face corner, in face order."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(map(float, p)) for p in positions], [], [tuple(map(int, f)) for f in faces])
    if uvs is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        layer.data.foreach_set("uv", np.asarray(uvs, dtype=np.float32).ravel())
    for polygon in mesh.polygons:
        polygon.use_smooth = smooth
    if material is not None:
        mesh.materials.append(material)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    return obj


def _quad(bpy, scene, name, corners, uv_scale=(1.0, 1.0), material=None):
    u, v = uv_scale
    return _mesh_object(bpy, scene, name, corners, [(0, 1, 2, 3)], uvs=[(0, 0), (u, 0), (u, v), (0, v)],
                        material=material)


def _sphere(bpy, scene, name, centre, radius, scale=(1.0, 1.0, 1.0), rings=24, segments=48, material=None):
    """A UV sphere (smooth shaded) of rings x segments quads, poles as triangle fans."""
    positions = [(0.0, 0.0, -1.0)]
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2.0 * math.pi * j / segments
            positions.append((math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), -math.cos(theta)))
    positions.append((0.0, 0.0, 1.0))
    top = len(positions) - 1

    def ring(i, j):
        return 1 + (i - 1) * segments + j % segments
    faces = [(0, ring(1, j + 1), ring(1, j)) for j in range(segments)]
    for i in range(1, rings - 1):
        faces += [(ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)) for j in range(segments)]
    faces += [(ring(rings - 1, j), ring(rings - 1, j + 1), top) for j in range(segments)]
    p = np.asarray(positions) * np.asarray(scale) * radius + np.asarray(centre)
    return _mesh_object(bpy, scene, name, p, faces, smooth=True, material=material)


def _box(bpy, scene, name, low, high, material=None):
    (x0, y0, z0), (x1, y1, z1) = low, high
    p = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return _mesh_object(bpy, scene, name, p, faces, material=material)


# ---- Materials --------------------------------------------------------------------------------------------

def _material(bpy, name):
    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:  # Blender < 5 creates node trees on request
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    return mat, tree, tree.nodes.new("ShaderNodeOutputMaterial")


def _principled(tree, out, base, roughness, **inputs):
    """A Principled BSDF into the output; inputs by Blender 4+'s socket names, renamed for 3.x."""
    n = tree.nodes.new("ShaderNodeBsdfPrincipled")
    n.inputs["Base Color"].default_value = (*base, 1.0)
    n.inputs["Roughness"].default_value = roughness
    old_names = {"Sheen Weight": "Sheen", "Coat Weight": "Clearcoat", "Coat Roughness": "Clearcoat Roughness"}
    for name, value in inputs.items():
        socket = n.inputs.get(name) or n.inputs.get(old_names.get(name, name))
        socket.default_value = value
    tree.links.new(n.outputs[0], out.inputs["Surface"])
    return n


def _image_node(tree, image, vector=None):
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation, tex.extension = image, "Linear", "REPEAT"
    if vector is not None:
        tree.links.new(vector, tex.inputs["Vector"])
    return tex


def _diffuse(bpy, name, colour, roughness=0.0):
    mat, tree, out = _material(bpy, name)
    d = tree.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (*colour, 1.0)
    d.inputs["Roughness"].default_value = roughness
    tree.links.new(d.outputs[0], out.inputs["Surface"])
    return mat


def _materials(bpy, folder):
    modern = bpy.app.version[0] >= 4
    colour, normal = plank_images()
    wood, wood_normal = _save_image(bpy, "planks", colour, "sRGB", folder), \
        _save_image(bpy, "planks_normal", normal, "Non-Color", folder)
    m = {}

    mat, tree, out = _material(bpy, "floor_planks")
    floor = _principled(tree, out, (0.5, 0.3, 0.15), 0.35)
    tree.links.new(_image_node(tree, wood).outputs["Color"], floor.inputs["Base Color"])
    normal_map = tree.nodes.new("ShaderNodeNormalMap")
    normal_map.space = "TANGENT"
    normal_map.inputs["Strength"].default_value = 1.0
    tree.links.new(_image_node(tree, wood_normal).outputs["Color"], normal_map.inputs["Color"])
    tree.links.new(normal_map.outputs["Normal"], floor.inputs["Normal"])
    m["floor"] = mat

    mat, tree, out = _material(bpy, "wallpaper")
    paper = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.links.new(_image_node(tree, _save_image(bpy, "wallpaper", wallpaper_image(), "sRGB", folder))
                   .outputs["Color"], paper.inputs["Color"])
    tree.links.new(paper.outputs[0], out.inputs["Surface"])
    m["back"] = mat
    m["left"] = _diffuse(bpy, "left_wall", (0.75, 0.55, 0.42))
    m["right"] = _diffuse(bpy, "right_wall", (0.45, 0.55, 0.7), roughness=0.5)
    m["white"] = _diffuse(bpy, "ceiling", (0.8, 0.8, 0.8))

    mat, tree, out = _material(bpy, "car_paint")
    coat = {"Coat Weight": 1.0, "Coat Roughness": 0.05} if modern else {}
    _principled(tree, out, (0.55, 0.03, 0.05), 0.3, Metallic=0.6, **coat)
    m["paint"] = mat

    mat, tree, out = _material(bpy, "cushion")
    sheen = {"Sheen Weight": 1.0, "Sheen Roughness": 0.4} if modern else {"Sheen Weight": 1.0, "Sheen Tint": 0.5}
    _principled(tree, out, (0.04, 0.07, 0.3), 0.6, **sheen)
    m["cloth"] = mat

    mat, tree, out = _material(bpy, "leaf")
    leaf = _principled(tree, out, (0.12, 0.38, 0.08), 0.45)
    tex = _image_node(tree, _save_image(bpy, "leaf", leaf_image(), "sRGB", folder))
    tex.extension = "CLIP"
    tree.links.new(tex.outputs["Color"], leaf.inputs["Base Color"])
    tree.links.new(tex.outputs["Alpha"], leaf.inputs["Alpha"])
    m["leaf"] = mat
    m["pot"] = _diffuse(bpy, "terracotta", (0.55, 0.25, 0.12), roughness=0.3)
    m["stem"] = _diffuse(bpy, "stem", (0.2, 0.3, 0.08))
    return m


# ---- The scene ------------------------------------------------------------------------------------------

def build_in_blender(width: int = WIDTH, height: int = HEIGHT, folder: str | None = None, scene=None):
    """Replace the current scene's contents with the production room; images go to `folder` (by default
    a temporary one that lasts as long as this process). Returns the bpy scene."""
    import bpy
    from mathutils import Matrix

    from tools.blender_scene import set_frame_and_world

    scene = scene or bpy.context.scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    if folder is None:
        _IMAGE_FOLDERS.append(tempfile.TemporaryDirectory(prefix="adrrs_production_"))
        folder = _IMAGE_FOLDERS[-1].name
    m = _materials(bpy, folder)

    x0, x1, y0, y1, top = -2.0, 2.0, -1.0, 3.0, 2.6
    _quad(bpy, scene, "floor", [(x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0)], (2.0, 2.0), m["floor"])
    _quad(bpy, scene, "ceiling", [(x0, y0, top), (x0, y1, top), (x1, y1, top), (x1, y0, top)], material=m["white"])
    _quad(bpy, scene, "back_wall", [(x0, y1, 0), (x1, y1, 0), (x1, y1, top), (x0, y1, top)], (4.0, 2.6), m["back"])
    _quad(bpy, scene, "front_wall", [(x1, y0, 0), (x0, y0, 0), (x0, y0, top), (x1, y0, top)], material=m["white"])
    _quad(bpy, scene, "left_wall", [(x0, y0, 0), (x0, y1, 0), (x0, y1, top), (x0, y0, top)], material=m["left"])
    _quad(bpy, scene, "right_wall", [(x1, y1, 0), (x1, y0, 0), (x1, y0, top), (x1, y1, top)], material=m["right"])

    _sphere(bpy, scene, "car_paint_sphere", SPHERE_CENTRE, SPHERE_RADIUS, material=m["paint"])
    _sphere(bpy, scene, "cushion", (-0.55, 1.75, 0.16), 0.5, scale=(1.0, 0.8, 0.32), material=m["cloth"])

    pot = (-1.25, 2.3)
    _box(bpy, scene, "pot", (pot[0] - 0.18, pot[1] - 0.18, 0.0), (pot[0] + 0.18, pot[1] + 0.18, 0.34), m["pot"])
    _box(bpy, scene, "stem", (pot[0] - 0.015, pot[1] - 0.015, 0.34), (pot[0] + 0.015, pot[1] + 0.015, 0.95), m["stem"])
    for k in range(7):  # leaves: quads 0.42 x 0.2 from the stem, turned about it and tilted up
        angle, rise, tilt = 2.0 * math.pi * k / 7 + 0.4, 0.45 + 0.07 * k, math.radians(25 + 4 * k)
        along = np.array([math.cos(angle) * math.cos(tilt), math.sin(angle) * math.cos(tilt), math.sin(tilt)])
        across = np.array([-math.sin(angle), math.cos(angle), 0.0]) * 0.1
        base = np.array([pot[0], pot[1], rise])
        tip = base + 0.42 * along
        _quad(bpy, scene, f"leaf_{k}", [base - across, tip - across, tip + across, base + across], material=m["leaf"])

    area = bpy.data.lights.new("ceiling_lamp", "AREA")
    area.shape, area.size, area.energy = "SQUARE", 0.9, 110.0
    lamp = bpy.data.objects.new("ceiling_lamp", area)
    lamp.matrix_world = Matrix.Translation((0.1, 1.0, top - 0.02))
    scene.collection.objects.link(lamp)
    point = bpy.data.lights.new("reading_lamp", "POINT")
    point.energy, point.shadow_soft_size, point.color = 25.0, 0.08, (1.0, 0.75, 0.45)
    lamp = bpy.data.objects.new("reading_lamp", point)
    lamp.matrix_world = Matrix.Translation((1.5, 2.4, 1.5))
    scene.collection.objects.link(lamp)

    cam_data = bpy.data.cameras.new("camera")
    cam_data.lens, cam_data.sensor_fit = LENS_MM, "AUTO"
    cam_data.clip_start, cam_data.clip_end = 0.05, 100.0
    focus = float(np.linalg.norm(np.asarray(SPHERE_CENTRE) - np.asarray(CAMERA_EYE)))
    cam_data.dof.use_dof = True
    cam_data.dof.aperture_fstop = F_STOP
    cam_data.dof.focus_distance = focus
    cam_data.dof.aperture_blades = 6
    cam = bpy.data.objects.new("camera", cam_data)
    cam.matrix_world = Matrix([[float(v) for v in row] for row in look_at(CAMERA_EYE, (0.0, 1.7, 0.55))])
    scene.collection.objects.link(cam)
    scene.camera = cam

    set_frame_and_world(scene, width, height, (0.0, 0.0, 0.0))
    return scene
