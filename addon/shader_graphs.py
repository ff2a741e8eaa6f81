"""The texture and colour nodes between images and a BSDF input, compiled into the core's shader graphs
(core/src/shader_graph.h): one list of nodes in evaluation order per input, each reading earlier ones.

What Blender converts implicitly between sockets becomes explicit here (a colour into a float socket is
its luminance, a vector its average; a float into a colour socket is grey), so the core's nodes always
read what they expect. Color Ramps are baked into 256-entry tables with Blender's own evaluator, as
Cycles bakes them. A node this compiler does not know makes the whole input fall back to its unconnected
value, with a note naming the node (the rest of the material still renders).
"""
from __future__ import annotations

from dataclasses import dataclass, field

TABLE_SIZE = 256       # the core's ShaderGraph::kTableSize
MAX_NODES = 128        # the core's ShaderGraph::kMaxNodes

MIX_BLENDS = {"MIX": "mix", "ADD": "add", "MULTIPLY": "multiply", "SUBTRACT": "subtract", "SCREEN": "screen",
              "DIVIDE": "divide", "DIFFERENCE": "difference", "DARKEN": "darken", "LIGHTEN": "lighten",
              "OVERLAY": "overlay", "EXCLUSION": "exclusion", "DODGE": "dodge", "BURN": "burn", "HUE": "hue",
              "SATURATION": "saturation", "VALUE": "value", "COLOR": "color", "SOFT_LIGHT": "soft_light",
              "LINEAR_LIGHT": "linear_light"}
MATH_OPS = {"ADD": "add", "SUBTRACT": "subtract", "MULTIPLY": "multiply", "DIVIDE": "divide",
            "MULTIPLY_ADD": "multiply_add", "POWER": "power", "LOGARITHM": "logarithm", "SQRT": "sqrt",
            "ABSOLUTE": "absolute", "MINIMUM": "minimum", "MAXIMUM": "maximum", "LESS_THAN": "less_than",
            "GREATER_THAN": "greater_than", "SIGN": "sign", "ROUND": "round", "FLOOR": "floor", "CEIL": "ceil",
            "FRACT": "fraction", "MODULO": "modulo", "SINE": "sine", "COSINE": "cosine", "SNAP": "snap",
            "INVERSE_SQRT": "inverse_sqrt", "RADIANS": "radians", "DEGREES": "degrees",
            "FLOORED_MODULO": "floored_modulo", "TRUNC": "trunc", "WRAP": "wrap", "PINGPONG": "pingpong",
            "TANGENT": "tangent", "SINH": "sinh", "COSH": "cosh", "TANH": "tanh", "ARCSINE": "arcsine",
            "ARCCOSINE": "arccosine", "ARCTANGENT": "arctangent", "ARCTAN2": "arctan2", "EXPONENT": "exponent",
            "COMPARE": "compare", "SMOOTH_MIN": "smooth_min", "SMOOTH_MAX": "smooth_max"}
MAP_RANGES = {"LINEAR": "linear", "STEPPED": "stepped", "SMOOTHSTEP": "smoothstep", "SMOOTHERSTEP": "smootherstep"}
MAPPINGS = {"POINT": "point", "TEXTURE": "texture", "VECTOR": "vector", "NORMAL": "normal"}
NOISE_TYPES = {"FBM": "fbm", "MULTIFRACTAL": "multifractal", "RIDGED_MULTIFRACTAL": "ridged_multifractal",
               "HYBRID_MULTIFRACTAL": "hybrid_multifractal", "HETERO_TERRAIN": "hetero_terrain"}
