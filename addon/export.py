"""Blender's evaluated depsgraph as flat numpy arrays: meshes, instances, materials, world, camera.

All bpy access for a render happens here (and in materials.py); the result, ``ExportedScene``, holds only
numpy arrays and plain values, which ``core_bridge`` hands to the core. Meshes are read with
``foreach_get`` (no per-vertex Python); a mesh shared by several objects or instances is exported once
and placed several times.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .lights import describe_lamp
from .reuse import CachedMesh, same_arrays
from .images import MISSING_TEXTURE_COLOR, image_alpha, is_tiled, remembered_texels, udim_alpha_tiles, udim_tiles
from .materials import TextureRef, describe_material
from .world import describe_world

# Object types whose evaluated geometry is a mesh (curves, text, surfaces and metaballs via to_mesh).
GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "META", "FONT"}


class ExportError(Exception):
    """A scene the core cannot render, with a message for the artist."""


@dataclass
class ExportedMesh:
    name: str
    positions: np.ndarray          # float32 (N, 3), object space
    triangles: np.ndarray          # uint32 (M, 3)
    material_ids: np.ndarray       # uint32 (M,), indices into ExportedScene.materials
    normals: np.ndarray | None     # float32 (M, 3, 3) per triangle corner; None: flat shaded
    uvs: np.ndarray | None         # float32 (M, 3, 2) per triangle corner; None: no UV map
    # float32 (M, 3, 4) per triangle corner: the UV map's tangent and bitangent sign; None: not needed
    tangents: np.ndarray | None = None
    # name -> float32 (M, 3, C) per triangle corner: the attributes its materials' nodes read; None: none
    attributes: dict | None = None
    used_materials: np.ndarray | None = None  # the distinct material_ids (None: not computed yet)

    def materials_used(self) -> np.ndarray:
        if self.used_materials is None:
            self.used_materials = np.unique(self.material_ids)
        return self.used_materials


@dataclass
class ExportedTexture:
    name: str
    pixels: np.ndarray            # (H, W, 3) or an alpha's (H, W, 1), rows bottom to top: uint8 or float32 (linear)
    srgb: bool                    # uint8 texels are sRGB-encoded (else linear)
    wrap: str                     # "repeat" | "extend" | "clip"
    filter: str                   # "linear" | "closest"
    tiles: list = field(default_factory=list)  # a UDIM image's (number, pixels, srgb); pixels is the first


@dataclass
class ExportedEnvironment:
    name: str
    pixels: np.ndarray            # (H, W, 3) rows bottom to top, uint8 or float32 as for textures
    srgb: bool
    strength: tuple
    rotation: np.ndarray          # float32 (3, 3): world direction -> image frame
    filter: str

    def emits(self) -> bool:
        return max(self.strength) > 0.0 and bool(np.asarray(self.pixels).max() > 0)


@dataclass(frozen=True)
class ExportedLens:
    """Depth of field in the core's terms: adrrs_core.Camera has each field as an attribute of the same
    name (core_bridge copies them by name). Radius and focus distance in scene units."""
    aperture_radius: float
    focus_distance: float
    aperture_blades: int       # 0: a disc (Blender's blades below 3)
    aperture_rotation: float   # radians
    aperture_ratio: float


@dataclass
class ExportedCamera:
    matrix: np.ndarray             # camera to world, float64 (4, 4), scale removed
    projection: str                # "perspective" | "orthographic"
    fov: float                     # radians across the sensor-fit axis
    ortho_scale: float
    sensor_fit: str                # "auto" | "horizontal" | "vertical"
    shift_x: float
    shift_y: float
    clip_start: float
    clip_end: float
    width: int                     # full frame in pixels (resolution x percentage)
    height: int
    border: tuple                  # (x0, y0, x1, y1) raster, y down, exclusive; (0, 0, 0, 0): full frame
    lens: ExportedLens | None = None  # depth of field; None: a pinhole
    pixel_aspect: float = 1.0      # a pixel's height over its width (Blender's pixel aspect Y / X)
    panorama: dict | None = None   # projection "panoramic": the core Camera's panorama fields by name


@dataclass
class ExportedScene:
    materials: list = field(default_factory=list)   # MaterialDescription
    meshes: list = field(default_factory=list)      # ExportedMesh
    instances: list = field(default_factory=list)   # (mesh index, float64 (4, 4) object to world)
    instance_names: list = field(default_factory=list)  # the object each instance places (for messages)
    # per instance: add_instance's keyword arguments (visibility flags, what Object Info reads)
    instance_arguments: list = field(default_factory=list)
    skipped: list = field(default_factory=list)     # what was left out because it cannot show (not an error)
    lamps: list = field(default_factory=list)       # lights.ExportedLamp
    textures: list = field(default_factory=list)    # ExportedTexture
    environment: "ExportedEnvironment | None" = None
    background: tuple = (0.0, 0.0, 0.0)
    camera: ExportedCamera | None = None
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    reused_meshes: int = 0                          # meshes taken from an earlier render (reuse.py)

    @property
    def triangles(self) -> int:
        return sum(len(m.triangles) for m in self.meshes)

    def has_light(self) -> bool:
        """Whether anything emits: a lamp, a visible emissive triangle or a non-black world."""
        if max(self.background) > 0.0 or any(lamp.emits() for lamp in self.lamps):
            return True
        if self.environment is not None and self.environment.emits():
            return True
        emissive = {i for i, m in enumerate(self.materials) if max(m.emission) > 0.0}
        if not emissive:
            return False
        used = set()
        for mesh_index in {mesh_index for mesh_index, _ in self.instances}:  # once per mesh, not per placement
            used.update(self.meshes[mesh_index].materials_used().tolist())
        return bool(used & emissive)


# ---- Materials ----------------------------------------------------------------------------------------

class MaterialTable:
    """Global material list; each Blender material (and 'no material') described once."""

    def __init__(self, exported: ExportedScene, memory=None, changes=None):
        self.exported = exported
        self.index = {}
        self.textures = {}
        self.memory, self.changes = memory, changes

    def id_of(self, material) -> int:
        key = None if material is None else material.original.name if hasattr(material, "original") else material.name
        if key not in self.index:
            desc = describe_material(material)
            self.index[key] = len(self.exported.materials)
            for graph in desc.graphs:
                self.resolve_graph(graph, desc.notes)
            for closure in desc.closures:
                if isinstance(closure.color_texture, TextureRef):
                    closure.color_texture_index = self.texture_of(closure.color_texture, desc.notes)
                    if closure.color_texture_index is None:  # no pixels: Cycles' magenta for a missing image
                        closure.color_texture, closure.color = None, MISSING_TEXTURE_COLOR
                if isinstance(closure.roughness_texture, TextureRef):
                    closure.roughness_texture_index = self.texture_of(closure.roughness_texture, desc.notes)
                    if closure.roughness_texture_index is None:
                        closure.roughness_texture = None
            if desc.normal is not None:  # an image without pixels: that part of the normal is left out
                if desc.normal.normal_map is not None and isinstance(desc.normal.normal_map.texture, TextureRef):
                    desc.normal_map_index = self.texture_of(desc.normal.normal_map.texture, desc.notes)
                if desc.normal.bump is not None and isinstance(desc.normal.bump.texture, TextureRef):
                    # Cycles' magenta for a missing image is a constant height too
                    desc.bump_index = self.texture_of(desc.normal.bump.texture, desc.notes)
            if isinstance(desc.alpha_texture, TextureRef):  # no pixels: alpha 1, the closures' full weights
                desc.alpha_index = self.texture_of(desc.alpha_texture, desc.notes)
            if isinstance(desc.emission_texture, TextureRef):
                desc.emission_index = self.texture_of(desc.emission_texture, desc.notes)
                if desc.emission_index is None:  # no pixels: Cycles' magenta
                    desc.emission = tuple(e * m for e, m in zip(desc.emission, MISSING_TEXTURE_COLOR))
            self.exported.materials.append(desc)
            if desc.notes:
                self.exported.warnings.append(f"Material '{desc.name}': " + "; ".join(dict.fromkeys(desc.notes)))
        return self.index[key]

    def resolve_graph(self, graph, notes):
        """Gives each image node of a graph its exported texture; an image without pixels reads Cycles'
        magenta for a missing image."""
        for i, node in enumerate(graph.nodes):
            if node["op"] != "image":
                continue
            node["texture_index"] = self.texture_of(node["image"], notes)
            if node["texture_index"] is None:
                graph.nodes[i] = {"op": "constant", "value": MISSING_TEXTURE_COLOR}

    def texture_of(self, ref, notes):
        """Index of the exported texture for an Image Texture reference (each image read once)."""
        if ref.key not in self.textures:
            tiles = []
            alpha = ref.channel == "alpha"
            if is_tiled(ref.image):
                read = udim_alpha_tiles if alpha else udim_tiles
                tiles = remembered_texels(ref.image, notes, self.memory, self.changes, read=read)
                pixels, srgb = (tiles[0][1], tiles[0][2]) if tiles else (None, None)
            else:
                pixels, srgb = remembered_texels(ref.image, notes, self.memory, self.changes,
                                                 read=image_alpha if alpha else None)
            if pixels is None:
                self.textures[ref.key] = None
            else:
                self.textures[ref.key] = len(self.exported.textures)
                self.exported.textures.append(ExportedTexture(ref.image.name, pixels, srgb, ref.extension,
                                                              ref.interpolation, tiles))
        return self.textures[ref.key]


# ---- Meshes -------------------------------------------------------------------------------------------

def _foreach(collection, attribute: str, count: int, dtype, width: int = 1) -> np.ndarray:
    out = np.empty(count * width, dtype=dtype)
    if count:
        collection.foreach_get(attribute, out)
    return out


def mesh_arrays(mesh, name: str, with_uvs: bool = True, with_tangents: bool = False,
                notes: list | None = None, attributes=frozenset()) -> ExportedMesh:
    """Triangulated arrays of a Blender mesh, with its material slot indices as material_ids (mapped to
    the render's material table by CachedMesh.placed). UVs only `with_uvs` (a material of the mesh
    samples a texture): otherwise nothing would read them; tangents only `with_tangents` (a normal map);
    the named `attributes` its materials' nodes read."""
    mesh.calc_loop_triangles()
    tris = mesh.loop_triangles
    m = len(tris)
    positions = _foreach(mesh.vertices, "co", len(mesh.vertices), np.float32, 3).reshape(-1, 3)
    triangles = _foreach(tris, "vertices", m, np.int32, 3).reshape(-1, 3).view(np.uint32)
    material_ids = _foreach(tris, "material_index", m, np.int32).view(np.uint32)

    normals = None
    smooth = m and (bool(getattr(mesh, "has_custom_normals", False)) or
                    bool(_foreach(mesh.polygons, "use_smooth", len(mesh.polygons), bool).any()))
    if smooth:
        if hasattr(mesh, "calc_normals_split"):  # Blender < 4.1 computes corner normals on request
            mesh.calc_normals_split()
        normals = _foreach(tris, "split_normals", m, np.float32, 9).reshape(-1, 3, 3)
        if not np.isfinite(normals).all():
            normals = None  # degenerate geometry: fall back to flat shading rather than fail

    uvs = tangents = None
    # Cycles' default texture coordinates: the UV map marked for rendering.
    uv_layer = next((layer for layer in mesh.uv_layers if layer.active_render), None) if len(mesh.uv_layers) else None
    if with_uvs and uv_layer is None and m and notes is not None:
        notes.append(f"mesh '{mesh.name}' has no UV map: its image textures read their first texel (as in Cycles), "
                     "its normal maps and bumps are left out")
    if with_uvs and uv_layer is not None and m:
        corner_uv = _foreach(uv_layer.data, "uv", len(mesh.loops), np.float32, 2).reshape(-1, 2)
        loops = _foreach(tris, "loops", m, np.int32, 3)
        uvs = corner_uv[loops].reshape(-1, 3, 2)
        if with_tangents:
            tangents = _corner_tangents(mesh, uv_layer, loops, notes if notes is not None else [])
    corner_attributes = (_corner_attributes(mesh, attributes, tris, m, notes if notes is not None else [])
                         if attributes and m else None)
    return ExportedMesh(name, positions, triangles, material_ids, normals, uvs, tangents, corner_attributes)


