"""ExportedScene + settings values -> the core's Scene, Camera and RenderSettings. No bpy here."""
from __future__ import annotations

import numpy as np


def build_core_scene(core, exported):
    """A core Scene from exported arrays. The core validates the arrays; its ValueError names the mesh."""
    scene = core.Scene()
    mesh_ids = []
    for mesh in exported.meshes:
        try:
            mesh_ids.append(scene.add_mesh(mesh.positions, mesh.triangles, mesh.material_ids, normals=mesh.normals,
                                           uvs=mesh.uvs, name=mesh.name, tangents=mesh.tangents,
                                           attributes=mesh.attributes))
        except (ValueError, TypeError) as error:
            raise ValueError(f"Object '{mesh.name}': {error}") from error
    for n, (mesh_index, matrix) in enumerate(exported.instances):
        try:
            visibility = exported.instance_arguments[n] if n < len(exported.instance_arguments) else {}
            scene.add_instance(mesh_ids[mesh_index], matrix, **visibility)
        except (ValueError, TypeError) as error:
            name = exported.instance_names[n] if n < len(exported.instance_names) else exported.meshes[mesh_index].name
            raise ValueError(f"Object '{name}': {error}") from error
    add_shading(scene, exported)
    return scene


def replace_shading(scene, exported):
    """The same core Scene with the exported materials, lamps and world instead of its own: for an edit
    that left every mesh array and placement as it was (reuse.same_geometry), so the BVH stays."""
    scene.clear_shading()
    add_shading(scene, exported)
    return scene


def add_shading(scene, exported):
    """Textures, materials, lamps and the world of an exported scene into a core Scene."""
    texture_ids = [scene.add_udim_texture(t.tiles, wrap=t.wrap, filter=t.filter) if t.tiles else
                   scene.add_texture(t.pixels, srgb=t.srgb, wrap=t.wrap, filter=t.filter) for t in exported.textures]
    graph_ids = {}  # GraphRef.key -> the core's graph (materials sharing a node setup share one)

    def graph_id(graph):
        if graph.key not in graph_ids:
            graph_ids[graph.key] = scene.add_graph(graph.core_nodes(texture_ids))
        return graph_ids[graph.key]

    for m in exported.materials:
        try:
            if m.kind == "emission":
                scene.add_material("emission", emission=tuple(m.emission), name=m.name,
                                   **m.texture_arguments(texture_ids, graph_id))
            else:
                scene.add_material("surface", emission=tuple(m.emission), name=m.name,
                                   closures=[c.core_dict(texture_ids, graph_id) for c in m.closures],
                                   **m.texture_arguments(texture_ids, graph_id))
        except (ValueError, TypeError) as error:
            raise ValueError(f"Material '{m.name}': {error}") from error
    for lamp in exported.lamps:
        try:
            scene.add_lamp(lamp.kind, **lamp.params)
        except (ValueError, TypeError) as error:
            raise ValueError(f"Light '{lamp.name}': {error}") from error
    scene.set_background(tuple(exported.background))
    env = exported.environment
    if env is not None:
        scene.set_environment(env.pixels, srgb=env.srgb, strength=tuple(env.strength), rotation=env.rotation,
                              filter=env.filter)


def build_core_camera(core, c):
    camera = core.Camera()
    camera.matrix = np.asarray(c.matrix, dtype=np.float64)
    camera.projection = c.projection
    camera.fov = c.fov
    camera.ortho_scale = c.ortho_scale
    camera.sensor_fit = c.sensor_fit
    camera.shift_x, camera.shift_y = c.shift_x, c.shift_y
    camera.clip_start, camera.clip_end = c.clip_start, c.clip_end
    camera.width, camera.height = c.width, c.height
    camera.pixel_aspect = c.pixel_aspect
    for name, value in (c.panorama or {}).items():
        setattr(camera, name, value)
    camera.border = c.border
    if c.lens is not None:
        for name, value in vars(c.lens).items():
            setattr(camera, name, value)
    return camera


def build_core_settings(core, values: dict):
    settings = core.RenderSettings()
    for name, value in values.items():
        setattr(settings, name, value)
    return settings


def to_blender_pixels(image: np.ndarray) -> np.ndarray:
    """Core image (H, W, 4), rows top to bottom -> Blender's pass layout (W*H, 4), rows bottom to top.

    With a render border the core's image covers just the border, which is also the size of the result
    Blender hands the engine (it pastes it into the full frame unless "Crop to Render Region" is on)."""
    return np.ascontiguousarray(image[::-1].reshape(-1, 4), dtype=np.float32)
