"""Indirect-dominated scene: two rooms side by side, joined only by a narrow vertical gap in the wall
between them. The lamp hangs in the left room, which the camera does not see; the camera looks into the
right room, lit only by light that found its way through the gap (most of it after several bounces).

Classic roulette wastes effort here: it keeps paths by their throughput, not by where the light is, so
few paths from the right room ever reach the lamp's room. ADRRS is meant to shine on exactly this.
"""
from __future__ import annotations

import math

from .spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, look_at, quad, trs, unit_cube

WHITE, LIGHT = 0, 1
GAP = (0.70, 0.80)  # y-range of the gap in the dividing wall at x = 0 (full height)


def build(width: int = 256, height: int = 192) -> SceneSpec:
    materials = [MaterialSpec("white", albedo=(0.75, 0.75, 0.75)),
                 MaterialSpec("lamp", kind="emission", emission=(120.0, 108.0, 90.0))]
    y0, y1 = GAP
    meshes = [
        quad([(-2, -1, 0), (2, -1, 0), (2, 1, 0), (-2, 1, 0)], WHITE, "floor"),
        quad([(-2, -1, 2), (-2, 1, 2), (2, 1, 2), (2, -1, 2)], WHITE, "ceiling"),
        quad([(-2, 1, 0), (2, 1, 0), (2, 1, 2), (-2, 1, 2)], WHITE, "back"),
        quad([(-2, -1, 0), (-2, -1, 2), (2, -1, 2), (2, -1, 0)], WHITE, "front"),
        quad([(-2, -1, 0), (-2, 1, 0), (-2, 1, 2), (-2, -1, 2)], WHITE, "left"),
        quad([(2, -1, 0), (2, -1, 2), (2, 1, 2), (2, 1, 0)], WHITE, "right"),
        quad([(0, -1, 0), (0, y0, 0), (0, y0, 2), (0, -1, 2)], WHITE, "divider_front"),
        quad([(0, y1, 0), (0, 1, 0), (0, 1, 2), (0, y1, 2)], WHITE, "divider_back"),
        quad([(-1.4, -0.4, 1.998), (-1.4, 0.4, 1.998), (-0.6, 0.4, 1.998), (-0.6, -0.4, 1.998)], LIGHT, "lamp"),
        unit_cube(WHITE, "block"),
    ]
    objects = [ObjectSpec(m.name, m.name) for m in meshes[:9]] + [
        ObjectSpec("block", "block", trs((1.1, 0.1, 0.35), 25.0, (0.5, 0.5, 0.7))),
    ]
    camera = CameraSpec(matrix=look_at((0.12, -0.92, 1.45), (1.6, 0.6, 0.45)), fov=math.radians(72.0),
                        width=width, height=height)
    return SceneSpec("two_rooms", materials, meshes, objects, camera)


def build_open(width: int = 192, height: int = 96) -> SceneSpec:
    """The same two rooms without their front wall, seen from outside: the lit room on the left of the
    image, the room lit only through the gap on the right. What ADRRS decides differs between them (its
    views' test: core/tests/test_adrrs_views.py)."""
    rooms = build(width, height)
    camera = CameraSpec(matrix=look_at((0.0, -6.5, 1.0), (0.0, 0.0, 1.0)), fov=math.radians(40.0),
                        width=width, height=height)
    return SceneSpec("two_rooms_open", rooms.materials, [m for m in rooms.meshes if m.name != "front"],
                     [o for o in rooms.objects if o.name != "front"], camera)
