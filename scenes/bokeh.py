"""Bokeh: small bright squares in front of, at and behind the plane of focus, over a dim diffuse wall
they light, seen through a triangular, turned, anamorphic aperture. Out of focus each square images as
the aperture's shape, upright behind the focus and flipped in front of it: the scene shows the blur's
size, shape, orientation and ratio at once (tests against Cycles: blender_tests/test_addon_vs_cycles.py)."""
from __future__ import annotations

import math

from .spec import CameraSpec, LensSpec, MaterialSpec, ObjectSpec, SceneSpec, look_at, quad

WALL, LIGHT = 0, 1
FOCUS = 4.0


def build(width: int = 96, height: int = 64) -> SceneSpec:
    materials = [MaterialSpec("wall", albedo=(0.3, 0.3, 0.3)),
                 MaterialSpec("light", kind="emission", emission=(30.0, 24.0, 16.0))]

    def square(x, y, depth, half, name):  # facing the camera, which looks down -Y from the origin
        return quad([(x - half, depth, y - half), (x - half, depth, y + half), (x + half, depth, y + half),
                     (x + half, depth, y - half)], LIGHT, name)

    meshes = [
        quad([(-9, 15, -6), (9, 15, -6), (9, 15, 6), (-9, 15, 6)], WALL, "wall"),
        square(-0.5, 0.2, 2.0, 0.06, "near"),      # in front of the focus: flipped bokeh
        square(0.0, -0.6, FOCUS, 0.12, "focused"),  # sharp
        square(3.0, 1.2, 12.0, 0.4, "far"),       # behind: upright bokeh
    ]
    objects = [ObjectSpec(m.name, m.name) for m in meshes]
    lens = LensSpec(aperture_radius=0.5, focus_distance=FOCUS, aperture_blades=3, aperture_rotation=0.5,
                    aperture_ratio=1.4)
    camera = CameraSpec(matrix=look_at((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), fov=2.0 * math.atan(0.5),
                        width=width, height=height, lens=lens)
    return SceneSpec("bokeh", materials, meshes, objects, camera)