# Generic attribute types by (the data's field, components, its dtype); colours are read in scene linear
# (byte colours decoded from sRGB by Blender), as Cycles reads them.
ATTRIBUTE_FIELDS = {"FLOAT": ("value", 1, np.float32), "INT": ("value", 1, np.int32), "BOOLEAN": ("value", 1, bool),
                    "FLOAT2": ("vector", 2, np.float32), "FLOAT_VECTOR": ("vector", 3, np.float32),
                    "FLOAT_COLOR": ("color", 4, np.float32), "BYTE_COLOR": ("color", 4, np.float32)}


def _attribute_values(mesh, name, notes):
    """(values (K, C) float32, domain) of a mesh's UV map, colour or generic attribute by name ("": the
    render colour attribute); None (noted) if it has none of that name or of a kind Cycles reads."""
    layer = mesh.uv_layers.get(name) if name else None
    if layer is not None:
        return _foreach(layer.data, "uv", len(mesh.loops), np.float32, 2).reshape(-1, 2), "CORNER"
    colours = getattr(mesh, "color_attributes", None)
    if not name:
        index = getattr(colours, "render_color_index", -1) if colours is not None else -1
        if index < 0 or index >= len(colours):
            notes.append(f"mesh '{mesh.name}' has no colour attribute for its Color Attribute nodes: they read 0")
            return None
        attribute = colours[index]
    else:
        attribute = mesh.attributes.get(name)
    if attribute is None:
        notes.append(f"mesh '{mesh.name}' has no attribute '{name}': its Attribute nodes read 0 (as in Cycles)")
        return None
    kind = ATTRIBUTE_FIELDS.get(attribute.data_type)
    if kind is None or attribute.domain not in ("POINT", "CORNER", "FACE"):
        notes.append(f"mesh '{mesh.name}': attribute '{attribute.name}' ({attribute.data_type} on "
                     f"{attribute.domain}) is not supported: it reads 0")
        return None
    field, components, dtype = kind
    count = len(attribute.data)
    raw = _foreach(attribute.data, field, count, dtype, components)
    return raw.astype(np.float32).reshape(count, components), attribute.domain


