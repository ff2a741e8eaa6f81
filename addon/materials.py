"""Blender materials and worlds as the core's materials: what a node tree means for the core's closures
(bsdf.h), and a warning for whatever it has to approximate.

Shader closures combine linearly (Add adds, Mix blends by its factor), so a tree of BSDF, Emission, Add
and Mix nodes reduces exactly to a weighted list of closures plus one emitted radiance. Diffuse, Glossy,
Glass and Principled BSDFs (Blender 4's layered model, or 3.x's v1 model in a 3.x Blender) become core
closures, with Image Textures on their colour and roughness and Normal Map / Bump nodes on their
Normal; anything else becomes a grey diffuse (what
Cycles shows for a material it cannot compile) with one warning naming the node.
"""
from __future__ import annotations


from dataclasses import dataclass, field, replace

from .shader_graphs import GraphRef, compile_input, compile_product

DEFAULT_ALBEDO = (0.8, 0.8, 0.8)  # Cycles' grey for objects without a material
MIN_IOR = 1e-5                    # Cycles clamps every IOR socket to at least this


@dataclass
class TextureRef:
    """An Image Texture node feeding a colour or a value: the image and how it is sampled."""
    image: object                 # bpy.types.Image
    interpolation: str            # "linear" | "closest" | "cubic"
    extension: str                # "repeat" | "extend" | "clip" | "mirror"
    channel: str = "color"        # "alpha": the node's Alpha output (the image's alpha, one channel)

    @property
    def key(self):
        return (self.image.name, self.interpolation, self.extension, self.channel)

    @property
    def label(self) -> str:  # for the artist's notes
        return f"image '{self.image.name}'"


# The Normal Map node's spaces by the core's names (add_material's normal_space).
NORMAL_MAP_SPACES = {"TANGENT": "tangent", "OBJECT": "object", "WORLD": "world", "BLENDER_OBJECT": "blender_object",
                     "BLENDER_WORLD": "blender_world"}


@dataclass
class NormalMapRef:
    """A Normal Map node, with its image (read through the render UV map) or the nodes feeding its Color."""
    texture: TextureRef | GraphRef
    strength: float
    space: str = "tangent"  # a value of NORMAL_MAP_SPACES

    @property
    def key(self):
        return (self.texture.key, self.strength, self.space)


@dataclass
class BumpRef:
    """A Bump node, with the image whose luminance is its height (read through the render UV map) or the
    nodes feeding its Height."""
    texture: TextureRef | GraphRef
    strength: float
    distance: float  # negative: the node's Invert

    @property
    def key(self):
        return (self.texture.key, self.strength, self.distance)


@dataclass
class NormalInput:
    """A BSDF's Normal input in the core's terms: a Normal Map, a Bump, or a Bump over a Normal Map."""
    normal_map: NormalMapRef | None = None
    bump: BumpRef | None = None
    bend_every_lobe: bool = False  # Cycles 3.x bends a tilted normal for every BSDF, 4+ for glossy ones

    @property
    def key(self):
        return (self.normal_map and self.normal_map.key, self.bump and self.bump.key)

    @property
    def images(self) -> str:
        return " and ".join(f"'{r.texture.image.name}'" if isinstance(r.texture, TextureRef) else r.texture.label
                            for r in (self.normal_map, self.bump) if r is not None)


@dataclass
class Closure:
    """One BSDF node with its Mix/Add weight, in the core's terms (add_material's closure dicts)."""
    type: str  # "diffuse" | "glossy" | "glass" | "principled" | "principled_v1" | "sheen" | "velvet" | "translucent"
    #            | "transparent"
    weight: tuple = (1.0, 1.0, 1.0)
    color: tuple = DEFAULT_ALBEDO
    # An Image Texture at the UV map (TextureRef), or the texture and colour nodes feeding the input
    # (GraphRef, shader_graphs.py); either replaces the colour (the roughness).
    color_texture: TextureRef | GraphRef | None = None
    roughness: float = 0.5
    roughness_texture: TextureRef | GraphRef | None = None
    params: dict = field(default_factory=dict)   # ior, metallic, specular_level, specular_tint, ...
    normal: NormalInput | None = None  # its Normal input (the material keeps one: MaterialDescription)
    # Anisotropic (params has an anisotropy_ratio): where its Tangent input points, add_material's tangent
    # (the material keeps one: MaterialDescription); None: isotropic.
    tangent: str | None = None
    # Under a Mix Shader whose Fac is an image (or a Principled BSDF's textured Alpha): the weight times
    # a(u, v) ("alpha") or 1 - a ("inverse_alpha"), a the image's luminance or alpha (the material keeps one).
    coverage: str = "none"
    alpha_texture: TextureRef | None = None
    # Indices into ExportedScene.textures, set by the export once the images are read.
    color_texture_index: int | None = None
    roughness_texture_index: int | None = None

    def lobes(self) -> int:
        from .core_loader import core  # the core's own count: one source for the lobe budget
        return core().closure_lobes(self.core_dict(_AnyTexture()))

    def core_dict(self, core_texture_ids, graph_id=None) -> dict:
        """The dict add_material takes; core_texture_ids maps exported texture indices to the core's ids, and
        graph_id(GraphRef) gives a graph's core index (None: graphs left out, where only the shape counts)."""
        d = {"type": self.type, "weight": _clean(self.weight), "color": _clean(self.color),
             "roughness": _finite(self.roughness), **{k: (_clean(v) if isinstance(v, tuple) else
                                                         v if isinstance(v, bool) else _finite(v))
                                                      for k, v in self.params.items()}}
        if "ior" in d:
            d["ior"] = max(d["ior"], MIN_IOR)  # Cycles: max(ior, 1e-5), so 0 and NaN (here 0) become 1e-5
        for key, source, index in (("color", self.color_texture, self.color_texture_index),
                                   ("roughness", self.roughness_texture, self.roughness_texture_index)):
            if isinstance(source, GraphRef):
                if graph_id is not None:
                    d[f"{key}_graph"] = graph_id(source)
            elif index is not None:
                d[f"{key}_texture"] = core_texture_ids[index]
        if self.coverage != "none":
            d["coverage"] = self.coverage
        return d


