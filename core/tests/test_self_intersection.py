"""Secondary rays must never hit the surface they leave, at scene scales 1e-3 .. 1e4 and offsets up to 1e4.

Scene: one convex diffuse object (albedo a) under a constant white background and nothing else. Every ray
leaving a convex object escapes, so each camera sample that hits the object is *exactly* a (one
scattering, background 1, no lights): any self-intersection makes a sample 0 (the depth cap stops it)
or a^2, and shows as a pixel below a.
"""
import math

import numpy as np
import pytest

from render_helpers import render_spec
from scenes.spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, look_at, unit_cube

ALBEDO = 0.5


def rotation(ax, ay, az):
    cx, sx, cy, sy, cz, sz = (f(math.radians(a)) for a in (ax, ay, az) for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def convex_object_scene(scale, offset):
    m = np.eye(4)
    m[:3, :3] = rotation(23, 41, 67) * scale
    m[:3, 3] = offset
    eye = np.asarray(offset, dtype=float) + np.array([1.3, -2.1, 1.7]) * scale
    camera = CameraSpec(matrix=look_at(eye, offset), fov=math.radians(30), clip_start=1e-3 * scale,
                        clip_end=1e3 * scale, width=48, height=48)
    return SceneSpec("convex", [MaterialSpec("grey", albedo=(ALBEDO,) * 3)], [unit_cube(0, "cube")],
                     [ObjectSpec("cube", "cube", m)], camera, background=(1.0, 1.0, 1.0))


# Offsets up to 1e4 scene units, for objects no smaller than 1e-4 of their distance from the origin (below
# that float32 cannot place the object's vertices apart, whatever the renderer does).
CASES = [(scale, offset) for scale in (1e-3, 1e-1, 1.0, 1e2, 1e4)
         for offset in ((0.0, 0.0, 0.0), (1e2, -3e1, 7.0), (1e4, 1e4, -1e4))
         if max(abs(v) for v in offset) <= 1e4 * scale]


@pytest.mark.parametrize("scale,offset", CASES)
def test_rays_leaving_a_convex_object_escape(scale, offset):
    image, stats = render_spec(convex_object_scene(scale, offset), samples=16, roulette="none", max_depth=2,
                               seed=7)
    rgb = image[..., :3]
    # Object samples are exactly a, background samples exactly 1, so every pixel is in [a, 1]; a pixel
    # below a has lost a sample to self-intersection.
    on_object = np.abs(rgb - ALBEDO) <= 1e-6 * ALBEDO
    assert on_object.all(axis=2).sum() > 100, "the object should fill a good part of the frame"
    worst = rgb.min()
    assert worst >= ALBEDO * (1 - 1e-6), f"self-intersection: a pixel is {worst}, below the albedo {ALBEDO}"
    assert stats["nonfinite_samples"] == 0


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e4])
def test_shadow_rays_do_not_self_occlude(scale):
    """Convex object (albedo a) in a black enclosure emitting Le: the object's radiance is exactly a*Le."""
    from render_helpers import mean_and_standard_error

    le = 1.0
    box = np.eye(4) * 0  # enclosure: big emitting cube, reflecting nothing
    box[:3, :3] = np.eye(3) * 20 * scale
    box[3, 3] = 1
    obj = np.eye(4)
    obj[:3, :3] = rotation(10, 20, 30) * scale
    camera = CameraSpec(matrix=look_at(np.array([0.4, -2.5, 0.3]) * scale, (0, 0, 0)), fov=math.radians(12),
                        clip_start=1e-3 * scale, clip_end=1e3 * scale, width=24, height=24)
    spec = SceneSpec("lit_convex",
                     [MaterialSpec("grey", albedo=(ALBEDO,) * 3),
                      MaterialSpec("sky", kind="emission", emission=(le,) * 3)],
                     [unit_cube(0, "cube"), unit_cube(1, "enclosure")],
                     [ObjectSpec("cube", "cube", obj), ObjectSpec("enclosure", "enclosure", box)], camera)
    image, _ = render_spec(spec, samples=64, roulette="none", max_depth=3, seed=8)
    rgb = image[..., :3]
    assert np.all(rgb < 0.75), "the object should fill the whole frame"
    mean, se = mean_and_standard_error(rgb)
    assert se < 0.01 * ALBEDO * le
    assert abs(mean - ALBEDO * le) <= 4 * se, (mean, se)