def _corner_attributes(mesh, names, tris, m, notes) -> dict | None:
    """name -> float32 (M, 3, C) per triangle corner of the attributes `names` the mesh has."""
    index = {"POINT": _foreach(tris, "vertices", m, np.int32, 3).reshape(-1, 3),
             "CORNER": _foreach(tris, "loops", m, np.int32, 3).reshape(-1, 3),
             "FACE": np.repeat(_foreach(tris, "polygon_index", m, np.int32)[:, None], 3, axis=1)}
    out = {}
    for name in sorted(names):
        found = _attribute_values(mesh, name, notes)
        if found is None:
            continue
        values, domain = found
        corners = values[index[domain]]
        if not np.isfinite(corners).all():
            notes.append(f"mesh '{mesh.name}': attribute '{name}' has values that are not finite: read as 0")
            corners = np.where(np.isfinite(corners), corners, 0.0).astype(np.float32)
        out[name] = np.ascontiguousarray(corners, dtype=np.float32)
    return out or None


def _corner_tangents(mesh, uv_layer, loops, notes) -> np.ndarray | None:
    """Blender's own tangents of the UV map (MikkTSpace, what its Normal Map node and Cycles use) per
    triangle corner with the bitangent's sign: (M, 3, 4). Blender computes them for triangles and quads
    only: a mesh with larger faces gets none (its normal maps show the surface normal), noted."""
    try:
        mesh.calc_tangents(uvmap=uv_layer.name)
    except RuntimeError as error:
        notes.append(f"mesh '{mesh.name}': no UV tangents for its normal map ({error}); triangulate its n-gons")
        return None
    count = len(mesh.loops)
    frame = np.empty((count, 4), np.float32)
    frame[:, :3] = _foreach(mesh.loops, "tangent", count, np.float32, 3).reshape(-1, 3)
    frame[:, 3] = _foreach(mesh.loops, "bitangent_sign", count, np.float32)
    if not np.isfinite(frame).all():
        frame[~np.isfinite(frame)] = 0.0  # degenerate UVs: a zero tangent, whose corners map like the normal
    return frame[loops].reshape(-1, 3, 4)


