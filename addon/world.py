"""The world as the core sees it: a constant Background colour x strength, or an Environment Texture
(equirectangular) rotated by a Mapping node, read from the world's node tree with the same helpers the
materials use (materials.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass

# An Environment Texture's interpolations are an Image Texture's (INTERPOLATIONS). Cubic is Blender 3.4's
# Cycles' B-spline; 5.0's Cycles filters float maps sharper (README, a known difference).
from .materials import INTERPOLATIONS, _active_output, _clean, _linked_node, _rgb, _scale, _value


@dataclass
class EnvironmentRef:
    """An Environment Texture (equirectangular) lighting the world."""
    image: object                 # bpy.types.Image
    strength: tuple               # Background strength (RGB)
    rotation: tuple               # rows of the 3x3 rotation taking world directions into the image's frame
    interpolation: str            # "linear" | "closest"


def _euler_xyz(rx, ry, rz):
    """Blender's XYZ Euler rotation as rows of Rz @ Ry @ Rx."""
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    rxm = ((1, 0, 0), (0, cx, -sx), (0, sx, cx))
    rym = ((cy, 0, sy), (0, 1, 0), (-sy, 0, cy))
    rzm = ((cz, -sz, 0), (sz, cz, 0), (0, 0, 1))

    def mul(a, b):
        return tuple(tuple(sum(a[r][k] * b[k][c] for k in range(3)) for c in range(3)) for r in range(3))
    return mul(rzm, mul(rym, rxm))


def _environment_rotation(tex, notes):
    """World -> image rotation from a Mapping node on the Environment Texture's Vector (identity if none)."""
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    vector = tex.inputs.get("Vector")
    mapping = _linked_node(vector) if vector is not None else None
    if mapping is None:
        return identity
    if mapping.type == "TEX_COORD":
        return identity  # Generated / Object coordinates of the world are the direction
    if mapping.type != "MAPPING":
        notes.append(f"environment coordinates from '{mapping.name}' ({mapping.bl_idname}) are not supported: "
                     "the plain direction is used")
        return identity
    kind = mapping.vector_type
    source = _linked_node(mapping.inputs["Vector"])
    if source is None or source.type != "TEX_COORD":
        notes.append(f"Mapping '{mapping.name}' is not fed by Texture Coordinate: the plain direction is used")
        return identity
    location = tuple(mapping.inputs["Location"].default_value) if "Location" in mapping.inputs else (0, 0, 0)
    rotation = tuple(mapping.inputs["Rotation"].default_value)
    scale = tuple(mapping.inputs["Scale"].default_value) if "Scale" in mapping.inputs else (1, 1, 1)
    if kind in ("POINT", "TEXTURE") and any(abs(v) > 1e-9 for v in location):
        notes.append(f"Mapping '{mapping.name}': a location offset of the environment is ignored")
    if max(scale) - min(scale) > 1e-6 * max(1.0, abs(max(scale))):
        notes.append(f"Mapping '{mapping.name}': non-uniform scale of the environment is ignored")
    r = _euler_xyz(*rotation)
    if kind == "TEXTURE":  # the inverse transform
        r = tuple(tuple(r[c][k] for c in range(3)) for k in range(3))
    elif kind == "NORMAL":
        notes.append(f"Mapping '{mapping.name}': Normal mapping is treated as Vector")
    return r


def describe_world(world):
    """(background radiance, environment or None, notes) of a world: Background colour x strength, an
    Environment Texture on the Background's colour, or the world colour without nodes."""
    notes = []
    if world is None:
        return (0.0, 0.0, 0.0), None, notes
    tree = world.node_tree if getattr(world, "use_nodes", True) else None
    if tree is None:
        return _clean(_rgb(world.color)), None, notes
    output = _active_output(tree, "OUTPUT_WORLD")
    node = _linked_node(output.inputs["Surface"]) if output is not None else None
    if node is None:
        return (0.0, 0.0, 0.0), None, notes
    if node.type != "BACKGROUND":
        notes.append(f"world shader '{node.name}' ({node.bl_idname}) is not supported yet: the world is black")
        return (0.0, 0.0, 0.0), None, notes
    strength = float(_value(node, notes, "Strength", default=1.0))
    color_socket = node.inputs["Color"]
    source = _linked_node(color_socket) if color_socket.is_linked else None
    if source is not None and source.type == "TEX_ENVIRONMENT":
        if source.image is None:
            notes.append(f"Environment Texture '{source.name}' has no image: the world is black")
            return (0.0, 0.0, 0.0), None, notes
        if source.projection != "EQUIRECTANGULAR":
            notes.append(f"Environment Texture '{source.name}': {source.projection} projection is rendered as "
                         "equirectangular")
        interpolation = INTERPOLATIONS.get(source.interpolation, "linear")
        if source.interpolation not in INTERPOLATIONS:
            notes.append(f"Environment Texture '{source.name}': {source.interpolation} interpolation is rendered "
                         "as Linear")
        rotation = _environment_rotation(source, notes)
        return (0.0, 0.0, 0.0), EnvironmentRef(source.image, _clean((strength,) * 3), rotation, interpolation), notes
    color = _rgb(_value(node, notes, "Color"))
    return _clean(_scale(color, strength)), None, notes
