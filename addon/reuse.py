"""Re-rendering without redoing work.

With *Persistent Data* on (Render Properties > Performance, the same switch Cycles uses), Blender keeps
the render engine and its depsgraph between renders and lists what changed in ``depsgraph.updates``. The
engine then keeps a ``RenderMemory``:
- the exported mesh arrays per object (``CachedMesh``), so only objects whose geometry changed are read
  again (transforms, materials, lamps, world and camera are re-read every time: they cost little), and a
  re-read mesh equal to the cached one keeps the cached arrays;
- image texels per image, read again only when the image changed;
- the core scene with its BVH, reused when the newly exported scene is the same as the last one;
- the last adrrs training, which the core reuses when only the weight window changed.

Anything the updates cannot pin to an object (an unknown ID type changing) empties the memory: a stale
mesh would be a wrong image, a re-export only costs time. Without Persistent Data, Blender builds a fresh
engine per render and nothing is kept (as in Cycles).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

# ID types whose updates never change exported geometry by themselves (their effect on objects shows up
# as object updates) or are re-read on every render anyway.
HARMLESS = {"Scene", "Collection", "Material", "ShaderNodeTree", "World", "Camera", "Light", "PointLight",
            "SunLight", "SpotLight", "AreaLight", "Image", "Texture", "Screen", "WindowManager", "Workspace",
            "Brush", "Palette", "Text", "Action"}
# ID types that are object data: an update names the data block (by name) whose geometry changed.
GEOMETRY_DATA = {"Mesh", "Curve", "TextCurve", "SurfaceCurve", "MetaBall", "Curves", "PointCloud", "Volume",
                 "Lattice", "Armature", "Key"}


@dataclass
class Changes:
    """What changed since the previous render, from depsgraph.updates."""
    everything: bool = False            # cannot tell: export it all again
    objects: set = field(default_factory=set)   # object names whose evaluated geometry changed
    data: set = field(default_factory=set)      # object data names (meshes, curves...) that changed
    images: set = field(default_factory=set)    # image names whose pixels may have changed
    reasons: list = field(default_factory=list)

    @property
    def geometry(self) -> bool:
        return self.everything or bool(self.objects or self.data)


def changes_since_last_render(depsgraph) -> Changes:
    out = Changes()
    for update in depsgraph.updates:
        data_id = update.id
        kind = type(data_id).__name__
        name = getattr(getattr(data_id, "original", None) or data_id, "name_full", data_id.name)
        if kind == "Object":
            if update.is_updated_geometry:
                out.objects.add(name)
        elif kind in GEOMETRY_DATA:
            # Blender 5 also lists the meshes of a material's users, flagged shading only: not geometry.
            if update.is_updated_geometry or kind == "Key":
                out.data.add(name)
        elif kind == "Image":
            out.images.add(name)
        elif kind == "GeometryNodeTree" or kind not in HARMLESS:
            # A node group can change any object using it; an unknown type could change anything.
            out.everything = True
            out.reasons.append(f"{kind} '{name}' changed")
    return out


@dataclass
class RenderMemory:
    meshes: dict = field(default_factory=dict)   # stable object key -> CachedMesh
    texels: dict = field(default_factory=dict)   # (image name, reader) -> what images.py read
    exported: object = None                      # the last ExportedScene
    signature: tuple = ()                        # its content, to tell whether the core scene can stay
    core_scene: object = None
    trained: object = None                       # adrrs_core.TrainedAdjoint or None


def same_arrays(a, b) -> bool:
    """Two export.ExportedMesh with the same triangulated geometry, normals, UVs, tangents, attributes and
    slot indices (bit for bit)."""
    def same(x, y):
        if x is None or y is None:
            return x is None and y is None
        return x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y)

    def same_attributes(x, y):
        x, y = x or {}, y or {}
        return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
    return all(same(getattr(a, f), getattr(b, f)) for f in ("positions", "triangles", "material_ids", "normals",
                                                              "uvs", "tangents")) and \
        same_attributes(a.attributes, b.attributes)


@dataclass
class CachedMesh:
    """A mesh's arrays with material slot indices; placed() maps them to a render's material table (and
    keeps the result while the table maps the slots the same way, so the arrays stay the same objects)."""
    local: object                # export.ExportedMesh as read, material_ids = slot indices
    lut: np.ndarray | None = None
    mesh: object = None          # the ExportedMesh placed in the current material table
    slots_used: np.ndarray | None = None

    def placed(self, slot_material_ids):
        lut = np.asarray(slot_material_ids, dtype=np.uint32)
        if self.mesh is None or not np.array_equal(lut, self.lut):
            slots = self.local.material_ids.view(np.int32)
            ids = lut[np.clip(slots, 0, len(lut) - 1)] if len(slots) else self.local.material_ids
            # The distinct slots are sorted once per mesh read (a million triangles: tens of milliseconds),
            # not on every render or viewport update.
            if self.slots_used is None:
                self.slots_used = np.unique(np.clip(slots, 0, None)) if len(slots) else np.zeros(0, np.int32)
            used = np.unique(lut[np.clip(self.slots_used, 0, len(lut) - 1)]) if len(slots) else ids
            self.lut, self.mesh = lut, dataclasses.replace(self.local, material_ids=ids, used_materials=used)
        return self.mesh


def scene_signature(exported) -> tuple:
    """Everything of an ExportedScene the core scene is built from, in comparable form. Mesh arrays by
    identity (a cached mesh is the same object; a re-read one is new), the rest by value."""
    def frozen(value):
        if isinstance(value, dict):
            return tuple(sorted((k, frozen(v)) for k, v in value.items()))
        if isinstance(value, (list, tuple)):
            return tuple(frozen(v) for v in value)
        if isinstance(value, np.ndarray):
            return (value.shape, value.dtype.str, value.tobytes()) if value.size <= 64 else ("array", id(value))
        return value

    # Every closure and material-wide input by value, node graphs included (by their nodes: an edit inside a
    # graph, or of a normal map's strength, is a shading change like any other).
    texture_ids = list(range(len(exported.textures)))

    def graph_key(graph):
        return graph.key
    materials = tuple((m.kind, m.emission, tuple(frozen(c.core_dict(texture_ids, graph_key)) for c in m.closures),
                       frozen(m.texture_arguments(texture_ids, graph_key))) for m in exported.materials)
    instances = (tuple((index, matrix.tobytes()) for index, matrix in exported.instances),
                 frozen(exported.instance_arguments))
    meshes = tuple((id(m.positions), id(m.triangles), m.material_ids.tobytes() if len(m.material_ids) < 4096
                    else id(m.material_ids), id(m.normals), id(m.uvs)) for m in exported.meshes)
    textures = tuple((t.name, id(t.pixels), t.srgb, t.wrap, t.filter, tuple((n, id(p), srgb) for n, p, srgb in t.tiles))
                     for t in exported.textures)
    lamps = tuple((lamp.kind, frozen(lamp.params)) for lamp in exported.lamps)
    env = exported.environment
    world = (exported.background, None if env is None else
             (env.name, id(env.pixels), env.srgb, env.strength, env.rotation.tobytes(), env.filter))
    return (materials, meshes, instances, textures, lamps, world)


def same_geometry(signature, other) -> bool:
    """Two scene signatures with the same meshes and placements: only shading (materials, textures,
    lamps, world) differs, which the core swaps without rebuilding its BVH (core_bridge.replace_shading)."""
    return bool(signature) and bool(other) and signature[1:3] == other[1:3]
