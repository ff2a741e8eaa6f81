"""Bad input gets a Python exception naming the array and the problem (or a counted sanitising step), never a crash."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings

TRI_POS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
TRI_IDX = np.array([[0, 1, 2]], np.uint32)
MAT0 = np.zeros(1, np.uint32)


def scene_with_material():
    s = core.Scene()
    s.add_material("diffuse")
    return s


@pytest.mark.parametrize("positions,message", [
    (TRI_POS.astype(np.float64), "positions: expected a float32 array of shape (N, 3), got float64"),
    (TRI_POS[:, :2].copy(), "got float32 array of shape (3, 2)"),
    (TRI_POS.ravel(), "got float32 array of shape (9,)"),
    (np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], np.float32), "positions[1] is not finite"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, np.inf, 0]], np.float32), "positions[2] is not finite"),
])
def test_bad_positions(positions, message):
    with pytest.raises(ValueError) as error:
        scene_with_material().add_mesh(positions, TRI_IDX, MAT0)
    assert message in str(error.value)


def test_not_an_array():
    with pytest.raises(TypeError, match="positions: expected a numpy array, got list"):
        scene_with_material().add_mesh([[0, 0, 0]] * 3, TRI_IDX, MAT0)


@pytest.mark.parametrize("triangles,message", [
    (TRI_IDX.astype(np.int64), "triangles: expected a uint32 array of shape (M, 3), got int64"),
    (np.array([[0, 1, 3]], np.uint32), "triangles[0] references vertex 3 but positions has 3 rows"),
])
def test_bad_triangles(triangles, message):
    with pytest.raises(ValueError) as error:
        scene_with_material().add_mesh(TRI_POS, triangles, MAT0)
    assert message in str(error.value)


def test_material_ids_checked():
    s = scene_with_material()
    with pytest.raises(ValueError, match="material_ids: has 2 entries for 1 triangles"):
        s.add_mesh(TRI_POS, TRI_IDX, np.zeros(2, np.uint32))
    s.add_instance(s.add_mesh(TRI_POS, TRI_IDX, np.array([3], np.uint32), name="wall"), np.eye(4))
    with pytest.raises(ValueError, match="mesh 'wall': triangle 0 uses material 3 but the scene has 1 materials"):
        s.commit()


def test_bad_normals_and_uvs():
    s = scene_with_material()
    with pytest.raises(ValueError, match=r"normals: expected a float32 array of shape \(M, 3, 3\)"):
        s.add_mesh(TRI_POS, TRI_IDX, MAT0, normals=np.zeros((1, 3), np.float32))
    with pytest.raises(ValueError, match=r"normals\[0\] is not finite"):
        s.add_mesh(TRI_POS, TRI_IDX, MAT0, normals=np.full((1, 3, 3), np.nan, np.float32))
    with pytest.raises(ValueError, match=r"uvs: expected a float32 array of shape \(M, 3, 2\)"):
        s.add_mesh(TRI_POS, TRI_IDX, MAT0, uvs=np.zeros((2, 3, 2), np.float32))


@pytest.mark.parametrize("matrix,message", [
    (np.zeros((4, 4)), "last row must be"),
    (np.diag([1.0, 0.0, 1.0, 1.0]), "transform is singular"),
    (np.full((4, 4), np.nan), "transform is not finite"),
    (np.eye(3), "transform: expected a float32 or float64 array of shape (4, 4)"),
])
def test_bad_instance_transform(matrix, message):
    s = scene_with_material()
    mesh = s.add_mesh(TRI_POS, TRI_IDX, MAT0)
    with pytest.raises(ValueError) as error:
        s.add_instance(mesh, matrix)
    assert message in str(error.value)


def test_unknown_mesh_for_instance():
    with pytest.raises(ValueError, match="mesh 4 does not exist"):
        scene_with_material().add_instance(4, np.eye(4))


@pytest.mark.parametrize("kwargs,message", [
    (dict(kind="glass"), "kind: unknown value 'glass'"),
    (dict(albedo=(1.5, 0.5, 0.5)), "albedo must be at most 1"),
    (dict(albedo=(math.nan, 0.5, 0.5)), "albedo must be finite and non-negative"),
    (dict(emission=(-1.0, 0.0, 0.0)), "emission must be finite and non-negative"),
])
def test_bad_materials(kwargs, message):
    with pytest.raises(ValueError) as error:
        core.Scene().add_material(**kwargs)
    assert message in str(error.value)


@pytest.mark.parametrize("field,value,message", [
    ("fov", 0.0, "fov must be in (0, pi)"),
    ("fov", 4.0, "fov must be in (0, pi)"),
    ("width", 0, "resolution must be at least 1x1"),
    ("clip_end", 0.05, "clipping needs"),
    ("border", (10, 10, 5, 20), "border must be a non-empty pixel rectangle"),
    ("border", (0, 0, 700, 20), "border must be a non-empty pixel rectangle"),
    ("pixel_aspect", 0.0, "pixel_aspect must be positive"),
    ("pixel_aspect", math.nan, "pixel_aspect must be positive"),
    ("pixel_aspect", math.inf, "pixel_aspect must be positive"),
])
def test_bad_camera(field, value, message):
    s = scene_with_material()
    camera = core.Camera()
    setattr(camera, field, value)
    with pytest.raises(ValueError) as error:
        core.RenderSession(s, camera, core.RenderSettings())
    assert message in str(error.value)


def test_bad_enum_and_settings():
    settings = core.RenderSettings()
    unknown = "roulette: unknown value 'adaptive' \\(choose from 'none', 'classic', 'adrrs', 'ears'\\)"
    with pytest.raises(ValueError, match=unknown):
        settings.roulette = "adaptive"
    with pytest.raises(ValueError, match="projection: unknown value"):
        core.Camera().projection = "fisheye"
    settings.samples = 0
    with pytest.raises(ValueError, match="samples must be at least 1"):
        core.RenderSession(scene_with_material(), core.Camera(), settings)


def test_empty_scene_renders_the_background():
    s = core.Scene()
    s.set_background((0.25, 0.5, 1.0))
    camera = core.Camera()
    camera.width, camera.height = 8, 6
    image, stats = core.render(s, camera, make_settings(samples=2))
    assert np.array_equal(image[..., :3], np.broadcast_to(np.float32([0.25, 0.5, 1.0]), (6, 8, 3)))
    assert (image[..., 3] == 1).all() and stats["scene"]["triangles"] == 0


def test_degenerate_and_zero_area_geometry_is_counted_not_fatal():
    s = core.Scene()
    s.add_material("diffuse")
    s.add_material("emission", emission=(5.0, 5.0, 5.0))
    positions = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0, 0, 0]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 1, 3], [0, 4, 1], [0, 0, 0]], np.uint32)  # collinear, fine, repeated, point
    s.add_instance(s.add_mesh(positions, triangles, np.array([1, 0, 1, 1], np.uint32)), np.eye(4))
    counts = s.commit()
    assert counts["degenerate_triangles"] == 3
    assert counts["zero_area_emitters"] == 3 and counts["emitters"] == 0
    camera = core.Camera()
    camera.matrix = np.array([[1, 0, 0, 0.3], [0, 1, 0, 0.3], [0, 0, 1, 2], [0, 0, 0, 1]], float)
    camera.width = camera.height = 16
    image, stats = core.render(s, camera, make_settings(samples=4))
    assert np.isfinite(image).all() and stats["nonfinite_samples"] == 0


def test_garbage_geometry_does_not_crash(rng):
    s = core.Scene()
    s.add_material("diffuse", albedo=(0.9, 0.9, 0.9))
    s.add_material("emission", emission=(1e6, 1e-6, 3.0))
    positions = (rng.standard_cauchy(size=(3000, 3)) * 10).astype(np.float32)
    positions[rng.integers(0, 3000, 100)] = 0.0  # shared and repeated vertices
    triangles = rng.integers(0, 3000, size=(2000, 3)).astype(np.uint32)
    s.add_instance(s.add_mesh(positions, triangles, rng.integers(0, 2, 2000).astype(np.uint32)), np.eye(4))
    camera = core.Camera()
    camera.width = camera.height = 24
    image, stats = core.render(s, camera, make_settings(samples=4, max_depth=8))
    assert np.isfinite(image).all() and stats["nonfinite_samples"] == 0


def test_nan_and_inf_rays_miss_without_crashing():
    s = scene_with_material()
    s.add_instance(s.add_mesh(TRI_POS, TRI_IDX, MAT0), np.eye(4))
    origins = np.array([[np.nan, 0, 1], [0.2, 0.2, np.inf], [0.2, 0.2, 1], [0.2, 0.2, 1]], np.float32)
    dirs = np.array([[0, 0, -1], [0, 0, -1], [np.nan, 0, -1], [0, 0, 0]], np.float32)
    hits = s.intersect(origins, dirs)
    assert np.isinf(hits["t"]).all() and (hits["triangle"] == -1).all()


def run_python(code, **env):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, **env))


def test_missing_embree_library_is_a_clear_import_error():
    result = run_python("import adrrs_core", ADRRS_EMBREE_LIBRARY="/nonexistent/libembree4.so.4")
    assert result.returncode != 0
    assert "ImportError: adrrs_core cannot load Embree 4: cannot load Embree 4 from /nonexistent" in result.stderr


def test_a_library_that_is_not_embree_is_rejected():
    import ctypes.util
    libm = ctypes.util.find_library("m")
    lib_path = next(p for p in ("/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", libm)
                    if p and os.path.exists(p))
    result = run_python("import adrrs_core", ADRRS_EMBREE_LIBRARY=lib_path)
    assert result.returncode != 0
    assert "has no symbol rtcNewDevice; it is not an Embree 4 library" in result.stderr