class _AnyTexture:
    """core_dict's texture ids where only the closure's shape matters (its lobe count)."""
    def __getitem__(self, index):
        return 0


@dataclass
class MaterialDescription:
    name: str
    closures: list = field(default_factory=lambda: [Closure("diffuse")])
    emission: tuple = (0.0, 0.0, 0.0)   # emitted radiance (colour x strength)
    notes: list = field(default_factory=list)  # what was approximated, for the artist
    # The core shades a material with one normal: the Normal input its BSDFs share (the indices set by the
    # export once the images are read; None: that part is left out).
    normal: NormalInput | None = None
    normal_map_index: int | None = None
    bump_index: int | None = None
    # The image whose alpha (or luminance) the closures' coverage reads (alpha_index: the exported texture).
    alpha_texture: TextureRef | GraphRef | None = None  # or the nodes feeding that alpha
    alpha_index: int | None = None
    # An image whose colour multiplies `emission` (an Image Texture on an Emission colour).
    emission_texture: TextureRef | GraphRef | None = None  # or the nodes feeding that colour
    emission_index: int | None = None
    tangent: str | None = None  # its anisotropic closures' tangent (add_material's); None: none is anisotropic

    @property
    def textured(self) -> bool:
        """Whether any closure reads a texture (the mesh then needs its UVs)."""
        indices = [self.normal_map_index, self.bump_index, self.alpha_index, self.emission_index]
        indices += [i for c in self.closures for i in (c.color_texture_index, c.roughness_texture_index)]
        return (any(i is not None for i in indices) or any(g.uses_uv for g in self.graphs)
                or self.tangent == "uv_map")  # the UV map's tangents come with its UVs

    @property
    def graphs(self) -> list:
        """The node graphs its inputs read (GraphRef)."""
        sources = [self.alpha_texture, self.emission_texture]
        sources += [s for c in self.closures for s in (c.color_texture, c.roughness_texture)]
        if self.normal is not None:
            sources += [r.texture for r in (self.normal.normal_map, self.normal.bump) if r is not None]
        return [g for g in sources if isinstance(g, GraphRef)]

    @property
    def attributes(self) -> frozenset:
        """The mesh attributes its graphs read (the mesh then exports them; "": its render colour)."""
        return frozenset(name for g in self.graphs for name in g.attributes)

    @property
    def needs_tangents(self) -> bool:
        """Whether the material has a tangent-space normal map or anisotropy along the UV map (the mesh then
        needs its UV tangents)."""
        return self.tangent == "uv_map" or (self._normal_map_source is not None and
                                           self.normal.normal_map.space == "tangent")

    @property
    def _normal_map_source(self):
        """The normal map's exported texture index or its graph, None without one."""
        m = self.normal and self.normal.normal_map
        return None if m is None else m.texture if isinstance(m.texture, GraphRef) else self.normal_map_index

    @property
    def _bump_source(self):
        b = self.normal and self.normal.bump
        return None if b is None else b.texture if isinstance(b.texture, GraphRef) else self.bump_index

    def texture_arguments(self, core_texture_ids, graph_id) -> dict:
        """add_material's material-wide texture arguments (normal map, bump, alpha, emission);
        core_texture_ids maps exported texture indices to the core's, graph_id(GraphRef) gives a graph's."""
        args = {}

        def source(key, ref):  # a texture or a graph
            return {f"{key}_graph": graph_id(ref)} if isinstance(ref, GraphRef) else {key: core_texture_ids[ref]}
        if self._normal_map_source is not None:
            m = self.normal.normal_map
            args.update(source("normal_map", self._normal_map_source), normal_space=m.space,
                        normal_strength=m.strength)
        if self._bump_source is not None:
            b = self.normal.bump
            args.update(source("bump", self._bump_source), bump_strength=b.strength, bump_distance=b.distance)
        if args:
            args["normal_bend_every_lobe"] = self.normal.bend_every_lobe
        for key, source, index in (("alpha", self.alpha_texture, self.alpha_index),
                                   ("emission", self.emission_texture, self.emission_index)):
            if isinstance(source, GraphRef):
                args[f"{key}_graph"] = graph_id(source)
            elif index is not None:
                args[f"{key}_texture"] = core_texture_ids[index]
        if self.tangent is not None:
            args["tangent"] = self.tangent
        return args

    @property
    def kind(self) -> str:
        reflects = any(max(c.weight) > 0.0 for c in self.closures)
        return "surface" if reflects or max(self.emission) <= 0.0 else "emission"


