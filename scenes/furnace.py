"""Analytic furnace: a closed cube whose walls all emit radiance Le and reflect with albedo a.

Every point sees radiance L = Le / (1 - a) (the Neumann series Le * sum a^k); with at most D scatterings
and no roulette it is exactly Le (1 - a^(D+1)) / (1 - a).
"""
from __future__ import annotations

import numpy as np

from .spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, look_at, trs, unit_cube


def build(albedo: float = 0.5, emission: float = 1.0, size: float = 2.0, width: int = 32,
          height: int = 32) -> SceneSpec:
    materials = [MaterialSpec("wall", albedo=(albedo,) * 3, emission=(emission,) * 3)]
    meshes = [unit_cube(0, "enclosure")]
    objects = [ObjectSpec("enclosure", "enclosure", trs(scale=(size, size, size)))]
    camera = CameraSpec(matrix=look_at((0.0, -0.2 * size, 0.0), (0.0, 0.0, 0.0)), fov=np.radians(90.0),
                        clip_start=1e-4 * size, clip_end=10.0 * size, width=width, height=height)
    return SceneSpec("furnace", materials, meshes, objects, camera)


def expected_radiance(albedo: float, emission: float = 1.0, max_depth: int | None = None) -> float:
    if max_depth is None:
        return emission / (1.0 - albedo)
    return emission * (1.0 - albedo ** (max_depth + 1)) / (1.0 - albedo)
