"""The Cornell box: a 2 x 2 x 2 room (Z up) lit by one emissive quad under the ceiling.

Colours are the usual measured-reflectance approximations of the original; the two blocks are one cube
mesh instanced twice (so the scene also exercises shared, instanced geometry).
"""
from __future__ import annotations

import math


from .spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, look_at, quad, trs, unit_cube

WHITE, RED, GREEN, LIGHT = 0, 1, 2, 3


def build(width: int = 256, height: int = 256) -> SceneSpec:
    materials = [
        MaterialSpec("white", albedo=(0.725, 0.71, 0.68)),
        MaterialSpec("red", albedo=(0.63, 0.065, 0.05)),
        MaterialSpec("green", albedo=(0.14, 0.45, 0.091)),
        MaterialSpec("light", kind="emission", emission=(17.0, 12.0, 4.0)),
    ]
    meshes = [
        quad([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], WHITE, "floor"),
        quad([(-1, -1, 2), (-1, 1, 2), (1, 1, 2), (1, -1, 2)], WHITE, "ceiling"),
        quad([(-1, 1, 0), (1, 1, 0), (1, 1, 2), (-1, 1, 2)], WHITE, "back"),
        quad([(-1, -1, 0), (-1, 1, 0), (-1, 1, 2), (-1, -1, 2)], RED, "left"),
        quad([(1, -1, 0), (1, -1, 2), (1, 1, 2), (1, 1, 0)], GREEN, "right"),
        # Just below the ceiling so the emitter and the ceiling never share a plane.
        quad([(-0.24, -0.19, 1.998), (-0.24, 0.19, 1.998), (0.24, 0.19, 1.998), (0.24, -0.19, 1.998)],
             LIGHT, "light"),
        unit_cube(WHITE, "block"),
    ]
    objects = [ObjectSpec(m.name, m.name) for m in meshes[:6]] + [
        ObjectSpec("short_block", "block", trs((0.33, -0.28, 0.3), -18.0, (0.6, 0.6, 0.6))),
        ObjectSpec("tall_block", "block", trs((-0.34, 0.3, 0.6), 17.0, (0.6, 0.6, 1.2))),
    ]
    camera = CameraSpec(matrix=look_at((0.0, -3.9, 1.0), (0.0, 0.0, 1.0)), fov=2.0 * math.atan(1.0 / 2.85),
                        width=width, height=height)
    return SceneSpec("cornell_box", materials, meshes, objects, camera)