def _slot_materials(obj, mesh):
    slots = [s.material for s in obj.material_slots] if len(obj.material_slots) else list(mesh.materials)
    return slots or [None]


def _mesh_key(obj):
    """Objects whose evaluated geometry and materials are the same share one exported mesh."""
    materials = tuple(s.material.name if s.material else "" for s in obj.material_slots)
    if obj.type == "MESH" and obj.data is not None:
        return ("mesh", obj.data.as_pointer(), materials)
    return ("object", obj.original.name if obj.original else obj.name, materials)


def _matrix(m) -> np.ndarray:
    return np.array([[m[r][c] for c in range(4)] for r in range(4)], dtype=np.float64)


def export_meshes(depsgraph, exported: ExportedScene, materials: MaterialTable, check_cancel=None,
                  memory=None, changes=None) -> None:
    """Meshes and their instances, and lamps (lamp objects are instances too: particles may scatter them).
    With a reuse.RenderMemory, objects whose geometry did not change (reuse.Changes) are not read again."""
    import bpy

    shared = {}
    kept = {} if memory is not None else None
    exported.reused_meshes = 0
    for n, instance in enumerate(depsgraph.object_instances):
        if check_cancel is not None and n % 256 == 0:
            check_cancel()
        obj = instance.object
        if obj.type == "LIGHT":
            notes = []
            matrix = _matrix(instance.matrix_world)
            if not np.isfinite(matrix).all():
                raise ExportError(f"Light '{obj.name}' has a transform that is not finite (NaN or infinite "
                                  "location, rotation or scale): fix it or hide the light from rendering")
            lamp = describe_lamp(obj, matrix, tuple(bpy.app.version), notes)
            if lamp is not None:
                exported.lamps.append(lamp)
            if notes:
                exported.warnings.append(f"Light '{obj.name}': " + "; ".join(notes))
            continue
        if obj.type == "CURVES":
            exported.warnings.append(f"Object '{obj.name}': hair curves are not rendered yet: left out")
            continue
        if obj.type not in GEOMETRY_TYPES:
            continue
        if not instance.is_instance and not getattr(instance, "show_self", True):
            continue  # an instancer whose own geometry is hidden
        key = _mesh_key(obj)
        if key not in shared:
            # Only top-level objects are remembered across renders: an instance's evaluated object can
            # stand for generated geometry (geometry nodes) that no stable name identifies.
            cacheable = kept is not None and not instance.is_instance
            shared[key] = _export_object_mesh(obj, materials, exported, memory if cacheable else None, changes,
                                              kept)
        if shared[key] is not None:
            matrix = _matrix(instance.matrix_world)
            if not np.isfinite(matrix).all():
                raise ExportError(f"Object '{obj.name}' has a transform that is not finite (NaN or infinite "
                                  "location, rotation or scale): fix it or hide the object from rendering")
            if not abs(np.linalg.det(matrix[:3, :3])) > 1e-30:
                # Scaled to zero along an axis (a scale-to-zero animation): no area, nothing to render.
                exported.skipped.append(f"Object '{obj.name}' is scaled to zero: left out (it has no area)")
                continue
            exported.instances.append((shared[key], matrix))
            exported.instance_names.append(obj.name)
            exported.instance_arguments.append({**_visibility(obj, exported.warnings, materials),
                                                **_object_info(instance, obj)})
    if memory is not None:
        memory.meshes = kept  # forget objects that are gone


