"""Blender lamp objects as the core's lamps, in Cycles' units.

Cycles changed its lamp conventions in Blender 4.0; both sets below were measured against Cycles renders
in Blender 3.4 and 5.0 (4.x is assumed to follow 5.0). With P = colour x Power (x 2^exposure in 4.x+):
- point/spot: intensity P / (4 pi) W/sr; a radius r makes it a disk of radiance I / (pi r^2) facing the
  shaded point (4.x+ without Soft Falloff: a sphere). Without Normalize (4.x+): intensity P r^2
  (P / pi at r = 0). Spot mask: smoothstep over the blend region; 3.x multiplies by cos(theta) and
  ignores the object's scale, 4.x+ stretches the cone with it.
- sun: Strength is the irradiance; with an angle the radiance is S / (pi sin^2 a) in 4.x+ (a: half
  the angle); 3.x spreads it over the disk of radius tan a at unit distance (lamp.h: tangent_disk), so a
  surface facing it receives 2 cos a / (1 + cos a) of S.
- area: one-sided (local -Z), radiance P / (pi A) in 4.x+ (P / pi without Normalize), P / (4 A) in 3.x;
  the object's scale scales the shape; Spread as Cycles (at least 1 degree in 3.x).
Cycles hides lamps from camera rays by default; so does the core (a lamp seen by the camera is noted).
The colour is also multiplied by the lamp's Temperature colour (Blender 4.5+: Blender's own
temperature_color, which Cycles reads) and by its nodes' Emission Color x Strength when they are the same
over the whole lamp (a Blackbody, an RGB, Math...; images, coordinates and Light Falloff are noted).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .materials import _active_output, _image_ref, _source
from .shader_graphs import compile_product


@dataclass
class ExportedLamp:
    name: str
    kind: str        # "point" | "spot" | "sun" | "area"
    params: dict     # keyword arguments of adrrs_core.Scene.add_lamp

    def emits(self) -> bool:
        for key in ("intensity", "radiance", "irradiance"):
            if any(v != 0.0 for v in self.params.get(key, (0.0, 0.0, 0.0))):  # negative lamps subtract
                return True
        return False


def _colour(light, new_conventions: bool, notes: list) -> np.ndarray:
    c = np.array(light.color[:3], dtype=np.float64) * float(light.energy)
    if new_conventions:
        c *= 2.0 ** float(getattr(light, "exposure", 0.0))
    if getattr(light, "use_temperature", False):
        c *= np.array(light.temperature_color[:3], dtype=np.float64)
    c *= _node_factor(light, notes)
    return np.where(np.isfinite(c), c, 0.0)  # a negative strength subtracts light, as in Cycles


# Graph ops whose value differs over a lamp (Cycles evaluates them at each point it samples on it), to name
# them in the warning when the core refuses the graph.
VARYING_OPS = ("image", "coordinates", "object_info", "attribute")


class _NoTextures:
    """core_nodes' texture ids for a lamp's graph: none exported (the core refuses an image node there)."""
    def __getitem__(self, index):
        return -1


def _node_factor(light, notes) -> np.ndarray:
    """What a lamp's nodes (its emission shader in Cycles) multiply its colour by: the Emission node's
    Color x Strength on the active Light Output; nothing connected there emits nothing, as in Cycles."""
    ones = np.ones(3)
    tree = light.node_tree if getattr(light, "use_nodes", False) else None
    if tree is None:
        return ones
    output = _active_output(tree, "OUTPUT_LIGHT")
    feed = None if output is None else _source(output.inputs["Surface"])
    if feed is None:
        notes.append("its nodes have no Light Output with a Surface: it emits nothing (as in Cycles)")
        return np.zeros(3)
    node = feed[0]
    if node.type != "EMISSION":
        notes.append(f"its nodes end in '{node.name}' ({node.bl_idname}), not an Emission: its plain colour is used")
        return ones
    color, strength = node.inputs["Color"], node.inputs["Strength"]
    unconnected = np.array(color.default_value[:3], dtype=np.float64) * float(strength.default_value)
    if not color.is_linked and not strength.is_linked:
        return unconnected
    graph = compile_product(color, strength, notes, lambda n, channel: _image_ref(n, notes, channel), _source)
    if graph is None:  # noted by the compiler: the unconnected values
        return unconnected
    from .core_loader import core
    try:  # the core decides which graphs are one value everywhere
        return np.array(core().constant_graph_value(graph.core_nodes(_NoTextures())), dtype=np.float64)
    except ValueError:
        varying = sorted({n["op"] for n in graph.nodes if n["op"] in VARYING_OPS})
        notes.append(f"its Emission '{node.name}' varies over the lamp ({', '.join(varying) or 'its nodes'}): not "
                     "supported yet, its unconnected Color and Strength are used")
        return unconnected


def _rgb(v) -> tuple:
    return tuple(float(x) for x in v)


def describe_lamp(obj, matrix: np.ndarray, blender_version: tuple, notes: list) -> ExportedLamp | None:
    """The core lamp for a Blender light object (None when it cannot light diffuse surfaces)."""
    light = obj.data
    new = tuple(blender_version) >= (4, 0, 0)
    if not getattr(obj, "visible_diffuse", True):
        return None  # Cycles: the lamp does not light diffuse surfaces, the only kind we have
    if getattr(getattr(light, "cycles", None), "is_portal", False):
        return None  # portals guide sampling, they emit nothing
    if getattr(obj, "visible_camera", False):
        notes.append("visible to the camera: the lamp itself is not drawn, its light is")
    strength = _colour(light, new, notes)
    normalize = bool(getattr(light, "normalize", True)) if new else True
    m3 = matrix[:3, :3]
    position = _rgb(matrix[:3, 3])

    if light.type in ("POINT", "SPOT"):
        r = max(0.0, float(light.shadow_soft_size))
        if not math.isfinite(r):
            notes.append("radius is not finite: 0 used")
            r = 0.0
        if normalize:
            intensity = strength / (4.0 * math.pi)
        else:
            intensity = strength * r * r if r > 0.0 else strength / math.pi
        params = {"position": position, "intensity": _rgb(intensity), "radius": r,
                  "sphere": bool(new and not getattr(light, "use_soft_falloff", True))}
        if light.type == "POINT":
            return ExportedLamp(obj.name, "point", params)
        if not (math.isfinite(float(light.spot_size)) and math.isfinite(float(light.spot_blend))):
            notes.append("spot size or blend is not a number: left out")
            return None
        if not abs(np.linalg.det(m3)) > 1e-30:
            notes.append("scaled to zero: left out (its cone has no width)")
            return None
        if new:
            frame = np.linalg.inv(m3)  # the cone stretches with the object's scale
        else:
            rotation = m3 / np.linalg.norm(m3, axis=0)
            frame = rotation.T
        cos_half = math.cos(0.5 * float(light.spot_size))
        params.update(spot_frame=np.ascontiguousarray(frame, dtype=np.float32), spot_cos_half=cos_half,
                      spot_smooth=(1.0 - cos_half) * float(light.spot_blend), spot_cosine=not new)
        return ExportedLamp(obj.name, "spot", params)

    if light.type == "SUN":
        if not np.linalg.norm(m3[:, 2]) > 0.0:
            notes.append("scaled to zero: left out (it has no direction)")
            return None
        towards_sun = m3[:, 2] / np.linalg.norm(m3[:, 2])
        half = 0.5 * float(getattr(light, "angle", 0.0))
        if not math.isfinite(half):
            notes.append("angle is not a number: 0 used")
            half = 0.0
        limit = 0.5 * math.pi - 1e-3
        if half > limit:
            notes.append("sun angle above 180 degrees: limited to 180")
            half = limit
        params = {"direction": _rgb(towards_sun), "half_angle": half}
        if half <= 0.0:
            params["irradiance"] = _rgb(strength)
        elif not new:
            params.update(irradiance=_rgb(strength), tangent_disk=True)
        elif not normalize:
            params["radiance"] = _rgb(strength)
        else:
            params["radiance"] = _rgb(strength / (math.pi * math.sin(half) ** 2))
        return ExportedLamp(obj.name, "sun", params)

    if light.type == "AREA":
        shape = light.shape
        size_x = float(light.size)
        size_y = float(light.size_y) if shape in ("RECTANGLE", "ELLIPSE") else size_x
        axis_u = m3[:, 0] * (0.5 * size_x)
        axis_v = m3[:, 1] * (0.5 * size_y)
        normal = np.cross(m3[:, 0], m3[:, 1])
        area = 4.0 * float(np.linalg.norm(np.cross(axis_u, axis_v)))
        ellipse = shape in ("DISK", "ELLIPSE")
        if ellipse:
            area *= math.pi / 4.0
        if not (area > 0.0) or not np.isfinite(area) or not np.linalg.norm(normal) > 0.0:
            notes.append("has no area (zero size or scale): left out")
            return None
        if new:
            radiance = strength / (math.pi * area) if normalize else strength / math.pi
        else:
            radiance = strength / (4.0 * area)
        spread = float(getattr(light, "spread", math.pi))
        if not new:
            spread = max(spread, math.radians(1.0))
        return ExportedLamp(obj.name, "area", {
            "position": position, "axis_u": _rgb(axis_u), "axis_v": _rgb(axis_v),
            "direction": _rgb(-normal / np.linalg.norm(normal)), "radiance": _rgb(radiance),
            "ellipse": ellipse, "spread": min(math.pi, spread)})

    notes.append(f"light type {light.type} is not supported: left out")
    return None