def _rgb(values) -> tuple:
    return tuple(float(v) for v in tuple(values)[:3])


def _scale(rgb, s):
    return tuple(c * s for c in rgb)


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _finite(x) -> float:
    x = float(x)
    return x if x == x and abs(x) != float("inf") else 0.0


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


def _source(socket):
    """(node, output socket) feeding a socket, through reroutes; None if unlinked, muted or invalid."""
    seen = 0
    while socket is not None and socket.is_linked and seen < 256:
        link = socket.links[0]
        if not getattr(link, "is_valid", True) or getattr(link, "is_muted", False):
            return None
        if link.from_node.type == "REROUTE":
            socket = link.from_node.inputs[0]
            seen += 1
            continue
        return link.from_node, link.from_socket
    return None


def _linked_node(socket):
    """The node feeding a socket, through reroutes; None if unlinked, muted or invalid."""
    feed = _source(socket)
    return None if feed is None else feed[0]


def _input(node, *names):
    for name in names:
        socket = node.inputs.get(name)
        if socket is not None:
            return socket
    return None


def _value(node, notes, *names, default=None, textured_ok=False):
    """An input's unconnected value; a connected input is noted (its unconnected value is what renders)
    unless textured_ok: the caller read the link itself (an image or a node graph, which notes its own
    failures)."""
    socket = _input(node, *names)
    if socket is None:
        return default
    if socket.is_linked:
        source = _linked_node(socket)
        if source is not None and not textured_ok:
            notes.append(f"'{node.name}' input '{socket.name}' is driven by '{source.name}' ({source.bl_idname}): "
                         "its unconnected value is used")
    return socket.default_value


# Cycles renders Smart as Cubic on the CPU; Mirror is Blender 3.5+'s.
INTERPOLATIONS = {"Linear": "linear", "Closest": "closest", "Cubic": "cubic", "Smart": "cubic"}
EXTENSIONS = {"REPEAT": "repeat", "EXTEND": "extend", "CLIP": "clip", "MIRROR": "mirror"}


def _image_ref(source, notes, channel="color"):
    """The TextureRef of an Image Texture node (noting what it renders differently), None without an image."""
    if source.image is None:
        notes.append(f"Image Texture '{source.name}' has no image: its unconnected value is used")
        return None
    interpolation = INTERPOLATIONS.get(source.interpolation)
    if interpolation is None:
        notes.append(f"Image Texture '{source.name}': {source.interpolation} interpolation is rendered as Linear")
        interpolation = "linear"
    extension = EXTENSIONS.get(source.extension)
    if extension is None:
        notes.append(f"Image Texture '{source.name}': {source.extension} extension is rendered as Repeat")
        extension = "repeat"
    return TextureRef(source.image, interpolation, extension, channel)


def _plain_image(source) -> bool:
    """An Image Texture read flat at the UV map (its Vector unlinked, or a UV Map / Texture Coordinate UV);
    Box, Sphere and Tube projections go through a graph (shader_graphs.py)."""
    if getattr(source, "projection", "FLAT") != "FLAT":
        return False
    vector = source.inputs.get("Vector")
    if vector is None or not vector.is_linked:
        return True
    feed = _source(vector)
    # (A UV Map node naming a map reads it as a mesh attribute, through a graph.)
    return feed is not None and ((feed[0].type == "UVMAP" and not getattr(feed[0], "from_instancer", False)
                                  and not feed[0].uv_map)
                                 or (feed[0].type == "TEX_COORD" and feed[1].identifier == "UV"))


def _texture(node, notes, *names, alpha_ok=False, graphs=False):
    """A TextureRef when the input is driven by an Image Texture node read at the UV map, else None;
    alpha_ok: the input takes the node's Alpha output as the image's alpha (else it is read as its Color).
    graphs: anything else linked becomes a GraphRef of its nodes (shader_graphs.py) where it can be."""
    socket = _input(node, *names)
    if socket is None or not socket.is_linked:
        return None
    feed = _source(socket)
    if feed is None:
        return None
    source, output = feed
    plain = source.type == "TEX_IMAGE" and _plain_image(source)
    if source.type == "TEX_IMAGE" and (plain or not graphs):
        if not plain:
            projection = getattr(source, "projection", "FLAT")
            what = f"its {projection} projection" if projection != "FLAT" else "its coordinates"
            notes.append(f"Image Texture '{source.name}': {what} is not supported here: it is read flat at the UV map")
        alpha = output.identifier == "Alpha"
        if alpha and not alpha_ok:
            notes.append(f"Image Texture '{source.name}': its Alpha output is read as its Color")
        return _image_ref(source, notes, "alpha" if alpha and alpha_ok else "color")
    if not graphs:
        return None
    want = "VALUE" if socket.type == "VALUE" else "RGBA"
    return compile_input(socket, want, notes, lambda n, channel: _image_ref(n, notes, channel), _source)