_LOBE_VISIBILITY = (("visible_diffuse", "diffuse"), ("visible_glossy", "glossy"),
                    ("visible_transmission", "transmission"))


def _object_info(instance, obj) -> dict:
    """What an Object Info node reads of an instance: its random id (Cycles' Random is it over 2^32), the
    object's Color and Pass Index. An instance's id is Blender's; an object's own is Cycles' hash of its
    name (Blender gives real objects none)."""
    color = tuple(_finite_float(c) for c in obj.color)
    random_id = int(instance.random_id) if instance.is_instance else object_random_id(obj.name)
    return {"random_id": random_id & 0xFFFFFFFF, "color": color, "pass_index": int(obj.pass_index)}


def object_random_id(name: str) -> int:
    """Cycles' random id of a non-instanced object: lookup3's hash of (hash_string(name), 0), where
    hash_string folds the name's bytes (as C chars: signed) into i * 37 + c."""
    mask = 0xFFFFFFFF
    i = 0
    for byte in name.encode("utf-8"):
        i = (i * 37 + (byte if byte < 128 else byte - 256)) & mask
    state = {"a": (0xDEADBEEF + (2 << 2) + 13 + i) & mask, "b": (0xDEADBEEF + (2 << 2) + 13) & mask,
             "c": (0xDEADBEEF + (2 << 2) + 13) & mask}  # the keys (i, 0) added to a and b
    # lookup3's final mix: x ^= y; x -= rotate(y, k)
    for x, y, k in (("c", "b", 14), ("a", "c", 11), ("b", "a", 25), ("c", "b", 16), ("a", "c", 4), ("b", "a", 14),
                    ("c", "b", 24)):
        y_value = state[y]
        state[x] = ((state[x] ^ y_value) - (((y_value << k) | (y_value >> (32 - k))) & mask)) & mask
    return state["c"]


def _finite_float(x) -> float:
    x = float(x)
    return x if math.isfinite(x) else 0.0


