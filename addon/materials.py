"""Blender materials and worlds as the core's materials: what a node tree means for a diffuse + emission
renderer, and a warning for whatever it has to approximate.

Shader closures combine linearly (Add adds, Mix blends by its factor), so a tree of Diffuse, Principled,
Emission, Add and Mix nodes reduces exactly to one albedo and one emitted radiance. Anything else becomes
a grey diffuse (what Cycles shows for a material it cannot compile) with one warning naming the node.
"""
from __future__ import annotations

import math

from dataclasses import dataclass, field

DEFAULT_ALBEDO = (0.8, 0.8, 0.8)  # Cycles' grey for objects without a material


@dataclass
class TextureRef:
    """An Image Texture node feeding a colour: the image and how it is sampled."""
    image: object                 # bpy.types.Image
    interpolation: str            # "linear" | "closest"
    extension: str                # "repeat" | "extend" | "clip"

    @property
    def key(self):
        return (self.image.name, self.interpolation, self.extension)


@dataclass
class MaterialDescription:
    name: str
    albedo: tuple = DEFAULT_ALBEDO      # with a texture: the factor it is multiplied by
    emission: tuple = (0.0, 0.0, 0.0)   # emitted radiance (colour x strength)
    texture: TextureRef | None = None   # albedo texture
    notes: list = field(default_factory=list)  # what was approximated, for the artist

    @property
    def kind(self) -> str:
        return "emission" if max(self.albedo) <= 0.0 and max(self.emission) > 0.0 else "diffuse"


def _rgb(values) -> tuple:
    return tuple(float(v) for v in tuple(values)[:3])


def _scale(rgb, s):
    return tuple(c * s for c in rgb)


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _active_output(tree, node_type: str):
    outputs = [n for n in tree.nodes if n.type == node_type]
    # Cycles uses the active output whose target is All or Cycles.
    for n in outputs:
        if getattr(n, "is_active_output", False) and getattr(n, "target", "ALL") in ("ALL", "CYCLES"):
            return n
    for n in outputs:
        if getattr(n, "target", "ALL") in ("ALL", "CYCLES"):
            return n
    return None


def _linked_node(socket):
    """The node feeding a socket, through reroutes and muted nodes' pass-through; None if unlinked."""
    seen = 0
    while socket is not None and socket.is_linked and seen < 256:
        link = socket.links[0]
        if not getattr(link, "is_valid", True) or getattr(link, "is_muted", False):
            return None
        node = link.from_node
        if node.type == "REROUTE":
            socket = node.inputs[0]
            seen += 1
            continue
        return node
    return None


def _input(node, *names):
    for name in names:
        socket = node.inputs.get(name)
        if socket is not None:
            return socket
    return None


def _value(node, notes, *names, default=None):
    """An input's unconnected value; a connected input is noted (textures arrive with the material issue)."""
    socket = _input(node, *names)
    if socket is None:
        return default
    if socket.is_linked:
        source = _linked_node(socket)
        if source is not None:
            notes.append(f"'{node.name}' input '{socket.name}' is driven by '{source.name}' ({source.bl_idname}): "
                         "its unconnected value is used")
    return socket.default_value


INTERPOLATIONS = {"Linear": "linear", "Closest": "closest"}
EXTENSIONS = {"REPEAT": "repeat", "EXTEND": "extend", "CLIP": "clip"}


def _texture(node, notes, *names):
    """A TextureRef when the colour input is driven by an Image Texture node we can sample, else None."""
    socket = _input(node, *names)
    if socket is None or not socket.is_linked:
        return None
    source = _linked_node(socket)
    if source is None or source.type != "TEX_IMAGE":
        return None
    if source.image is None:
        notes.append(f"Image Texture '{source.name}' has no image: its unconnected colour is used")
        return None
    interpolation = INTERPOLATIONS.get(source.interpolation)
    if interpolation is None:
        notes.append(f"Image Texture '{source.name}': {source.interpolation} interpolation is rendered as Linear")
        interpolation = "linear"
    extension = EXTENSIONS.get(source.extension)
    if extension is None:
        notes.append(f"Image Texture '{source.name}': {source.extension} extension is rendered as Repeat")
        extension = "repeat"
    if getattr(source, "projection", "FLAT") != "FLAT":
        notes.append(f"Image Texture '{source.name}': {source.projection} projection is rendered as Flat")
    vector = source.inputs.get("Vector")
    coords = _linked_node(vector) if vector is not None else None
    if coords is not None and coords.type not in ("UVMAP", "TEX_COORD"):
        notes.append(f"Image Texture '{source.name}': coordinates from '{coords.name}' ({coords.bl_idname}) are "
                     "not supported: the UV map is used")
    elif coords is not None and coords.type == "TEX_COORD":
        link = vector.links[0]
        if link.from_socket.name != "UV":
            notes.append(f"Image Texture '{source.name}': '{link.from_socket.name}' coordinates are not supported: "
                         "the UV map is used")
    return TextureRef(source.image, interpolation, extension)