def _color_input(node, notes, *names):
    """(colour, texture or graph): either replaces the colour (factor 1)."""
    texture = _texture(node, notes, *names, graphs=True)
    if texture is not None:
        return (1.0, 1.0, 1.0), texture
    return _rgb(_value(node, notes, *names, default=DEFAULT_ALBEDO, textured_ok=True)), None


def _roughness_input(node, notes, name="Roughness"):
    texture = _texture(node, notes, name, graphs=True)
    return float(_value(node, notes, name, default=0.5, textured_ok=True)), texture


def _blender_3x() -> bool:
    import bpy
    return bpy.app.version[0] < 4


def _distribution(node, notes, allowed=("GGX", "MULTI_GGX", "SHARP", "BECKMANN")):
    """(microfacet params, forced roughness or None) for a node's distribution. Blender 4+ compensates
    Multiscatter GGX's lost energy with tables (as the core does); 3.x traces a random walk instead, which
    the same compensation approximates. 3.x's shadowing is the separable G1 G1 (GGX and Beckmann)."""
    d = getattr(node, "distribution", "GGX")
    if d not in allowed:
        notes.append(f"'{node.name}': the {d} distribution is rendered as GGX")
    params = {"energy_compensation": d == "MULTI_GGX"}
    if d == "BECKMANN":
        params["beckmann"] = True
    if _blender_3x():
        params["separable_shadowing"] = True
    return params, (0.0 if d == "SHARP" else None)


def _normal_input(node, notes) -> NormalInput | None:
    """What drives a BSDF's Normal input, if it is something the core renders (else noted)."""
    socket = _input(node, "Normal")
    source = _linked_node(socket) if socket is not None else None
    if source is None:
        return None
    if source.type == "NORMAL_MAP":
        normal_map, bump = _normal_map(source, node, notes), None
    elif source.type == "BUMP":
        under = _linked_node(_input(source, "Normal"))
        if under is not None and under.type != "NORMAL_MAP":
            notes.append(f"Bump '{source.name}': its Normal input ('{under.name}', {under.bl_idname}) is not "
                         "supported yet: the surface normal is bumped")
        normal_map = _normal_map(under, source, notes) if under is not None and under.type == "NORMAL_MAP" else None
        bump = _bump(source, notes)
    else:
        notes.append(f"'{node.name}': its Normal input ('{source.name}', {source.bl_idname}) is not supported yet: "
                     "the surface normal is used")
        return None
    if normal_map is None and bump is None:
        return None
    return NormalInput(normal_map, bump, _blender_3x())


def _normal_map(source, user, notes) -> NormalMapRef | None:
    """A Normal Map node feeding `user`'s Normal, if the core renders it (else noted)."""
    unsupported = f"'{user.name}': its Normal input ('{source.name}', {source.bl_idname})"
    space = NORMAL_MAP_SPACES.get(source.space)
    if space is None:
        notes.append(f"{unsupported}: the space '{source.space}' is not supported: the surface normal is used")
        return None
    texture = _texture(source, notes, "Color", graphs=True)
    if texture is None:  # the graph compiler noted why: the Color's unconnected value, flat by default
        return None  # an unlinked Color is Blender's flat (0.5, 0.5, 1): the surface normal
    if source.uv_map:
        notes.append(f"Normal Map '{source.name}': the UV map '{source.uv_map}' is rendered with the render UV map")
    strength = float(_value(source, notes, "Strength", default=1.0))
    return NormalMapRef(texture, strength, space) if strength != 0.0 else None


def _bump(source, notes) -> BumpRef | None:
    """A Bump node's own bump, if the core renders it (else noted): an Image Texture on its Height, or
    the texture and colour nodes feeding it."""
    texture = _texture(source, notes, "Height", graphs=True)
    if texture is None:  # unlinked, or nodes the graph compiler could not express (noted there)
        return None  # a constant height: no gradient, no bump
    strength = float(_value(source, notes, "Strength", default=1.0))
    distance = float(_value(source, notes, "Distance", default=1.0)) * (-1.0 if source.invert else 1.0)
    filter_width = _input(source, "Filter Width")
    if filter_width is not None and filter_width.is_linked:
        _value(source, notes, "Filter Width")  # noted: the core takes the height's exact gradient
    return BumpRef(texture, strength, distance) if strength != 0.0 and distance != 0.0 else None


def _nonzero(node, notes, what, *names):
    value = _value(node, notes, *names, default=0.0)
    if value is not None and float(value) > 0.0:
        notes.append(f"'{node.name}': {what} is not supported yet and is left out")


