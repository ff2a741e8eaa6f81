"""Environment maps (core/src/environment.h): Cycles' equirectangular mapping seen by camera rays, the
sampler against its own pdf (chi-square, pdf() at the sampled direction), a convex object under a
uniform map (radiance albedo x L exactly in expectation), and a floor under a map with a small bright
"sun" against numerical quadrature of the same map (next-event estimation + MIS must find the sun).

Tolerances: Monte Carlo means within 4.5 standard errors from the samples (plus quadrature error where
stated); chi-square p >= 0.01 / 2 (two chi-square tests)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core
from adrrs_core.metrics import chi_square_p_value
from render_helpers import make_settings
from scenes.spec import look_at, unit_cube


def direction_to_uv(d):
    """Cycles' direction_to_equirectangular (environment.h)."""
    u = 0.5 - np.arctan2(d[..., 1], d[..., 0]) / (2 * math.pi)
    v = 1.0 - np.arccos(np.clip(d[..., 2], -1, 1)) / math.pi
    return u % 1.0, v


def camera_at(matrix, width, height, fov):
    camera = core.Camera()
    camera.matrix = matrix
    camera.fov = fov
    camera.width, camera.height = width, height
    return camera


def test_camera_rays_see_the_map_with_cycles_mapping(rng):
    texels = rng.random((8, 16, 3), dtype=np.float32)  # rows bottom to top
    scene = core.Scene()
    scene.set_environment(texels, filter="closest")
    # Directions away from texel edges (the map's centre column starts exactly at +x).
    for target in [(1, 0.1, 0.07), (0.1, 1, 0.05), (-1, 0.3, 0.2), (0.2, -1, 0.6), (0.3, 0.1, -1)]:
        target = np.array(target, float)
        # A tiny field of view: every pixel looks (almost) exactly along `target`.
        camera = camera_at(look_at((0, 0, 0), target, up=(0, 0, 1) if abs(target[2]) < 0.9 else (0, 1, 0)), 3, 3,
                           1e-4)
        image, _ = core.render(scene, camera, make_settings(samples=4, max_depth=0))
        u, v = direction_to_uv(target / np.linalg.norm(target))
        expected = texels[min(7, int(v * 8)), min(15, int(u * 16))]
        assert np.allclose(image[1, 1, :3], expected, rtol=1e-5), target


def test_sampler_matches_its_pdf(rng):
    texels = (rng.random((32, 64, 3)) ** 4 * 10).astype(np.float32)  # high-contrast map
    texels[20, 10] = 500.0  # a sun
    scene = core.Scene()
    scene.set_environment(texels)
    s = _core.testing.sample_environment(scene, rng.random((200_000, 2), dtype=np.float32))
    assert np.all(s["pdf"] > 0)
    # pdf() agrees with the sampler except where rounding puts a direction on a cell's edge into its
    # neighbour (a few in 10^5).
    mismatch = np.abs(s["pdf_eval"] / s["pdf"] - 1) > 2e-3
    assert mismatch.mean() < 1e-4
    # Cells of the sampling grid (here the texels): probability proportional to luminance x sin(theta).
    u, v = direction_to_uv(s["dir"])
    cells = np.minimum((v * 32).astype(int), 31) * 64 + np.minimum((u * 64).astype(int), 63)
    counts = np.bincount(cells, minlength=32 * 64)
    lum = texels @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    sin_t = np.sin(math.pi * (np.arange(32) + 0.5) / 32)
    expected = (lum * sin_t[:, None]).ravel()
    keep = expected > expected.sum() * 1e-6
    assert counts[~keep].sum() <= 5
    assert chi_square_p_value(counts[keep], expected[keep]) >= 0.01 / 2
    # The pdf integrates to one over the sphere: E[1 / pdf] = 4 pi.
    inv = 1.0 / s["pdf"].astype(np.float64)
    assert abs(inv.mean() - 4 * math.pi) <= 4.5 * inv.std() / math.sqrt(inv.size)