def _closure(node, notes, depth=0):
    """(albedo, emission, texture) of the shader closure a node outputs; texture is (TextureRef, weight)
    when the albedo comes from an image (then `albedo` holds what else adds to it)."""
    black = (0.0, 0.0, 0.0)
    if node is None:
        return black, black, None
    if depth > 64:
        notes.append("shader tree deeper than 64 nodes: the rest is ignored")
        return black, black, None
    t = node.type
    if getattr(node, "mute", False):
        return black, black, None
    if t == "BSDF_DIFFUSE":
        texture = _texture(node, notes, "Color")
        if texture is not None:
            return black, black, (texture, 1.0)
        return _rgb(_value(node, notes, "Color")), black, None
    if t == "BSDF_PRINCIPLED":
        texture = _texture(node, notes, "Base Color")
        base = black if texture is not None else _rgb(_value(node, notes, "Base Color"))
        metallic = float(_value(node, notes, "Metallic", default=0.0))
        transmission = float(_value(node, notes, "Transmission Weight", "Transmission", default=0.0))
        if metallic > 0.0 or transmission > 0.0:
            notes.append(f"'{node.name}': metallic/transmission are approximated as diffuse base colour")
        emission = _rgb(_value(node, notes, "Emission Color", "Emission", default=(0.0, 0.0, 0.0, 1.0)))
        strength = float(_value(node, notes, "Emission Strength", default=1.0))
        return base, _scale(emission, strength), (texture, 1.0) if texture is not None else None
    if t == "EMISSION":
        color = _rgb(_value(node, notes, "Color"))
        return black, _scale(color, float(_value(node, notes, "Strength", default=1.0))), None
    if t == "ADD_SHADER":
        a = _closure(_linked_node(node.inputs[0]), notes, depth + 1)
        b = _closure(_linked_node(node.inputs[1]), notes, depth + 1)
        return _add(a[0], b[0]), _add(a[1], b[1]), _combine_textures(a[2], b[2], 1.0, 1.0, notes)
    if t == "MIX_SHADER":
        fac = float(_value(node, notes, "Fac", default=0.5))
        fac = min(1.0, max(0.0, fac))
        a = _closure(_linked_node(node.inputs[1]), notes, depth + 1)
        b = _closure(_linked_node(node.inputs[2]), notes, depth + 1)
        return (_add(_scale(a[0], 1 - fac), _scale(b[0], fac)), _add(_scale(a[1], 1 - fac), _scale(b[1], fac)),
                _combine_textures(a[2], b[2], 1 - fac, fac, notes))
    notes.append(f"'{node.name}' ({node.bl_idname}) is not supported yet: rendered as grey diffuse")
    return DEFAULT_ALBEDO, black, None


def _combine_textures(a, b, weight_a, weight_b, notes):
    if a is not None and b is not None:
        notes.append("two image textures are mixed: only the first is rendered")
        return (a[0], a[1] * weight_a)
    if a is not None:
        return (a[0], a[1] * weight_a)
    if b is not None:
        return (b[0], b[1] * weight_b)
    return None


def _clean(rgb, upper=None):
    out = []
    for c in rgb:
        c = c if c == c and abs(c) != float("inf") else 0.0  # NaN / Inf from drivers or scripts
        c = max(0.0, c)
        out.append(min(upper, c) if upper is not None else c)
    return tuple(out)


def describe_material(material) -> MaterialDescription:
    """What the core renders for a Blender material (None: the default grey)."""
    if material is None:
        return MaterialDescription("(no material)")
    desc = MaterialDescription(material.name)
    tree = material.node_tree if getattr(material, "use_nodes", True) else None
    if tree is None:
        desc.albedo = _clean(_rgb(material.diffuse_color), 1.0)
        return desc
    output = _active_output(tree, "OUTPUT_MATERIAL")
    if output is None:
        desc.notes.append("no Material Output node: rendered black")
        desc.albedo = (0.0, 0.0, 0.0)
        return desc
    albedo, emission, texture = _closure(_linked_node(output.inputs["Surface"]), desc.notes)
    if texture is not None:
        ref, weight = texture
        if max(albedo) > 0.0:
            desc.notes.append("an image texture is mixed with plain colours: rendered as the texture alone")
        desc.texture, albedo = ref, (weight, weight, weight)
    if any(c > 1.0 for c in albedo):
        desc.notes.append("reflects more light than it receives (albedo above 1): clamped to 1")
    desc.albedo, desc.emission = _clean(albedo, 1.0), _clean(emission)
    return desc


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