def _principled(node, notes):
    """Blender 4's Principled BSDF (sockets 'Specular IOR Level', 'Transmission Weight'), or 3.x's v1."""
    normal = _normal_input(node, notes)
    color, color_texture = _color_input(node, notes, "Base Color")
    roughness, roughness_texture = _roughness_input(node, notes)
    microfacet, _ = _distribution(node, notes, allowed=("GGX", "MULTI_GGX"))
    metallic = float(_value(node, notes, "Metallic", default=0.0))
    ior = float(_value(node, notes, "IOR", default=1.5))
    v2 = _input(node, "Specular IOR Level") is not None
    if v2:
        transmission = float(_value(node, notes, "Transmission Weight", default=0.0))
        tint = _rgb(_value(node, notes, "Specular Tint", default=(1.0, 1.0, 1.0, 1.0)))
        params = {"metallic": metallic, "ior": ior, "transmission": transmission, "specular_tint": tint,
                  "specular_level": float(_value(node, notes, "Specular IOR Level", default=0.5)), **microfacet}
        kind = "principled"
        _nonzero(node, notes, "subsurface", "Subsurface Weight")
        params.update(_microfiber_sheen(node, notes))
        emission_name = "Emission Color"
        emission = _rgb(_value(node, notes, emission_name, default=(1.0, 1.0, 1.0, 1.0), textured_ok=True))
        strength = float(_value(node, notes, "Emission Strength", default=0.0, textured_ok=True))
        params.update(_coat(node, notes, emission_strength=strength))
        params.update(_oren_nayar(node, notes, "Diffuse Roughness"))  # Blender 4.3+
    else:
        transmission = float(_value(node, notes, "Transmission", default=0.0))
        tint = float(_value(node, notes, "Specular Tint", default=0.0))
        params = {"metallic": metallic, "ior": ior, "transmission": transmission, "specular_tint": (tint,) * 3,
                  "specular_level": float(_value(node, notes, "Specular", default=0.5)), **microfacet}
        kind = "principled_v1"
        for what, names in (("clearcoat", ("Clearcoat",)), ("subsurface", ("Subsurface",))):
            _nonzero(node, notes, what, *names)
        sheen = _finite(_value(node, notes, "Sheen", default=0.0))
        if sheen > 0.0:  # Disney's sheen, as Cycles 3.x adds it over the diffuse part
            params.update(sheen=sheen, sheen_tint=_finite(_value(node, notes, "Sheen Tint", default=0.5)))
        transmission_roughness = float(_value(node, notes, "Transmission Roughness", default=0.0))
        if transmission > 0.0 and transmission_roughness > 0.0:
            notes.append(f"'{node.name}': Transmission Roughness is not supported: the Roughness is used")
        emission_name = "Emission"
        emission = _rgb(_value(node, notes, emission_name, default=(0.0, 0.0, 0.0, 1.0), textured_ok=True))
        strength = float(_value(node, notes, "Emission Strength", default=1.0, textured_ok=True))
    anisotropy, tangent = _principled_anisotropy(node, notes)
    params.update(anisotropy)
    closure = Closure(kind, color=color, color_texture=color_texture, roughness=roughness,
                      roughness_texture=roughness_texture, params=params, normal=normal, tangent=tangent)
    glow = _textured_emission(node, notes, emission_name, "Emission Strength", strength)
    if glow is not None:
        closures, _ = _with_alpha(node, notes, [closure, glow], (0.0, 0.0, 0.0))
        return closures, (0.0, 0.0, 0.0)
    return _with_alpha(node, notes, [closure], _scale(emission, strength))


def _textured_emission(node, notes, name, strength_name, strength):
    """An Image Texture or nodes on an emission colour input (its colour the strength), or nodes on its
    strength (then the colour x strength graph, its colour 1), as an "emission" closure, which
    describe_material takes out of the closures as the material's textured emission; None without."""
    strength_socket = _input(node, strength_name)
    if strength_socket is not None and _source(strength_socket) is not None:
        graph = compile_product(_input(node, name), strength_socket, notes,
                                lambda n, channel: _image_ref(n, notes, channel), _source)
        if graph is not None:
            return Closure("emission", color=(1.0, 1.0, 1.0), color_texture=graph)
    texture = _texture(node, notes, name, graphs=True)
    if texture is None or strength == 0.0:
        return None
    return Closure("emission", color=(strength,) * 3, color_texture=texture)


def _glossy_anisotropy(node, notes):
    """(closure params, tangent) of a Glossy BSDF's Anisotropy (4+; 3.x's Anisotropic BSDF), as Cycles
    has it: anisotropy a in [-0.99, 0.99] stretches alpha_x = alpha (1 - a), alpha_y = alpha / (1 - a), a
    negative one alpha_x = alpha / (1 + a), alpha_y = alpha (1 + a); ({}, None) when isotropic."""
    a = max(-0.99, min(0.99, _finite(_value(node, notes, "Anisotropy", default=0.0))))
    if abs(a) <= 1e-4:  # Cycles 4+ renders these isotropic; for 3.x the ratio would be 1 anyway
        return {}, None
    return _anisotropic(node, notes, 1.0 - a if a >= 0.0 else 1.0 / (1.0 + a), "Rotation")


def _principled_anisotropy(node, notes):
    """(closure params, tangent) of a Principled BSDF's Anisotropic (both models): aspect = sqrt(1 - 0.9
    a), alpha_x = alpha / aspect, alpha_y = alpha x aspect; ({}, None) when isotropic."""
    a = max(0.0, min(1.0, _finite(_value(node, notes, "Anisotropic", default=0.0))))
    if a <= 0.0:
        return {}, None
    return _anisotropic(node, notes, 1.0 / (1.0 - 0.9 * a) ** 0.5, "Anisotropic Rotation")


def _anisotropic(node, notes, ratio, rotation_name):
    rotation = _finite(_value(node, notes, rotation_name, default=0.0))
    return {"anisotropy_ratio": ratio, "anisotropic_rotation": rotation}, _tangent(node, notes)


