"""Seeded fuzzing of the Python boundary: malformed arrays and values (wrong dtypes, shapes, strides,
NaN/Inf, huge and negative numbers, out-of-range indices) go into every entry point. Each call must either
work or raise ValueError / TypeError, never crash; whatever was accepted must then render to finite
pixels. A fixed seed makes a failure reproducible; run under the sanitizers by `build.py test`."""
import math

import numpy as np
import pytest

import adrrs_core as core

ITERATIONS = 200
ACCEPTED = (ValueError, TypeError)
NASTY_FLOATS = [0.0, -0.0, 1.0, -1.0, 1e-38, 1e38, -1e38, math.nan, math.inf, -math.inf, 3e9]


def random_array(rng, shape_hint, dtype_hint, p_bad=0.15, high=4):
    """Mostly well-formed, sometimes subtly wrong: dtype, rank, length, strides, values."""
    bad = rng.random() < p_bad
    dtype = dtype_hint if not bad or rng.random() < 0.5 else rng.choice(
        [np.float32, np.float64, np.uint32, np.int32, np.uint8, np.int64, np.bool_])
    shape = list(shape_hint)
    r = rng.random() if bad else 1.0
    if r < 0.2:
        shape = shape[:-1] or [0]
    elif r < 0.4:
        shape = shape + [2]
    elif r < 0.6:
        shape[0] = int(rng.integers(0, 4))
    elif r < 0.8 and len(shape) > 1:
        shape[-1] += 1
    a = rng.random(shape) * 4 - 1
    if np.issubdtype(dtype, np.floating) and rng.random() < 0.1 and a.size:
        a.ravel()[rng.integers(0, a.size)] = rng.choice(NASTY_FLOATS)
    if np.issubdtype(dtype, np.integer):
        a = rng.integers(0, high, size=shape) if rng.random() < 0.9 else rng.integers(-5, 2**31 - 1, size=shape)
    a = a.astype(dtype) if np.issubdtype(dtype, np.number) or dtype is np.bool_ else a
    if rng.random() < 0.1 and a.ndim >= 1 and a.shape[0] > 1:
        a = a[::2]  # non-contiguous view
    if rng.random() < 0.1 and a.ndim == 2:
        a = np.asfortranarray(a)
    return a