def _visibility(obj, warnings, materials) -> dict:
    """Object > Visibility as the core takes it, as Cycles reads it: holdout (a transparent hole where the
    camera sees it), seen by camera rays, casting shadows, seen by diffuse / glossy / transmission rays.
    An object that emits light stays visible to the last three (light sampling still finds it): warned."""
    visibility = {"holdout": bool(getattr(obj, "is_holdout", False)),
                  "camera": bool(getattr(obj, "visible_camera", True)),
                  "shadow": bool(getattr(obj, "visible_shadow", True))}
    off = [name for attr, name in _LOBE_VISIBILITY if not getattr(obj, attr, True)]
    if off and _emits(obj, materials):
        message = (f"Object '{obj.name}' emits light: hiding it from {', '.join(off)} rays is not supported "
                   "for lights: those rays still see it")
        if message not in warnings:
            warnings.append(message)
    else:
        for name in off:
            visibility[name] = False
    return visibility


def _emits(obj, materials) -> bool:
    slots = [s.material for s in obj.material_slots] if len(obj.material_slots) else []
    table = materials.exported.materials
    return any(max(table[materials.id_of(m)].emission) > 0.0 for m in slots)


def _stable_key(obj, slot_names, corner_data):
    """A key that names the same geometry across renders: the mesh data block for a plain mesh object, the
    object for anything evaluated through modifiers or converted (curves, text...)."""
    if obj.type == "MESH" and obj.data is not None and not len(obj.modifiers):
        data = getattr(obj.data, "original", None) or obj.data
        return ("mesh", data.name_full, slot_names, corner_data)
    original = getattr(obj, "original", None) or obj
    return ("object", original.name_full, slot_names, corner_data)


def _corner_data(materials: MaterialTable, ids) -> tuple:
    """(UVs, UV tangents, attribute names): what per-corner data the object's materials (their ids) read."""
    described = [materials.exported.materials[i] for i in ids]
    return (any(d.textured for d in described), any(d.needs_tangents for d in described),
            frozenset(name for d in described for name in d.attributes))


def _changed(key, obj, changes) -> bool:
    if changes is None or changes.everything:
        return True
    original = getattr(obj, "original", None) or obj
    if original.name_full in changes.objects:
        return True
    return key[0] == "mesh" and key[1] in changes.data


def _export_object_mesh(obj, materials: MaterialTable, exported: ExportedScene, memory=None, changes=None,
                        kept=None):
    # The slots as the evaluated object has them (no mesh needs to be read for that).
    slot_materials = _slot_materials(obj, obj.data) if obj.data is not None and hasattr(obj.data, "materials") \
        else None
    cached = None
    if memory is not None and slot_materials is not None:
        ids = [materials.id_of(m) for m in slot_materials]
        needs = _corner_data(materials, ids)
        stable = _stable_key(obj, tuple(m.name_full if m else "" for m in slot_materials), needs)
        cached = memory.meshes.get(stable) if not _changed(stable, obj, changes) else None
    if cached is None:
        temporary = obj.type != "MESH"
        try:
            mesh = obj.to_mesh() if temporary else obj.data
        except RuntimeError:
            mesh = None
        if mesh is None:
            return None
        try:
            ids = [materials.id_of(m) for m in _slot_materials(obj, mesh)]
            textured, tangents, attributes = _corner_data(materials, ids)
            notes = []
            arrays = mesh_arrays(mesh, obj.name, with_uvs=textured, with_tangents=tangents, notes=notes,
                                 attributes=attributes)
            exported.warnings.extend(f"Object '{obj.name}': {note}" for note in notes)
        finally:
            if temporary:
                obj.to_mesh_clear()
        bad = ~np.isfinite(arrays.positions).all(axis=1)
        if len(arrays.triangles) and bad.any():
            raise ExportError(f"Object '{obj.name}' has {int(bad.sum())} vertices with NaN or infinite "
                              f"coordinates (first: vertex {int(np.argmax(bad))}); fix or delete them")
        previous = memory.meshes.get(stable) if memory is not None and slot_materials is not None else None
        if previous is not None and same_arrays(previous.local, arrays):
            # Blender flagged the geometry (a material edit can) but it is what was read last time: keep
            # the same arrays, so the core keeps its BVH.
            cached = previous
        else:
            cached = CachedMesh(arrays)
        if memory is not None and slot_materials is not None:
            kept[stable] = cached
    else:
        exported.reused_meshes += 1
        kept[stable] = cached
    if not len(cached.local.triangles):
        return None
    exported.meshes.append(cached.placed(ids))
    return len(exported.meshes) - 1


# ---- Camera -------------------------------------------------------------------------------------------