# A Tangent node's radial axes by add_material's tangent names.
RADIAL_TANGENTS = {"X": "radial_x", "Y": "radial_y", "Z": "radial_z"}


def _tangent(node, notes) -> str:
    """add_material's tangent for a BSDF's Tangent input: unconnected, Blender's default (Radial Z, the
    Geometry node's Tangent); a Tangent node's radial axis or UV map."""
    socket = _input(node, "Tangent")
    feed = None if socket is None else _source(socket)
    if feed is None:
        return "radial_z"
    source = feed[0]
    if source.type == "TANGENT":
        if source.direction_type == "UV_MAP":
            if source.uv_map:
                notes.append(f"Tangent '{source.name}': the UV map '{source.uv_map}' is rendered with the render UV "
                             "map")
            return "uv_map"
        return RADIAL_TANGENTS.get(source.axis, "radial_z")
    if source.type == "NEW_GEOMETRY" and feed[1].identifier == "Tangent":
        return "radial_z"
    notes.append(f"'{node.name}': its Tangent input ('{source.name}', {source.bl_idname}) is not supported: the "
                 "default radial tangent is used")
    return "radial_z"


def _oren_nayar(node, notes, name) -> dict:
    """A diffuse roughness input as the core's Oren-Nayar parameters ({} at 0: Lambertian). Blender 4.3
    gave Cycles' Oren-Nayar its multiple-scattering term; earlier ones render single scattering only."""
    roughness = _value(node, notes, name, default=0.0)
    if roughness is None or _finite(roughness) <= 0.0:
        return {}
    import bpy
    return {"diffuse_roughness": min(1.0, _finite(roughness)), "oren_nayar_multiscatter": bpy.app.version >= (4, 3)}


def _coat(node, notes, emission_strength) -> dict:
    """A Blender 4+ Principled BSDF's coat as the core's closure parameters ({} without one)."""
    coat = max(0.0, _finite(_value(node, notes, "Coat Weight", default=0.0)))
    if coat <= 0.0:
        return {}
    normal = _input(node, "Coat Normal")
    if normal is not None and normal.is_linked:
        notes.append(f"'{node.name}': its Coat Normal is not supported yet: the coat takes the BSDF's normal")
    if emission_strength > 0.0:
        notes.append(f"'{node.name}': its emission is rendered without the coat's attenuation")
    return {"coat": coat, "coat_roughness": float(_value(node, notes, "Coat Roughness", default=0.03)),
            "coat_ior": float(_value(node, notes, "Coat IOR", default=1.5)),
            "coat_tint": _rgb(_value(node, notes, "Coat Tint", default=(1.0, 1.0, 1.0, 1.0)))}


def _microfiber_sheen(node, notes) -> dict:
    """A Blender 4+ Principled BSDF's sheen layer as the core's closure parameters ({} without one)."""
    weight = max(0.0, _finite(_value(node, notes, "Sheen Weight", default=0.0)))
    if weight <= 0.0:
        return {}
    roughness = min(1.0, max(0.0, _finite(_value(node, notes, "Sheen Roughness", default=0.5))))
    tint = tuple(max(0.0, x) for x in _rgb(_value(node, notes, "Sheen Tint", default=(1.0, 1.0, 1.0, 1.0))))
    return {"sheen": weight, "sheen_roughness": roughness, "sheen_color": tint}


def _with_alpha(node, notes, closures, emission):
    """A Principled BSDF's Alpha, as Cycles has it: the BSDF (and its emission) mixed with a white
    Transparent BSDF by alpha, constant or an image's (its Alpha output, or its Color's luminance)."""
    texture = _texture(node, notes, "Alpha", alpha_ok=True, graphs=True)
    if texture is not None:
        if max(emission) > 0.0 or any(c.type == "emission" for c in closures):
            notes.append(f"'{node.name}': its emission is rendered as if its Alpha were 1")
        hole = Closure("transparent", color=(1.0, 1.0, 1.0), coverage="inverse_alpha", alpha_texture=texture)
        return [c if c.type == "emission" else replace(c, coverage="alpha", alpha_texture=texture)
                for c in closures] + [hole], emission
    alpha = _value(node, notes, "Alpha", default=1.0, textured_ok=True)
    alpha = 1.0 if alpha is None else min(1.0, max(0.0, _finite(alpha)))
    if alpha >= 1.0:
        return closures, emission
    return ([replace(c, weight=_scale(c.weight, alpha)) for c in closures] +
            [Closure("transparent", color=(1.0, 1.0, 1.0), weight=(1.0 - alpha,) * 3)], _scale(emission, alpha))