def test_convex_object_under_a_uniform_map_reflects_albedo_times_radiance(rng):
    scene = core.Scene()
    grey = scene.add_material("diffuse", albedo=(0.6, 0.6, 0.6))
    cube = unit_cube(0, "cube")
    mesh = scene.add_mesh(cube.positions, cube.triangles, np.full(12, grey, np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.set_environment(np.full((16, 32, 3), 0.5, np.float32), strength=(2.0, 2.0, 2.0))
    camera = camera_at(look_at((2.0, -2.5, 1.5), (0, 0, 0)), 48, 48, math.radians(40))
    # Transparent film: alpha is coverage, so fully covered pixels (alpha 1) show just the cube.
    image, stats = core.render(scene, camera, make_settings(samples=64, max_depth=4, seed=3,
                                                            transparent_background=True))
    rgb = image[..., 0].astype(np.float64)
    hit = image[..., 3] == 1.0
    assert (image[..., 3] == 0.0).sum() > 500 and hit.sum() > 500
    mean, se = rgb[hit].mean(), rgb[hit].std() / math.sqrt(hit.sum())
    assert abs(mean - 0.6) <= 4.5 * se + 1e-4  # a convex object sees only sky: one bounce, exactly a L


def test_floor_under_a_sun_in_the_map_matches_quadrature(rng):
    h, w = 32, 64
    texels = np.full((h, w, 3), 0.05, np.float32)
    texels[24:26, 20:22] = 400.0  # the sun, ~45 degrees up
    scene = core.Scene()
    white = scene.add_material("diffuse", albedo=(1.0, 1.0, 1.0))
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    mesh = scene.add_mesh(pos, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([white, white], np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.set_environment(texels, filter="closest")
    camera = core.Camera()
    camera.projection = "orthographic"
    camera.ortho_scale = 1.0
    camera.matrix = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]], float)
    camera.width = camera.height = 16
    image, _ = core.render(scene, camera, make_settings(samples=256, max_depth=1, seed=4))
    # Quadrature of E = sum over texels of L cos(theta) d(omega), upper hemisphere, sub-sampled texels.
    k = 8
    vv = (np.arange(h * k) + 0.5) / (h * k)
    theta = math.pi * (1 - vv)  # a horizontal surface's irradiance does not depend on the azimuth
    cos_t = np.cos(theta)
    d_omega = (math.pi / (h * k)) * (2 * math.pi / (w * k)) * np.sin(theta)
    radiance = np.repeat(np.repeat(texels[..., 0], k, 0), k, 1)
    weight = np.clip(cos_t, 0, None) * d_omega
    irradiance = float((radiance * weight[:, None]).sum())
    expected = irradiance / math.pi
    pixels = image[..., 0].astype(np.float64).ravel()
    mean, se = pixels.mean(), pixels.std() / math.sqrt(pixels.size)
    assert abs(mean - expected) <= 4.5 * se + 2e-3 * expected, (mean, expected, se)
    # Importance sampling finds the sun: per-pixel noise at 256 samples stays small (cosine sampling
    # alone would miss a sun of 1/2000 of the sky in most pixels).
    assert pixels.std() / expected < 0.05


def test_bad_environment_input():
    scene = core.Scene()
    with pytest.raises(ValueError, match=r"pixels: expected an \(H, W, 3\)"):
        scene.set_environment(np.zeros((4, 8), np.float32))
    with pytest.raises(ValueError, match="strength must be finite and non-negative"):
        scene.set_environment(np.zeros((4, 8, 3), np.float32), strength=(math.nan, 1.0, 1.0))
    with pytest.raises(ValueError, match="rotation"):
        scene.set_environment(np.zeros((4, 8, 3), np.float32), rotation=np.eye(4, dtype=np.float32))
    # A black or NaN-filled map renders black and finite.
    bad = np.full((4, 8, 3), np.nan, np.float32)
    scene.set_environment(bad)
    image, stats = core.render(scene, camera_at(np.eye(4), 4, 4, 1.0), make_settings(samples=2))
    assert np.isfinite(image).all() and image[..., :3].max() == 0.0
