"""The Cornell box with a finely tessellated sphere (1.3 M triangles) standing between its blocks: the
throughput benchmark's large scene, where a ray's cost is the BVH's depth rather than the tracer's
per-ray work around it (a 22-triangle box measures mostly the latter)."""
from __future__ import annotations

import numpy as np

from . import cornell_box
from .spec import MeshSpec, ObjectSpec, SceneSpec

RINGS, SEGMENTS = 640, 1024  # 2 x 1024 x 639 = 1,308,672 triangles


def uv_sphere(rings: int, segments: int, material_id: int, name: str) -> MeshSpec:
    """A unit sphere of `rings` latitude bands and `segments` longitude slices, triangles facing out."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring_points = np.stack([st * np.cos(phi), st * np.sin(phi), np.repeat(ct, segments, axis=1)], axis=-1)
    ring_points = ring_points.reshape(-1, 3)
    positions = np.concatenate([[[0.0, 0.0, 1.0]], ring_points, [[0.0, 0.0, -1.0]]]).astype(np.float32)
    top, bottom = 0, len(positions) - 1
    def ring(r, s):  # the vertex of ring r, slice s
        return 1 + r * segments + s % segments

    s = np.arange(segments)
    caps = [np.stack([np.full(segments, top), ring(0, s), ring(0, s + 1)], axis=1),
            np.stack([np.full(segments, bottom), ring(rings - 2, s + 1), ring(rings - 2, s)], axis=1)]
    r = np.arange(rings - 2)[:, None]
    a, b, c, d = ring(r, s), ring(r, s + 1), ring(r + 1, s), ring(r + 1, s + 1)
    bands = np.stack([np.stack([a, c, d], -1), np.stack([a, d, b], -1)], axis=2).reshape(-1, 3)
    triangles = np.concatenate(caps + [bands]).astype(np.uint32)
    return MeshSpec(name, positions, triangles, np.full(len(triangles), material_id, dtype=np.uint32))


def build(width: int = 256, height: int = 256) -> SceneSpec:
    box = cornell_box.build(width, height)
    sphere = uv_sphere(RINGS, SEGMENTS, cornell_box.WHITE, "sphere")
    place = np.diag([0.28, 0.28, 0.28, 1.0])
    place[:3, 3] = (0.05, -0.45, 0.28)
    return SceneSpec("dense_box", box.materials, box.meshes + [sphere],
                     box.objects + [ObjectSpec("sphere", "sphere", place)], box.camera, box.background)