def _bsdf(node, notes):
    """([Closure], emission) of one BSDF / emission node; None if the node type is not one we render."""
    t = node.type
    black = (0.0, 0.0, 0.0)
    if t == "BSDF_DIFFUSE":
        normal = _normal_input(node, notes)
        color, texture = _color_input(node, notes, "Color")
        return [Closure("diffuse", color=color, color_texture=texture, normal=normal,
                        params=_oren_nayar(node, notes, "Roughness"))], black
    if t == "BSDF_TRANSLUCENT":  # Lambertian transmission
        normal = _normal_input(node, notes)
        color, texture = _color_input(node, notes, "Color")
        return [Closure("translucent", color=color, color_texture=texture, normal=normal)], black
    if t == "BSDF_GLOSSY" or t == "BSDF_ANISOTROPIC":
        normal = _normal_input(node, notes)
        color, texture = _color_input(node, notes, "Color")
        roughness, roughness_texture = _roughness_input(node, notes)
        microfacet, forced = _distribution(node, notes)
        if forced is not None:
            roughness, roughness_texture = forced, None
        anisotropy, tangent = _glossy_anisotropy(node, notes)
        return [Closure("glossy", color=color, color_texture=texture, roughness=roughness,
                        roughness_texture=roughness_texture, params={**microfacet, **anisotropy}, normal=normal,
                        tangent=tangent)], black
    if t == "BSDF_GLASS":
        normal = _normal_input(node, notes)
        color, texture = _color_input(node, notes, "Color")
        roughness, roughness_texture = _roughness_input(node, notes)
        microfacet, forced = _distribution(node, notes)
        if forced is not None:
            roughness, roughness_texture = forced, None
        ior = float(_value(node, notes, "IOR", default=1.5))
        return [Closure("glass", color=color, color_texture=texture, roughness=roughness,
                        roughness_texture=roughness_texture, params={"ior": ior, **microfacet},
                        normal=normal)], black
    if t == "BSDF_PRINCIPLED":
        return _principled(node, notes)
    if t in ("BSDF_SHEEN", "BSDF_VELVET"):  # 4+'s Sheen BSDF; 3.x's Velvet BSDF (Ashikhmin's, its Sigma)
        normal = _normal_input(node, notes)
        color, texture = _color_input(node, notes, "Color")
        velvet = t == "BSDF_VELVET" or getattr(node, "distribution", "MICROFIBER") == "ASHIKHMIN"
        roughness, roughness_texture = _roughness_input(node, notes, "Sigma" if t == "BSDF_VELVET" else "Roughness")
        return [Closure("velvet" if velvet else "sheen", color=color, color_texture=texture, roughness=roughness,
                        roughness_texture=roughness_texture, normal=normal)], black
    if t == "BSDF_TRANSPARENT":
        return [Closure("transparent", color=_rgb(_value(node, notes, "Color", default=(1.0, 1.0, 1.0, 1.0))))], black
    if t == "EMISSION":
        strength = float(_value(node, notes, "Strength", default=1.0, textured_ok=True))
        glow = _textured_emission(node, notes, "Color", "Strength", strength)
        if glow is not None:
            return [glow], black
        return [], _scale(_rgb(_value(node, notes, "Color", textured_ok=True)), strength)
    return None


def _closures(node, notes, depth=0):
    """([Closure], emission) of the shader closure a node outputs."""
    black = (0.0, 0.0, 0.0)
    if node is None or getattr(node, "mute", False):
        return [], black
    if depth > 64:
        notes.append("shader tree deeper than 64 nodes: the rest is ignored")
        return [], black
    if node.type == "ADD_SHADER":
        a = _closures(_linked_node(node.inputs[0]), notes, depth + 1)
        b = _closures(_linked_node(node.inputs[1]), notes, depth + 1)
        return a[0] + b[0], _add(a[1], b[1])
    if node.type == "MIX_SHADER":
        a = _closures(_linked_node(node.inputs[1]), notes, depth + 1)
        b = _closures(_linked_node(node.inputs[2]), notes, depth + 1)
        textured = _textured_mix(node, notes, a, b)
        if textured is not None:
            return textured
        return _mixed(a, b, min(1.0, max(0.0, float(_value(node, notes, "Fac", default=0.5, textured_ok=True)))))
    result = _bsdf(node, notes)
    if result is not None:
        return result
    notes.append(f"'{node.name}' ({node.bl_idname}) is not supported yet: rendered as grey diffuse")
    return [Closure("diffuse")], black


def _textured_mix(node, notes, a, b):
    """A Mix Shader whose Fac is an image (its Alpha output, or its Color's luminance) a(u, v): the first
    shader's closures weighted by 1 - a, the second's by a (cut-outs mixing in a Transparent BSDF, masks);
    None when the Fac is not an image, or (noted) when one of the shaders is itself textured-mixed."""
    texture = _texture(node, notes, "Fac", alpha_ok=True, graphs=True)
    if texture is None:
        return None
    fac = min(1.0, max(0.0, _finite(_input(node, "Fac").default_value)))
    if any(c.coverage != "none" for c in a[0] + b[0]):
        notes.append(f"'{node.name}': an image Fac over another image Fac or Alpha is not supported yet: its "
                     "unconnected value is used")
        return _mixed(a, b, fac)
    if max(a[1]) > 0.0 or max(b[1]) > 0.0:
        notes.append(f"'{node.name}': emission under an image Fac is mixed by its unconnected value")
    closures = ([replace(c, coverage="inverse_alpha", alpha_texture=texture, params=dict(c.params)) for c in a[0]] +
                [replace(c, coverage="alpha", alpha_texture=texture, params=dict(c.params)) for c in b[0]])
    return closures, _add(_scale(a[1], 1.0 - fac), _scale(b[1], fac))


