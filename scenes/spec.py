"""A renderer-neutral scene description: materials, meshes, placed objects, a camera, a background.

Kept free of both ``bpy`` and ``adrrs_core`` so the same scene can be handed to the core directly or built
inside Blender. Coordinates follow Blender: Z up, the camera looks down its local -Z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class MaterialSpec:
    name: str
    kind: str = "diffuse"              # "diffuse", "emission" or "surface" (with closures)
    albedo: tuple = (0.8, 0.8, 0.8)
    emission: tuple = (0.0, 0.0, 0.0)  # radiance
    # kind "surface": the core's closure dicts (add_material), e.g. {"type": "glossy", "roughness": 0.3}.
    # Blender builds them as Diffuse / Glossy / Glass / Principled nodes (GGX), mixed by their weights.
    closures: list = field(default_factory=list)


@dataclass
class MeshSpec:
    name: str
    positions: np.ndarray      # float32 (N, 3), object space
    triangles: np.ndarray      # uint32 (M, 3)
    material_ids: np.ndarray   # uint32 (M,), indices into SceneSpec.materials


@dataclass
class ObjectSpec:
    name: str
    mesh: str                  # MeshSpec.name
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))  # object to world


@dataclass
class LensSpec:
    """Depth of field, in the core's terms (adrrs_core.Camera has these attributes under these names):
    the thin lens's radius in scene units, sharp at focus_distance along the view axis; a disc or a
    polygon of aperture_blades corners turned by aperture_rotation (radians); the horizontal extent
    divided by aperture_ratio. Blender's f-stop is focal length / (2 x radius) (tools/blender_scene.py)."""
    aperture_radius: float
    focus_distance: float
    aperture_blades: int = 0
    aperture_rotation: float = 0.0
    aperture_ratio: float = 1.0


@dataclass
class CameraSpec:
    matrix: np.ndarray         # camera to world
    fov: float = math.radians(39.6)
    projection: str = "perspective"
    ortho_scale: float = 7.0
    sensor_fit: str = "auto"
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 0.01
    clip_end: float = 1000.0
    width: int = 256
    height: int = 256
    lens: LensSpec | None = None   # None: a pinhole
    pixel_aspect: float = 1.0      # a pixel's height over its width (Blender's pixel aspect Y / X)


@dataclass
class SceneSpec:
    name: str
    materials: list
    meshes: list
    objects: list
    camera: CameraSpec
    background: tuple = (0.0, 0.0, 0.0)

    def mesh(self, name: str) -> MeshSpec:
        return next(m for m in self.meshes if m.name == name)


# ---- Geometry helpers -------------------------------------------------------------------------------

def quad(corners, material_id: int, name: str) -> MeshSpec:
    """A planar quad from four corners in order (two triangles)."""
    positions = np.asarray(corners, dtype=np.float32).reshape(4, 3)
    triangles = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    return MeshSpec(name, positions, triangles, np.full(2, material_id, dtype=np.uint32))


def unit_cube(material_id: int, name: str) -> MeshSpec:
    """Axis-aligned cube [-0.5, 0.5]^3 with outward-facing triangles."""
    positions = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)],
                         dtype=np.float32)
    triangles = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                          [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.uint32)
    return MeshSpec(name, positions, triangles, np.full(12, material_id, dtype=np.uint32))


def trs(translation=(0.0, 0.0, 0.0), rotation_z_deg: float = 0.0, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Translate * RotateZ * Scale as a 4x4 matrix."""
    c, s = math.cos(math.radians(rotation_z_deg)), math.sin(math.radians(rotation_z_deg))
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag(scale)
    m[:3, 3] = translation
    return m


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world matrix of a camera at `eye` looking at `target` (Blender camera convention)."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, cam_up, back, eye
    return m


# ---- To the core ------------------------------------------------------------------------------------

def to_core(spec: SceneSpec, width: int | None = None, height: int | None = None):
    """Build (adrrs_core.Scene, adrrs_core.Camera) from a spec; resolution optionally overridden."""
    import adrrs_core as core

    scene = core.Scene()
    for m in spec.materials:
        if m.kind == "surface":
            scene.add_material("surface", emission=tuple(m.emission), name=m.name, closures=list(m.closures))
        else:
            scene.add_material(m.kind, albedo=tuple(m.albedo), emission=tuple(m.emission), name=m.name)
    mesh_ids = {}
    for m in spec.meshes:
        mesh_ids[m.name] = scene.add_mesh(m.positions, m.triangles, m.material_ids, name=m.name)
    for o in spec.objects:
        scene.add_instance(mesh_ids[o.mesh], np.asarray(o.matrix, dtype=np.float64))
    scene.set_background(tuple(spec.background))

    c = spec.camera
    camera = core.Camera()
    camera.matrix = np.asarray(c.matrix, dtype=np.float64)
    camera.projection = c.projection
    camera.fov = c.fov
    camera.ortho_scale = c.ortho_scale
    camera.sensor_fit = c.sensor_fit
    camera.shift_x, camera.shift_y = c.shift_x, c.shift_y
    camera.clip_start, camera.clip_end = c.clip_start, c.clip_end
    camera.width = width or c.width
    camera.height = height or c.height
    camera.pixel_aspect = c.pixel_aspect
    if c.lens is not None:
        for name, value in vars(c.lens).items():
            setattr(camera, name, value)
    return scene, camera