def render_size(render) -> tuple:
    """The frame size Blender renders: resolution x percentage / 100 in integer arithmetic (Blender's own
    rule; a float product would give 503 rows for 720 at 70%)."""
    pct = int(render.resolution_percentage)
    return (max(1, int(render.resolution_x) * pct // 100), max(1, int(render.resolution_y) * pct // 100))


def _border(render, width: int, height: int) -> tuple:
    if not render.use_border:
        return (0, 0, 0, 0)
    # Blender's border is in [0, 1] with y up; it truncates border * size in single precision (checked
    # against the result sizes Blender 3.4 and 5.0 hand an engine). The core's border is in pixels, y down.
    def edge(fraction, size):
        return max(0, min(size, int(np.float32(fraction) * np.float32(size))))
    x0, x1 = edge(render.border_min_x, width), edge(render.border_max_x, width)
    y0_up, y1_up = edge(render.border_min_y, height), edge(render.border_max_y, height)
    if x1 <= x0 or y1_up <= y0_up:
        raise ExportError("the render region (border) is empty: widen it or turn Render Region off")
    border = (x0, height - y1_up, x1, height - y0_up)
    return (0, 0, 0, 0) if border == (0, 0, width, height) else border


def focus_distance(camera_object) -> float:
    """The camera's distance of sharp focus along its view axis: the Focus Object's (or its bone's,
    with Focus Bone set on an armature) position projected on the view axis, else Focus Distance."""
    dof = camera_object.data.dof
    target = dof.focus_object
    if target is None:
        return float(dof.focus_distance)
    position = np.array(target.matrix_world.translation, dtype=np.float64)
    bone_name = getattr(dof, "focus_subtarget", "")  # Blender 3.x has no Focus Bone
    if bone_name and target.pose is not None and bone_name in target.pose.bones:
        position = np.array(target.matrix_world @ target.pose.bones[bone_name].head, dtype=np.float64)
    camera = _matrix(camera_object.matrix_world)
    axis = camera[:3, 2] / np.linalg.norm(camera[:3, 2])
    return float(abs(np.dot(axis, camera[:3, 3] - position)))


def export_lens(camera_object) -> ExportedLens | None:
    """Depth of field as Blender's camera sets it (Camera > Depth of Field): a lens of radius focal
    length / (2 f-stop), in metres for the lens's millimetres (1 / (2 f-stop) for orthographic cameras,
    as in Cycles); None when Depth of Field is off."""
    cam = camera_object.data
    dof = cam.dof
    if not dof.use_dof:
        return None
    fstop = max(float(dof.aperture_fstop), 1e-5)  # Blender allows 0: the widest lens Cycles draws
    radius = 1.0 / (2.0 * fstop) if cam.type == "ORTHO" else float(cam.lens) * 1e-3 / (2.0 * fstop)
    # A focus distance of 0 (allowed in Blender) makes every ray cross the camera's centre: kept just off it.
    return ExportedLens(aperture_radius=radius, focus_distance=max(focus_distance(camera_object), 1e-6),
                        aperture_blades=int(dof.aperture_blades) if dof.aperture_blades >= 3 else 0,
                        aperture_rotation=float(dof.aperture_rotation), aperture_ratio=float(dof.aperture_ratio))


# Blender's panorama types the core maps (Cycles' mappings; Central Cylindrical is Blender 4.5+'s).
PANORAMA_TYPES = ("EQUIRECTANGULAR", "FISHEYE_EQUIDISTANT", "FISHEYE_EQUISOLID", "FISHEYE_LENS_POLYNOMIAL",
                  "MIRRORBALL", "EQUIANGULAR_CUBEMAP_FACE", "CENTRAL_CYLINDRICAL")


def export_panorama(camera_object, width: int, height: int, render) -> dict:
    """A panoramic camera's settings as core Camera fields. Blender 4+ keeps them on the camera, 3.x in
    its Cycles settings (camera.data.cycles)."""
    cam = camera_object.data
    source = cam if hasattr(cam, "panorama_type") else getattr(cam, "cycles", None)
    if source is None:
        raise ExportError(f"camera '{camera_object.name}' is panoramic, but this Blender keeps the panorama's "
                          "settings in the Cycles add-on, which is not enabled")
    kind = source.panorama_type
    if kind not in PANORAMA_TYPES:
        raise ExportError(f"camera '{camera_object.name}': the panorama type {kind} is not rendered by ADRRS yet "
                          f"(it renders {', '.join(t.replace('_', ' ').title() for t in PANORAMA_TYPES)})")
    # The frame in millimetres for the fisheyes that read it: the sensor across the fit axis (Auto: the
    # width, along the frame's wider side), the other side in proportion (as Cycles sizes it).
    x_ratio, y_ratio = width * float(render.pixel_aspect_x), height * float(render.pixel_aspect_y)
    fit = cam.sensor_fit
    horizontal = fit == "HORIZONTAL" or (fit == "AUTO" and x_ratio > y_ratio)
    size = float(cam.sensor_height if fit == "VERTICAL" else cam.sensor_width)
    sensor = (size, size * y_ratio / x_ratio) if horizontal else (size * x_ratio / y_ratio, size)
    out = {"panorama_type": kind.lower(),
           "longitude_min": float(source.longitude_min), "longitude_max": float(source.longitude_max),
           "latitude_min": float(source.latitude_min), "latitude_max": float(source.latitude_max),
           "fisheye_fov": float(source.fisheye_fov), "fisheye_lens": float(source.fisheye_lens),
           "sensor_width": sensor[0], "sensor_height": sensor[1],
           "fisheye_polynomial": tuple(float(getattr(source, f"fisheye_polynomial_k{i}")) for i in range(5))}
    if kind == "CENTRAL_CYLINDRICAL":  # its longitudes are its own; its heights are over the cylinder's radius
        radius = float(cam.central_cylindrical_radius)
        out.update(longitude_min=float(cam.central_cylindrical_range_u_min),
                   longitude_max=float(cam.central_cylindrical_range_u_max),
                   cylinder_height_min=float(cam.central_cylindrical_range_v_min) / radius,
                   cylinder_height_max=float(cam.central_cylindrical_range_v_max) / radius)
    return out


def export_camera(scene, camera_object, exported: ExportedScene) -> ExportedCamera:
    if camera_object is None or camera_object.type != "CAMERA":
        raise ExportError("the scene has no active camera: add one and make it active (Scene properties > Camera)")
    cam = camera_object.data
    render = scene.render
    width, height = render_size(render)
    panorama = export_panorama(camera_object, width, height, render) if cam.type == "PANO" else None
    matrix = _matrix(camera_object.matrix_world)
    for axis in range(3):  # Blender ignores the camera object's scale
        length = np.linalg.norm(matrix[:3, axis])
        if not length > 0.0 or not math.isfinite(length):
            raise ExportError(f"camera '{camera_object.name}' has a degenerate (zero or non-finite) transform")
        matrix[:3, axis] /= length
    fit = cam.sensor_fit.lower()
    return ExportedCamera(
        matrix=matrix,
        projection="panoramic" if panorama else "orthographic" if cam.type == "ORTHO" else "perspective",
        fov=float(cam.angle_y if fit == "vertical" else cam.angle_x),
        ortho_scale=float(cam.ortho_scale), sensor_fit=fit,
        shift_x=float(cam.shift_x), shift_y=float(cam.shift_y),
        clip_start=float(cam.clip_start), clip_end=float(cam.clip_end),
        width=width, height=height, border=_border(render, width, height), lens=export_lens(camera_object),
        pixel_aspect=float(render.pixel_aspect_y) / float(render.pixel_aspect_x), panorama=panorama)


# ---- Everything ---------------------------------------------------------------------------------------

def export_scene(depsgraph, check_cancel=None, memory=None, changes=None, with_camera=True) -> ExportedScene:
    """Read a render depsgraph into an ExportedScene; raises ExportError for scenes the core cannot render.
    memory/changes (reuse.py): what an earlier render read, and what changed since; None reads everything.
    with_camera=False: the viewport, which renders its own view (viewport.py), needs no scene camera."""
    t0 = time.perf_counter()
    scene = depsgraph.scene_eval if hasattr(depsgraph, "scene_eval") else depsgraph.scene
    exported = ExportedScene()
    materials = MaterialTable(exported, memory, changes)
    materials.id_of(None)  # id 0: objects without a material
    if with_camera:
        exported.camera = export_camera(scene, scene.camera, exported)
    export_meshes(depsgraph, exported, materials, check_cancel, memory, changes)
    exported.background, environment, notes = describe_world(scene.world)
    if environment is not None:
        pixels, srgb = remembered_texels(environment.image, notes, memory, changes)
        if pixels is not None:
            exported.environment = ExportedEnvironment(environment.image.name, pixels, srgb, environment.strength,
                                                       np.asarray(environment.rotation, dtype=np.float32),
                                                       environment.interpolation)
        else:  # Cycles lights the scene with magenta from an environment image it cannot load
            exported.background = tuple(float(c * s) for c, s in zip(MISSING_TEXTURE_COLOR, environment.strength))
    exported.warnings.extend(f"World: {n}" for n in dict.fromkeys(notes))
    exported.seconds = time.perf_counter() - t0
    return exported