def attempt(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ACCEPTED:
        return None


def fuzz_scene(rng):
    scene = core.Scene()
    attempt(scene.add_material, str(rng.choice(["diffuse", "emission", "glass"])),
            albedo=tuple(float(rng.choice(NASTY_FLOATS + [0.5])) for _ in range(3)),
            emission=tuple(float(rng.choice(NASTY_FLOATS + [2.0])) for _ in range(3)))
    scene.add_material("diffuse", albedo=(0.5, 0.5, 0.5))
    scene.add_material("emission", emission=(4.0, 4.0, 4.0))
    # A valid floor and light, so that what the fuzzed calls add gets rendered together with geometry.
    floor = scene.add_mesh(np.array([[-2, -2, -1], [2, -2, -1], [2, 2, -1], [-2, 2, -1]], np.float32),
                           np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([1, 1], np.uint32))
    scene.add_instance(floor, np.eye(4))
    scene.add_lamp("point", position=(0.0, 0.0, 2.0), intensity=(5.0, 5.0, 5.0))
    if rng.random() < 0.5:
        tex = attempt(scene.add_texture, random_array(rng, (4, 4, 3), np.uint8),
                      wrap=str(rng.choice(["repeat", "clip", "extend", "bad"])))
        attempt(scene.add_material, "diffuse", albedo_texture=int(rng.choice([-3, -1, 0, 5])) if tex is None else tex)
    for _ in range(int(rng.integers(1, 4))):
        n = int(rng.integers(3, 9))
        mesh = attempt(scene.add_mesh, random_array(rng, (n, 3), np.float32),
                       random_array(rng, (n, 3), np.uint32, high=n), random_array(rng, (n,), np.uint32, high=2),
                       normals=random_array(rng, (n, 3, 3), np.float32) if rng.random() < 0.3 else None,
                       uvs=random_array(rng, (n, 3, 2), np.float32) if rng.random() < 0.3 else None)
        if mesh is not None:
            m = np.eye(4)
            if rng.random() < 0.3:
                m = random_array(rng, (4, 4), np.float64)
            attempt(scene.add_instance, mesh, m)
            attempt(scene.add_instance, int(rng.integers(-2, 10)), np.eye(4))
    kind = str(rng.choice(["point", "spot", "sun", "area", "laser"]))
    attempt(scene.add_lamp, kind, position=tuple(float(v) for v in rng.random(3) * 4 - 2),
            direction=tuple(float(rng.choice(NASTY_FLOATS)) if rng.random() < 0.2 else float(v)
                            for v in (0.0, 0.0, 1.0)),
            intensity=(float(rng.choice(NASTY_FLOATS + [3.0])),) * 3, radiance=(2.0, 2.0, 2.0),
            irradiance=(1.0, 1.0, 1.0), radius=float(rng.choice([0.0, 0.1, -1.0, math.nan])),
            half_angle=float(rng.choice([0.0, 0.1, 2.0, math.nan])),
            axis_u=tuple(float(v) for v in rng.random(3)), axis_v=tuple(float(v) for v in rng.random(3)))
    if rng.random() < 0.3:
        attempt(scene.set_environment, random_array(rng, (4, 8, 3), np.float32),
                rotation=random_array(rng, (3, 3), np.float32) if rng.random() < 0.5 else None)
    return scene


def fuzz_camera(rng):
    camera = core.Camera()
    camera.matrix = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 4], [0, 0, 0, 1]], float)
    for name in ("fov", "ortho_scale", "shift_x", "shift_y", "clip_start", "clip_end"):
        if rng.random() < 0.05:
            attempt(setattr, camera, name, float(rng.choice(NASTY_FLOATS)))
    camera.width = int(rng.integers(1, 9))
    camera.height = int(rng.integers(1, 9))
    if rng.random() < 0.1:
        attempt(setattr, camera, "border", tuple(int(v) for v in rng.integers(-2, 10, 4)))
    if rng.random() < 0.1:
        attempt(setattr, camera, "matrix", random_array(rng, (4, 4), np.float64))
    attempt(setattr, camera, "projection", str(rng.choice(["perspective", "orthographic", "perspective", "fisheye"])))
    return camera


def fuzz_settings(rng):
    s = core.RenderSettings()
    s.samples = int(rng.integers(1, 12))
    s.max_depth = int(rng.integers(0, 6))
    for name in ("window_width", "training_fraction", "min_survival", "max_split", "filter_width",
                 "pixel_estimate_floor", "cache_max_relative_error", "time_limit"):
        if rng.random() < 0.04:
            attempt(setattr, s, name, float(rng.choice(NASTY_FLOATS)))
    attempt(setattr, s, "roulette", str(rng.choice(["none", "classic", "adrrs", "adrrs", "bogus"])))
    if rng.random() < 0.1:
        attempt(setattr, s, "cache_resolution", int(rng.integers(0, 70000)))
    return s


# What a rejection message names: the argument, the field or the object at fault.
NAMED = ("positions", "triangles", "material_ids", "normals", "uvs", "transform", "matrix", "mesh", "material",
         "closure", "texture", "lamp", "camera", "settings", "border", "pixels", "albedo", "emission", "roulette",
         "projection", "sensor_fit", "environment", "add_instance")
# Messages of internal invariants (logic errors): these must never reach a user.
INTERNAL = ("unmerged", "logic", "invariant", "internal", "unknown error")


@pytest.mark.parametrize("seed", range(ITERATIONS))
def test_malformed_input_never_crashes(seed):
    """A rejection is a ValueError or TypeError naming what was wrong (never an internal invariant, never
    a RuntimeError from a render thread); what is accepted renders finite pixels with no non-finite
    sample (the film would count one)."""
    rng = np.random.default_rng(1000 + seed)
    scene, camera, settings = fuzz_scene(rng), fuzz_camera(rng), fuzz_settings(rng)
    try:
        image, stats = core.render(scene, camera, settings)
    except ACCEPTED as error:
        message = str(error).lower()
        assert any(word in message for word in NAMED), f"rejection names nothing: {error}"
        assert not any(word in message for word in INTERNAL), f"internal error reached the user: {error}"
        return
    assert np.isfinite(image).all()
    assert stats["nonfinite_samples"] == 0