VORONOI_FEATURES = {name: name.lower() for name in ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE", "N_SPHERE_RADIUS")}
VORONOI_METRICS = {name: name.lower() for name in ("EUCLIDEAN", "MANHATTAN", "CHEBYCHEV", "MINKOWSKI")}
VORONOI_OUTPUTS = {"Distance": "distance", "Color": "color", "Position": "position", "W": "w", "Radius": "radius"}
VECTOR_MATH_OPS = {name: name.lower() for name in (
    "ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT", "PROJECT", "REFLECT", "REFRACT",
    "FACEFORWARD", "DOT_PRODUCT", "DISTANCE", "LENGTH", "SCALE", "NORMALIZE", "ABSOLUTE", "POWER", "SIGN",
    "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP", "SNAP", "SINE", "COSINE", "TANGENT")}


class Unsupported(Exception):
    """A node (or a setting of one) the graph compiler cannot express: the input falls back."""


@dataclass
class GraphRef:
    """A BSDF input's node graph: the core's node dicts, with each image node's "image" a TextureRef that
    the export replaces by its texture index (`texture`)."""
    nodes: list = field(default_factory=list)
    uses_uv: bool = False   # some node reads the UV map (the mesh then needs its UVs)
    # The mesh attributes its Attribute, Color Attribute and named UV Map nodes read (the mesh then
    # exports them): names, "" for the mesh's render colour attribute.
    attributes: set = field(default_factory=set)

    label = "nodes"  # for the artist's notes (a TextureRef names its image)

    @property
    def key(self):
        return repr([{k: (v.key if k == "image" else v) for k, v in n.items()} for n in self.nodes])

    def core_nodes(self, core_texture_ids) -> list:
        """add_graph's node dicts; core_texture_ids maps exported texture indices to the core's."""
        out = []
        for node in self.nodes:
            n = {k: v for k, v in node.items() if k not in ("image", "texture_index")}
            if node["op"] == "image":
                n["texture"] = core_texture_ids[node["texture_index"]]
            out.append(n)
        return out


class _Compiler:
    def __init__(self, notes, image_ref, linked_source):
        self.graph = GraphRef()
        self.notes = notes
        self.image_ref = image_ref          # (Image Texture node, channel) -> TextureRef, noting what it approximates
        self.linked_source = linked_source  # socket -> (node, from_socket) through reroutes, or None
        self.done = {}

    def emit(self, node: dict) -> int:
        if len(self.graph.nodes) >= MAX_NODES:
            raise Unsupported(f"more than {MAX_NODES} nodes")
        self.graph.nodes.append(node)
        return len(self.graph.nodes) - 1

    def const(self, value) -> int:
        if isinstance(value, (int, float)):
            return self.emit({"op": "constant", "value": float(value)})
        v = tuple(float(x) for x in tuple(value)[:3])
        return self.emit({"op": "constant", "value": v + (0.0,) * (3 - len(v))})

    def socket(self, socket, want: str) -> int:
        """The node index of what a node's input socket reads, converted to `want` ('VALUE', 'RGBA', 'VECTOR')."""
        if not getattr(socket, "enabled", True):  # a socket the node's settings hide: unread, even when linked
            return self.const(0.0 if socket.type == "VALUE" else (0.0, 0.0, 0.0))
        source = self.linked_source(socket)
        if source is None:
            if socket.is_linked:
                raise Unsupported(f"input '{socket.name}' is linked through a muted or invalid link")
            value = socket.default_value
            return self.const(value if socket.type != "VALUE" else float(value))
        node, out = source
        index = self.output(node, out)
        have = out.type
        if want == "VALUE" and have == "RGBA":
            return self.emit({"op": "luminance", "inputs": [index]})
        if want == "VALUE" and have == "VECTOR":
            return self.emit({"op": "average", "inputs": [index]})
        return index

    def output(self, node, out) -> int:
        key = (node.name, out.identifier)
        if key not in self.done:
            if getattr(node, "mute", False):
                raise Unsupported(f"'{node.name}' is muted")
            handler = NODES.get(node.type)
            if handler is None:
                raise Unsupported(f"'{node.name}' ({node.bl_idname}) is not supported")
            self.done[key] = handler(self, node, out)
        return self.done[key]

    def inputs(self, node, *names_and_types):
        return [self.socket(_named(node, name), want) for name, want in names_and_types]


def _named(node, key):
    """A node's input by identifier (stable across Blenders: 5.0 shows 'Fac' sockets as 'Factor'), else name."""
    for socket in node.inputs:
        if socket.identifier == key:
            return socket
    socket = node.inputs.get(key)
    if socket is None:
        raise Unsupported(f"'{node.name}' has no input '{key}'")
    return socket


def _enabled(node, want_type):
    """A node's enabled inputs of one socket type, in order (nodes with per-type socket sets)."""
    return [s for s in node.inputs if s.type == want_type and getattr(s, "enabled", True)]


IMAGE_PROJECTIONS = {"FLAT": "flat", "BOX": "box", "SPHERE": "sphere", "TUBE": "tube"}


def _image(c, node, out):
    channel = "alpha" if out.identifier == "Alpha" else "color"
    ref = c.image_ref(node, channel)
    if ref is None:
        raise Unsupported(f"Image Texture '{node.name}' has no image")
    vector = next((s for s in node.inputs if s.identifier == "Vector"), None)
    if vector is not None and vector.is_linked:
        coords = c.socket(vector, "VECTOR")
    else:
        coords = c.emit({"op": "coordinates", "mode": "uv"})
        c.graph.uses_uv = True
    projection = getattr(node, "projection", "FLAT")
    if projection not in IMAGE_PROJECTIONS:
        raise Unsupported(f"Image Texture '{node.name}': {projection} projection")
    image = {"op": "image", "mode": IMAGE_PROJECTIONS[projection], "inputs": [coords], "image": ref,
             "texture_index": None}
    if projection == "BOX":
        image["blend"] = min(1.0, max(0.0, float(node.projection_blend)))
    return c.emit(image)


def _texture_coordinates(c, node, out):
    modes = {"UV": "uv", "Generated": "generated", "Object": "object"}
    if out.identifier not in modes:
        raise Unsupported(f"'{node.name}': {out.name} coordinates are not supported")
    if out.identifier == "Object" and getattr(node, "object", None) is not None:
        raise Unsupported(f"'{node.name}': Object coordinates of another object are not supported")
    c.graph.uses_uv |= out.identifier == "UV"
    return c.emit({"op": "coordinates", "mode": modes[out.identifier]})


def _uv_map(c, node, out):
    if getattr(node, "from_instancer", False):
        raise Unsupported(f"'{node.name}': UVs from the instancer are not supported")
    if node.uv_map:  # that map, read as the mesh attribute of its name: (u, v, 0)
        return _read_attribute(c, node.uv_map, "color")
    c.graph.uses_uv = True  # no map named: the render UV map
    return c.emit({"op": "coordinates", "mode": "uv"})


# Attribute and Color Attribute outputs by the attribute op's (Vector reads what Color does).
ATTRIBUTE_OUTPUTS = {"Color": "color", "Vector": "color", "Fac": "float", "Alpha": "alpha"}


# Names Cycles resolves to its own built-in attributes (Attribute::standard_name), not to a mesh attribute
# of that name: "heat" is a volume's heat, "uv" the render UV map, "generated" the Generated coordinates.
CYCLES_STANDARD_ATTRIBUTES = frozenset((
    "N", "uv", "generated", "generated_transform", "tangent", "tangent_sign", "undisplaced_tangent",
    "undisplaced_tangent_sign", "vertex_color", "undeformed", "undisplaced", "undisplaced_N", "motion_P",
    "motion_N", "particle", "curve_intercept", "curve_length", "curve_random", "point_random", "ptex_face_id",
    "ptex_uv", "density", "color", "flame", "heat", "temperature", "velocity", "velocity_x", "velocity_y",
    "velocity_z", "pointiness", "random_per_island", "shadow_transparency"))


def _read_attribute(c, name, output):
    if name in CYCLES_STANDARD_ATTRIBUTES:
        raise Unsupported(f"'{name}' is one of Cycles' built-in attribute names (it reads its own data, not the "
                          "mesh attribute): not supported")
    c.graph.attributes.add(name)
    return c.emit({"op": "attribute", "name": name, "output": output})


def _attribute(c, node, out):  # the Attribute node: a mesh attribute by name (Geometry type)
    if node.attribute_type != "GEOMETRY":
        raise Unsupported(f"'{node.name}': {node.attribute_type.title()} attributes are not supported")
    return _read_attribute(c, node.attribute_name, ATTRIBUTE_OUTPUTS[out.identifier])


def _color_attribute(c, node, out):  # the Color Attribute node; no name: the mesh's render colour attribute
    return _read_attribute(c, node.layer_name, ATTRIBUTE_OUTPUTS[out.identifier])


def _mapping(c, node, out):
    kind = MAPPINGS[node.vector_type]
    vector = c.socket(_named(node, "Vector"), "VECTOR")
    location = c.socket(_named(node, "Location"), "VECTOR") if kind in ("point", "texture") else c.const((0, 0, 0))
    rotation, scale = c.inputs(node, ("Rotation", "VECTOR"), ("Scale", "VECTOR"))
    return c.emit({"op": "mapping", "mode": kind, "inputs": [vector, location, rotation, scale]})


def _blend(node):
    blend = MIX_BLENDS.get(node.blend_type)
    if blend is None:
        raise Unsupported(f"'{node.name}': blend mode {node.blend_type} is not supported")
    return blend


def _mix_rgb(c, node, out):  # the legacy MixRGB node: its factor always clamped
    fac, a, b = c.inputs(node, ("Fac", "VALUE"), ("Color1", "RGBA"), ("Color2", "RGBA"))
    return c.emit({"op": "mix", "mode": _blend(node), "inputs": [fac, a, b], "clamp_factor": True,
                   "clamp": bool(node.use_clamp)})


def _mix(c, node, out):  # Blender 3.4+'s Mix node (Float, Vector, Color)
    kind = node.data_type
    if kind == "VECTOR" and node.factor_mode != "UNIFORM":
        raise Unsupported(f"'{node.name}': a non-uniform vector factor is not supported")
    suffix = {"FLOAT": "Float", "VECTOR": "Vector", "RGBA": "Color"}.get(kind)
    if suffix is None:
        raise Unsupported(f"'{node.name}': {kind} mixing is not supported")
    sockets = {s.identifier: s for s in node.inputs}
    want = {"Float": "VALUE", "Vector": "VECTOR", "Color": "RGBA"}[suffix]
    fac = c.socket(sockets["Factor_Float"], "VALUE")
    a, b = c.socket(sockets[f"A_{suffix}"], want), c.socket(sockets[f"B_{suffix}"], want)
    blend = _blend(node) if kind == "RGBA" else "mix"
    return c.emit({"op": "mix", "mode": blend, "inputs": [fac, a, b], "clamp_factor": bool(node.clamp_factor),
                   "clamp": kind == "RGBA" and bool(node.clamp_result)})


def _math(c, node, out):
    op = MATH_OPS.get(node.operation)
    if op is None:
        raise Unsupported(f"'{node.name}': Math {node.operation} is not supported")
    ins = [c.socket(node.inputs[i], "VALUE") for i in range(3)]
    return c.emit({"op": "math", "mode": op, "inputs": ins, "clamp": bool(node.use_clamp)})


def _invert(c, node, out):
    return c.emit({"op": "invert", "inputs": c.inputs(node, ("Fac", "VALUE"), ("Color", "RGBA"))})


def _gamma(c, node, out):
    return c.emit({"op": "gamma", "inputs": c.inputs(node, ("Color", "RGBA"), ("Gamma", "VALUE"))})


def _blackbody(c, node, out):
    return c.emit({"op": "blackbody", "inputs": c.inputs(node, ("Temperature", "VALUE"))})


def _bright_contrast(c, node, out):
    return c.emit({"op": "bright_contrast",
                   "inputs": c.inputs(node, ("Color", "RGBA"), ("Bright", "VALUE"), ("Contrast", "VALUE"))})


def _hue_saturation(c, node, out):
    return c.emit({"op": "hue_saturation",
                   "inputs": c.inputs(node, ("Hue", "VALUE"), ("Saturation", "VALUE"), ("Value", "VALUE"),
                                      ("Fac", "VALUE"), ("Color", "RGBA"))})


def _map_range(c, node, out):
    if getattr(node, "data_type", "FLOAT") != "FLOAT":
        raise Unsupported(f"'{node.name}': vector Map Range is not supported")
    floats = _enabled(node, "VALUE")
    if len(floats) < 5:
        raise Unsupported(f"'{node.name}': unexpected inputs")
    ins = [c.socket(s, "VALUE") for s in floats[:5]]
    steps = next((s for s in node.inputs if s.identifier == "Steps"), None)
    ins.append(c.socket(steps, "VALUE") if steps is not None else c.const(4.0))
    return c.emit({"op": "map_range", "mode": MAP_RANGES[node.interpolation_type], "inputs": ins,
                   "clamp": bool(node.clamp)})


SEPARATE_CHANNELS = {"RGB": ("r", "g", "b"), "HSV": ("h", "s", "v"), "HSL": ("hsl_h", "hsl_s", "hsl_l")}


def _separate(c, node, out):
    mode = getattr(node, "mode", "RGB")  # Separate Color (3.3+); the legacy Separate RGB has none
    if mode not in SEPARATE_CHANNELS:
        raise Unsupported(f"'{node.name}': {mode} mode is not supported")
    channel = [o.identifier for o in node.outputs].index(out.identifier)  # R, G, B (or H, S, V / L) in order
    colour = c.socket(node.inputs[0], "RGBA")
    return c.emit({"op": "separate", "mode": SEPARATE_CHANNELS[mode][channel], "inputs": [colour]})


def _combine(c, node, out):
    mode = getattr(node, "mode", "RGB")
    if mode not in SEPARATE_CHANNELS:
        raise Unsupported(f"'{node.name}': {mode} mode is not supported")
    ins = [c.socket(node.inputs[i], "VALUE") for i in range(3)]
    return c.emit({"op": "combine", "mode": mode.lower(), "inputs": ins})


def _color_ramp(c, node, out):
    ramp = node.color_ramp
    fac = c.socket(_named(node, "Fac"), "VALUE")
    table = []
    for i in range(TABLE_SIZE):
        rgba = tuple(ramp.evaluate(i / (TABLE_SIZE - 1)))
        table.extend((rgba[3],) * 3 if out.identifier == "Alpha" else rgba[:3])
    mode = "constant" if ramp.interpolation == "CONSTANT" else "linear"
    return c.emit({"op": "ramp", "mode": mode, "inputs": [fac], "table": table})


def _curve_table(node, channels):
    """A curve mapping baked as Cycles bakes it (channels: 'rgb', 'xyz' or 'float'): TABLE_SIZE samples
    over the x range its curves' end points span, each channel(x) evaluated by Blender's own
    CurveMapping.evaluate; extrapolated beyond that range if the mapping's Extend is Extrapolated
    (Cycles' line through the last two samples), else clamped."""
    mapping = node.mapping
    mapping.initialize()
    used = list(mapping.curves)[:{"rgb": 4, "xyz": 3, "float": 1}[channels]]
    lo = min(curve.points[0].location[0] for curve in used)
    hi = max(curve.points[-1].location[0] for curve in used)
    if not hi > lo:
        raise Unsupported(f"'{node.name}': its curves span no x range")
    table = []
    for i in range(TABLE_SIZE):
        x = lo + i / (TABLE_SIZE - 1) * (hi - lo)
        if channels == "float":
            table.extend((mapping.evaluate(mapping.curves[0], x),) * 3)
            continue
        if channels == "rgb":  # the combined curve (the fourth) first, then each channel's own
            x = mapping.evaluate(mapping.curves[3], x)
        table.extend(mapping.evaluate(mapping.curves[k], x) for k in range(3))
    return {"table": table, "domain": (lo, hi), "extrapolate": mapping.extend == "EXTRAPOLATED"}


def _rgb_curves(c, node, out):
    fac, colour = c.inputs(node, ("Fac", "VALUE"), ("Color", "RGBA"))
    return c.emit({"op": "curves", "mode": "rgb", "inputs": [fac, colour], **_curve_table(node, "rgb")})


def _vector_curves(c, node, out):  # per axis, as RGB Curves per channel without the combined curve
    fac, vector = c.inputs(node, ("Fac", "VALUE"), ("Vector", "VECTOR"))
    return c.emit({"op": "curves", "mode": "rgb", "inputs": [fac, vector], **_curve_table(node, "xyz")})


def _float_curve(c, node, out):
    fac, value = c.inputs(node, ("Factor", "VALUE"), ("Value", "VALUE"))
    return c.emit({"op": "curves", "mode": "float", "inputs": [fac, value], **_curve_table(node, "float")})


def _rgb_to_bw(c, node, out):
    return c.emit({"op": "luminance", "inputs": [c.socket(_named(node, "Color"), "RGBA")]})


def _checker(c, node, out):
    coords = _texture_vector(c, node)
    a, b, scale = c.inputs(node, ("Color1", "RGBA"), ("Color2", "RGBA"), ("Scale", "VALUE"))
    return c.emit({"op": "checker", "mode": "fac" if out.identifier == "Fac" else "color",
                   "inputs": [coords, a, b, scale]})


def _texture_vector(c, node):
    """A procedural texture's Vector: what is linked, else the mesh's Generated coordinates (Blender's
    implicit default for textures)."""
    vector = _named(node, "Vector")
    return c.socket(vector, "VECTOR") if vector.is_linked else c.emit({"op": "coordinates", "mode": "generated"})


def _optional(c, node, key, default):
    """An input an older Blender does not have (3.x: Noise's Lacunarity, Offset, Gain and Voronoi's Detail,
    Roughness, Lacunarity) is its fixed value there."""
    socket = next((s for s in node.inputs if s.identifier == key), None)
    return c.socket(socket, "VALUE") if socket is not None else c.const(default)


def _noise(c, node, out):
    kind = NOISE_TYPES.get(getattr(node, "noise_type", "FBM"))  # 3.x: fBM only
    if kind is None:
        raise Unsupported(f"'{node.name}': noise type {node.noise_type} is not supported")
    vector = _texture_vector(c, node)
    w, scale, detail, roughness = c.inputs(node, ("W", "VALUE"), ("Scale", "VALUE"), ("Detail", "VALUE"),
                                           ("Roughness", "VALUE"))
    lacunarity, offset, gain = (_optional(c, node, key, default)
                                for key, default in (("Lacunarity", 2.0), ("Offset", 0.0), ("Gain", 1.0)))
    if not any(s.identifier == "Lacunarity" for s in node.inputs):  # 3.x clamps the roughness to [0, 1]
        roughness = c.emit({"op": "math", "mode": "minimum", "inputs": [roughness, c.const(1.0), roughness]})
    distortion = c.socket(_named(node, "Distortion"), "VALUE")
    return c.emit({"op": "noise", "mode": kind, "dimensions": int(node.noise_dimensions[0]),
                   "normalize": bool(getattr(node, "normalize", True)),
                   "output": "color" if out.identifier == "Color" else "fac",
                   "inputs": [vector, w, scale, detail, roughness, lacunarity, offset, gain, distortion]})


def _blender_generation():
    """Which Blender's textures to draw (the core's VoronoiGeneration: 4.0 added Voronoi's octaves and
    unclamped fBM roughness, 5.0 changed Voronoi's cell hash)."""
    import bpy
    return "blender3" if bpy.app.version < (4, 0, 0) else "blender4" if bpy.app.version < (5, 0, 0) else "blender5"


def _voronoi(c, node, out):
    feature, metric = VORONOI_FEATURES.get(node.feature), VORONOI_METRICS.get(node.distance)
    output = VORONOI_OUTPUTS.get(out.identifier)
    if feature is None or metric is None or output is None:
        raise Unsupported(f"'{node.name}': Voronoi {node.feature} / {node.distance} / {out.identifier} "
                          "is not supported")
    vector = _texture_vector(c, node)
    w, scale = c.inputs(node, ("W", "VALUE"), ("Scale", "VALUE"))
    detail, roughness, lacunarity = (_optional(c, node, key, default)  # 4.0+: the octaves
                                     for key, default in (("Detail", 0.0), ("Roughness", 0.5), ("Lacunarity", 2.0)))
    smoothness, exponent, randomness = c.inputs(node, ("Smoothness", "VALUE"), ("Exponent", "VALUE"),
                                                ("Randomness", "VALUE"))
    return c.emit({"op": "voronoi", "mode": feature, "metric": metric, "generation": _blender_generation(),
                   "dimensions": int(node.voronoi_dimensions[0]),
                   "normalize": bool(getattr(node, "normalize", False)), "output": output,
                   "inputs": [vector, w, scale, detail, roughness, lacunarity, smoothness, exponent, randomness]})


def _maths(c):
    """Emitters of single Math nodes (Blender's rounding, op by op): m("add", a, b)."""
    def m(mode, a, b=None, third=None, clamp=False):
        return c.emit({"op": "math", "mode": mode, "inputs": [a, a if b is None else b, a if third is None else third],
                       "clamp": clamp})
    return m


TWO_PI = 6.283185307179586  # Cycles' M_2PI_F (rounded to float32 as the core reads it)


def _gradient(c, node, out):
    """The Gradient Texture as Cycles computes it, in Math and Vector Math nodes."""
    m, k = _maths(c), c.const
    v = _texture_vector(c, node)
    x = c.emit({"op": "separate", "mode": "r", "inputs": [v]})
    y = c.emit({"op": "separate", "mode": "g", "inputs": [v]})
    kind = node.gradient_type
    if kind == "LINEAR":
        f = x
    elif kind == "QUADRATIC":
        r = m("maximum", x, k(0.0))
        f = m("multiply", r, r)
    elif kind == "EASING":
        r = m("maximum", x, k(0.0), clamp=True)
        t = m("multiply", r, r)
        f = m("subtract", m("multiply", k(3.0), t), m("multiply", m("multiply", k(2.0), t), r))
    elif kind == "DIAGONAL":
        f = m("multiply", m("add", x, y), k(0.5))
    elif kind == "RADIAL":
        f = m("add", m("divide", m("arctan2", y, x), k(TWO_PI)), k(0.5))
    elif kind in ("SPHERICAL", "QUADRATIC_SPHERE"):
        length = c.emit({"op": "vector_math", "mode": "length", "output": "value",
                         "inputs": [v, v, v, k(1.0)]})
        r = m("maximum", m("subtract", k(0.999999), length), k(0.0))  # biased: exactly 0 on the unit sphere
        f = r if kind == "SPHERICAL" else m("multiply", r, r)
    else:
        raise Unsupported(f"'{node.name}': gradient type {kind} is not supported")
    return m("add", f, k(0.0), clamp=True)


WAVE_RING_MASKS = {"X": (0.0, 1.0, 1.0), "Y": (1.0, 0.0, 1.0), "Z": (1.0, 1.0, 0.0), "SPHERICAL": (1.0, 1.0, 1.0)}


def _wave(c, node, out):
    """The Wave Texture as Cycles computes it, in Math, Vector Math and Noise nodes: bands or rings of
    20 x the coordinate (or distance), shifted by the phase and a distorting fBM noise, through the profile."""
    m, k = _maths(c), c.const
    v = _texture_vector(c, node)
    scale, distortion, detail, detail_scale, roughness, phase = c.inputs(
        node, ("Scale", "VALUE"), ("Distortion", "VALUE"), ("Detail", "VALUE"), ("Detail Scale", "VALUE"),
        ("Detail Roughness", "VALUE"), ("Phase Offset", "VALUE"))

    def vmath(mode, a, b=None, s=None, output="vector"):
        return c.emit({"op": "vector_math", "mode": mode, "output": output,
                       "inputs": [a, a if b is None else b, a, k(1.0) if s is None else s]})
    p = vmath("scale", v, s=scale)
    p = vmath("scale", vmath("add", p, k((1e-6,) * 3)), s=k(0.999999))  # Cycles' guard on unit coordinates
    if node.wave_type == "BANDS":
        axis = node.bands_direction
        if axis == "DIAGONAL":
            parts = [c.emit({"op": "separate", "mode": ch, "inputs": [p]}) for ch in "rgb"]
            n = m("multiply", m("add", m("add", parts[0], parts[1]), parts[2]), k(10.0))
        else:
            n = m("multiply", c.emit({"op": "separate", "mode": "rgb"["XYZ".index(axis)], "inputs": [p]}), k(20.0))
    else:
        mask = WAVE_RING_MASKS[node.rings_direction]
        ring = p if node.rings_direction == "SPHERICAL" else vmath("multiply", p, k(mask))
        n = m("multiply", vmath("length", ring, output="value"), k(20.0))
    n = m("add", n, phase)
    if _blender_generation() == "blender3":  # Blender 3.x's fBM clamps the roughness to [0, 1]
        roughness = m("minimum", m("maximum", roughness, k(0.0)), k(1.0))
    fbm = c.emit({"op": "noise", "mode": "fbm", "dimensions": 3, "normalize": True, "output": "fac",
                  "inputs": [p, k(0.0), detail_scale, detail, roughness, k(2.0), k(0.0), k(1.0), k(0.0)]})
    n = m("add", n, m("multiply", distortion, m("multiply_add", fbm, k(2.0), k(-1.0))))
    profile = node.wave_profile
    if profile == "SIN":
        return m("multiply_add", m("sine", m("subtract", n, k(TWO_PI / 4))), k(0.5), k(0.5))
    turns = m("divide", n, k(TWO_PI))
    if profile == "SAW":
        return m("fraction", turns)
    return m("multiply", m("absolute", m("subtract", turns, m("floor", m("add", turns, k(0.5))))), k(2.0))


def _white_noise(c, node, out):
    # An unlinked Vector is (0, 0, 0), not the Generated coordinates: Cycles links no default to it.
    vector, w = c.inputs(node, ("Vector", "VECTOR"), ("W", "VALUE"))
    return c.emit({"op": "white_noise", "dimensions": int(node.noise_dimensions[0]),
                   "output": "color" if out.identifier == "Color" else "value", "inputs": [vector, w]})


def _brick(c, node, out):
    vector = _texture_vector(c, node)
    colours = c.inputs(node, ("Color1", "RGBA"), ("Color2", "RGBA"), ("Mortar", "RGBA"))
    values = c.inputs(node, ("Scale", "VALUE"), ("Mortar Size", "VALUE"), ("Mortar Smooth", "VALUE"),
                      ("Bias", "VALUE"), ("Brick Width", "VALUE"), ("Row Height", "VALUE"))
    return c.emit({"op": "brick", "output": "fac" if out.identifier == "Fac" else "color",
                   "generation": _blender_generation(),
                   "offset": float(node.offset), "offset_frequency": int(node.offset_frequency),
                   "squash": float(node.squash), "squash_frequency": int(node.squash_frequency),
                   "inputs": [vector, *colours, *values]})


def _magic(c, node, out):
    vector = _texture_vector(c, node)
    scale, distortion = c.inputs(node, ("Scale", "VALUE"), ("Distortion", "VALUE"))
    return c.emit({"op": "magic", "mode": int(node.turbulence_depth),
                   "output": "fac" if out.identifier == "Fac" else "color", "inputs": [vector, scale, distortion]})


OBJECT_INFO_OUTPUTS = {"Location": "location", "Color": "color", "Alpha": "alpha", "Object Index": "index",
                       "Random": "random"}


def _object_info(c, node, out):
    mode = OBJECT_INFO_OUTPUTS.get(out.identifier)
    if mode is None:
        raise Unsupported(f"'{node.name}': Object Info's {out.name} output is not supported")
    return c.emit({"op": "object_info", "mode": mode})


def _vector_math(c, node, out):
    op = VECTOR_MATH_OPS.get(node.operation)
    if op is None:
        raise Unsupported(f"'{node.name}': Vector Math {node.operation} is not supported")
    ins = [c.socket(_named(node, key), "VECTOR") for key in ("Vector", "Vector_001", "Vector_002")]
    ins.append(c.socket(_named(node, "Scale"), "VALUE"))
    return c.emit({"op": "vector_math", "mode": op, "inputs": ins,
                   "output": "value" if out.identifier == "Value" else "vector"})


def _separate_xyz(c, node, out):
    channel = "rgb"[[o.identifier for o in node.outputs].index(out.identifier)]
    return c.emit({"op": "separate", "mode": channel, "inputs": [c.socket(node.inputs[0], "VECTOR")]})


def _combine_xyz(c, node, out):
    return c.emit({"op": "combine", "mode": "rgb", "inputs": [c.socket(node.inputs[i], "VALUE") for i in range(3)]})


def _value(c, node, out):
    return c.const(float(node.outputs[0].default_value))


def _rgb_node(c, node, out):
    return c.const(node.outputs[0].default_value)


NODES = {"TEX_IMAGE": _image, "TEX_COORD": _texture_coordinates, "UVMAP": _uv_map, "MAPPING": _mapping,
         "MIX_RGB": _mix_rgb, "MIX": _mix, "MATH": _math, "INVERT": _invert, "GAMMA": _gamma,
         "BRIGHTCONTRAST": _bright_contrast, "HUE_SAT": _hue_saturation, "MAP_RANGE": _map_range,
         "SEPRGB": _separate, "SEPARATE_COLOR": _separate, "COMBRGB": _combine, "COMBINE_COLOR": _combine,
         "VALTORGB": _color_ramp, "RGBTOBW": _rgb_to_bw, "TEX_CHECKER": _checker, "TEX_NOISE": _noise,
         "TEX_VORONOI": _voronoi, "TEX_GRADIENT": _gradient, "TEX_WAVE": _wave, "TEX_WHITE_NOISE": _white_noise,
         "TEX_BRICK": _brick, "TEX_MAGIC": _magic, "OBJECT_INFO": _object_info,
         "VECT_MATH": _vector_math, "CURVE_RGB": _rgb_curves, "CURVE_FLOAT": _float_curve,
         "CURVE_VEC": _vector_curves, "SEPXYZ": _separate_xyz, "COMBXYZ": _combine_xyz, "VALUE": _value,
         "RGB": _rgb_node, "BLACKBODY": _blackbody, "ATTRIBUTE": _attribute, "VERTEX_COLOR": _color_attribute}


def compile_input(socket, want: str, notes, image_ref, linked_source) -> GraphRef | None:
    """The graph a BSDF's input socket reads (want: 'RGBA' or 'VALUE'), or None (noted) when some node on
    the way cannot be expressed; image_ref and linked_source are the material reader's."""
    compiler = _Compiler(notes, image_ref, linked_source)
    try:
        root = compiler.socket(socket, want)
    except Unsupported as e:
        notes.append(f"input '{socket.name}' of '{socket.node.name}': {e}; its unconnected value is used")
        return None
    # The graph's value is its last node's: the root is emitted after everything it reads (no cycles).
    assert root == len(compiler.graph.nodes) - 1
    return compiler.graph


def compile_product(color_socket, strength_socket, notes, image_ref, linked_source) -> GraphRef | None:
    """The graph of a colour socket times a float socket (an emission's Color x Strength, either or both
    fed by nodes), or None (noted) as compile_input."""
    compiler = _Compiler(notes, image_ref, linked_source)
    try:
        colour = compiler.socket(color_socket, "RGBA")
        strength = compiler.socket(strength_socket, "VALUE")
        one = compiler.const(1.0)
        # A Multiply blend at factor 1 is the product a x b.
        compiler.emit({"op": "mix", "mode": "multiply", "inputs": [one, colour, strength]})
    except Unsupported as e:
        notes.append(f"inputs '{color_socket.name}' and '{strength_socket.name}' of '{color_socket.node.name}': "
                     f"{e}; their unconnected values are used")
        return None
    return compiler.graph