def _mixed(a, b, fac):
    """Two shaders' ([Closure], emission) mixed by a constant factor, as a Mix Shader does."""
    return _weighted(a[0], 1.0 - fac) + _weighted(b[0], fac), _add(_scale(a[1], 1.0 - fac), _scale(b[1], fac))


def _weighted(closures, factor):
    out = []
    for c in closures:
        if factor <= 0.0:
            continue
        out.append(replace(c, weight=_scale(c.weight, factor), params=dict(c.params)))
    return out


def _within_budget(closures, notes):
    """At most the core's lobe budget: the closures with the smallest weights go first (noted)."""
    from .core_loader import core
    budget = core().MAX_LOBES
    ranked = sorted(closures, key=lambda c: -max(c.weight))
    kept, lobes = [], 0
    for c in ranked:
        if lobes + c.lobes() > budget:
            notes.append(f"more BSDFs than the renderer combines ({budget} lobes): a {c.type} with weight "
                         f"{max(c.weight):.3g} is left out")
            continue
        kept.append(c)
        lobes += c.lobes()
    return [c for c in closures if any(c is k for k in kept)]


def _clean(rgb, upper=None):
    out = []
    for c in rgb:
        c = c if c == c and abs(c) != float("inf") else 0.0  # NaN / Inf from drivers or scripts
        c = max(0.0, c)
        out.append(min(upper, c) if upper is not None else c)
    return tuple(out)


# Closure types whose colour is a reflectance (at most 1).
REFLECTANCE_COLOURED = ("diffuse", "glossy", "glass", "sheen", "velvet", "translucent", "transparent")


def describe_material(material) -> MaterialDescription:
    """What the core renders for a Blender material (None: the default grey)."""
    if material is None:
        return MaterialDescription("(no material)")
    desc = MaterialDescription(material.name)
    tree = material.node_tree if getattr(material, "use_nodes", True) else None
    if tree is None:
        desc.closures = [Closure("diffuse", color=_clean(_rgb(material.diffuse_color), 1.0))]
        return desc
    output = _active_output(tree, "OUTPUT_MATERIAL")
    if output is None:
        desc.notes.append("no Material Output node: rendered black")
        desc.closures = []
        return desc
    closures, emission = _closures(_linked_node(output.inputs["Surface"]), desc.notes)
    closures, emission = _split_textured_emission(desc, closures, emission)
    for c in closures:
        if c.type in REFLECTANCE_COLOURED:
            if any(x > 1.0 for x in c.color):
                desc.notes.append(f"a {c.type} colour above 1 reflects more light than it receives: clamped to 1")
            c.color = _clean(c.color, 1.0)
    desc.closures = _within_budget([c for c in closures if max(c.weight) > 0.0], desc.notes)
    desc.emission = _clean(emission)
    desc.normal = _shared_normal(desc.closures, desc.notes)
    desc.tangent = _shared_tangent(desc.closures, desc.notes)
    desc.alpha_texture = _shared_alpha(desc.closures, desc.notes)
    return desc


def _split_textured_emission(desc, closures, emission):
    """(closures, emission) with the "emission" closures taken out: the heaviest becomes the material's
    textured emission (its weight x strength the emission colour); others and untextured emission beside
    it are noted and left out (the core's emission is one colour times one image)."""
    glows = [c for c in closures if c.type == "emission"]
    if not glows:
        return closures, emission
    glow = max(glows, key=lambda c: max(c.weight) * max(c.color))
    if len(glows) > 1 or max(emission) > 0.0:
        desc.notes.append(f"emission mixed from several sources: only the one with {glow.color_texture.label} is "
                          "rendered")
    desc.emission_texture = glow.color_texture
    return [c for c in closures if c.type != "emission"], _clean(tuple(w * c for w, c in zip(glow.weight, glow.color)))


def _shared_alpha(closures, notes) -> TextureRef | GraphRef | None:
    """The material's one alpha image: the first covered closure's; closures covered by another image
    are rendered with their full weight (noted)."""
    covered = [c for c in closures if c.coverage != "none"]
    if not covered:
        return None
    first = covered[0].alpha_texture
    for c in covered:
        if c.alpha_texture.key != first.key:
            notes.append(f"{first.label} and {c.alpha_texture.label} both mix its shaders: only the first does")
            c.coverage, c.alpha_texture = "none", None
    return first


def _shared_tangent(closures, notes) -> str | None:
    """The material's one tangent: its anisotropic BSDFs' when they agree, else the first one's (noted)."""
    tangents = [c.tangent for c in closures if c.tangent is not None]
    if len(set(tangents)) > 1:
        notes.append(f"its anisotropic BSDFs have different tangents: {tangents[0]} aligns them all")
    return tangents[0] if tangents else None


def _shared_normal(closures, notes) -> NormalInput | None:
    """The material's one Normal input: its BSDFs' when they all have the same one; when they differ (or
    some have none), the most heavily weighted BSDF's with one, for all of them, noted."""
    normals = {c.normal.key: c.normal for c in closures if c.normal is not None}
    if not normals:
        return None
    if len(normals) > 1 or any(c.normal is None for c in closures):
        first = max((c for c in closures if c.normal is not None), key=lambda c: max(c.weight))
        notes.append(f"its BSDFs have different normals: the normal from {first.normal.images} shades them all")
        return first.normal
    return next(iter(normals.values()))
