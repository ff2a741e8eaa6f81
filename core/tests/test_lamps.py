"""Lamps (core/src/lamp.h): each sampler's estimate of irradiance against closed forms or quadrature,
chi-square goodness of fit of the sampled directions/points against the sampler's density, a rendered
floor against the analytic direct light, and bad input.

Tolerances: Monte Carlo means within 4 standard errors (computed from the samples) plus the quadrature's
own error where a quadrature is the reference (bounded below at 1e-4 relative). Chi-square: p >= 0.01 /
(number of chi-square tests in this file) (Bonferroni)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core
from adrrs_core.metrics import chi_square_p_value
from render_helpers import make_settings

N = 200_000
CHI2_TESTS = 5
P_MIN = 0.01 / CHI2_TESTS


def lamp(kind, **kw):
    scene = core.Scene()
    scene.add_lamp(kind, **kw)
    return scene


def samples(scene, x, n, rng, count=N):
    u = rng.random((count, 2), dtype=np.float32)
    return _core.testing.sample_lamp(scene, 0, tuple(map(float, x)), tuple(map(float, n)), u)


def irradiance(s, n):
    """Per-sample irradiance estimates value * max(0, n . wi) (RGB)."""
    cos = np.clip(s["wi"] @ np.asarray(n, np.float64), 0.0, None)
    return s["value"] * cos[:, None]


def assert_estimate(e, expected, rel_floor=1e-4):
    mean = e.mean(axis=0)
    se = e.std(axis=0, ddof=1) / math.sqrt(len(e))
    tol = 4.0 * se + rel_floor * np.abs(expected) + 1e-12
    assert np.all(np.abs(mean - expected) <= tol), f"mean {mean}, expected {expected}, tolerance {tol}"


def test_point_lamp_inverse_square_law(rng):
    scene = lamp("point", position=(0, 0, 2), intensity=(1.0, 2.0, 3.0))
    n = (math.sin(0.3), 0.0, math.cos(0.3))
    s = samples(scene, (0.5, 0, 0), n, rng, 1000)
    d = np.array([-0.5, 0, 2.0])
    expected = np.array([1.0, 2.0, 3.0]) * (d @ n / np.linalg.norm(d)) / (d @ d)
    assert np.allclose(irradiance(s, n), expected, rtol=1e-5)
    assert np.isinf(s["pdf"]).all() and np.allclose(s["distance"], np.linalg.norm(d), rtol=1e-6)


def test_point_lamp_with_radius_is_a_disk_facing_the_point(rng):
    # On axis, a disk of radius r and radiance I / (pi r^2) gives E = I / (d^2 + r^2).
    scene = lamp("point", position=(0, 0, 2), intensity=(4.0, 4.0, 4.0), radius=0.5)
    s = samples(scene, (0, 0, 0), (0, 0, 1), rng)
    assert_estimate(irradiance(s, (0, 0, 1)), np.full(3, 4.0 / (4.0 + 0.25)))


@pytest.mark.parametrize("tilt", [0.0, 0.5])
def test_sphere_lamp_outside_and_inside(rng, tilt):
    # Outside, a uniformly bright sphere lights like a point of the same intensity at its centre
    # (while it is wholly above the horizon); inside, light arrives from everywhere: E = pi L.
    n = (math.sin(tilt), 0.0, math.cos(tilt))
    scene = lamp("point", position=(0, 0, 2), intensity=(3.0, 3.0, 3.0), radius=0.5, sphere=True)
    s = samples(scene, (0, 0, 0), n, rng)
    assert_estimate(irradiance(s, n), np.full(3, 3.0 * math.cos(tilt) / 4.0))
    inside = samples(scene, (0, 0, 2.1), n, rng)
    assert_estimate(irradiance(inside, n), np.full(3, math.pi * 3.0 / (math.pi * 0.25)))
    assert np.allclose(np.linalg.norm(inside["wi"] * inside["distance"][:, None] + [0, 0, 0.1], axis=1), 0.5,
                       rtol=1e-3)  # shadow rays end on the sphere


@pytest.mark.parametrize("blend,cosine", [(0.0, False), (0.4, False), (0.4, True)])
def test_spot_cone_and_blend(rng, blend, cosine):
    half = math.radians(30.0)
    c = math.cos(half)
    smooth = (1 - c) * blend
    # A spot at the origin pointing down (-z): the identity frame.
    scene = lamp("spot", position=(0, 0, 0), intensity=(2.0, 2.0, 2.0), spot_cos_half=c, spot_smooth=smooth,
                 spot_cosine=cosine)
    for angle in (0.0, 20.0, 27.0, 29.9, 31.0):
        a = math.radians(angle)
        x = np.array([math.sin(a), 0.0, -math.cos(a)]) * 2.0
        n = -x / np.linalg.norm(x)
        e = irradiance(samples(scene, x, n, rng, 10), n)
        cos_t = math.cos(a)
        if cos_t <= c:
            mask = 0.0
        else:
            t = min(1.0, (cos_t - c) / smooth) if smooth > 0 else 1.0
            mask = t * t * (3 - 2 * t) * (cos_t if cosine else 1.0)
        # float32 cancellation in cos - cos_half near the cone's edge limits the agreement there
        assert np.allclose(e, 2.0 * mask / 4.0, rtol=1e-3, atol=1e-9), angle


def test_spot_frame_stretches_the_cone(rng):
    # Blender 4+ scales the cone with the object: a frame scaling local x by 1/2 widens it along x.
    frame = np.diag([0.5, 1.0, 1.0]).astype(np.float32)
    scene = lamp("spot", intensity=(1.0, 1.0, 1.0), spot_frame=frame, spot_cos_half=math.cos(math.radians(30)))
    wide = np.array([math.sin(math.radians(40)), 0.0, -math.cos(math.radians(40))])
    narrow = np.array([0.0, math.sin(math.radians(40)), -math.cos(math.radians(40))])
    assert irradiance(samples(scene, wide, -wide, rng, 4), -wide).max() > 0
    assert irradiance(samples(scene, narrow, -narrow, rng, 4), -narrow).max() == 0


@pytest.mark.parametrize("tilt", [0.0, 0.4])
def test_sun(rng, tilt):
    n = (math.sin(tilt), 0.0, math.cos(tilt))
    delta = lamp("sun", direction=(0, 0, 1), irradiance=(2.0, 2.0, 2.0))
    assert np.allclose(irradiance(samples(delta, (0, 0, 0), n, rng, 10), n), 2.0 * math.cos(tilt), rtol=1e-6)
    # A disk of angular radius a and radiance L: E = L pi sin^2(a) cos(tilt) while above the horizon.
    a = math.radians(10)
    disk = lamp("sun", direction=(0, 0, 1), radiance=(5.0, 5.0, 5.0), half_angle=a)
    s = samples(disk, (0, 0, 0), n, rng)
    assert np.isinf(s["distance"]).all()
    assert_estimate(irradiance(s, n), np.full(3, 5.0 * math.pi * math.sin(a) ** 2 * math.cos(tilt)))


def test_sun_tangent_disk_of_blender_3(rng):
    # Directions uniform over the disk of radius tan(a) at unit distance, each with the full irradiance:
    # E = S * mean(cos) = S * 2 cos a / (1 + cos a) on a surface facing the sun (what Cycles 3.x gives).
    a = math.radians(30)
    sun = lamp("sun", direction=(0, 0, 1), irradiance=(2.0, 2.0, 2.0), half_angle=a, tangent_disk=True)
    s = samples(sun, (0, 0, 0), (0, 0, 1), rng)
    assert_estimate(irradiance(s, (0, 0, 1)), np.full(3, 2.0 * 2 * math.cos(a) / (1 + math.cos(a))))
    assert (s["wi"] @ np.array([0, 0, 1.0]) >= math.cos(a) - 1e-6).all()


def quadrature_area(x, n, centre, u, v, normal, radiance, ellipse=False, spread=math.pi, k=800):
    """Irradiance at x from a one-sided area lamp by the midpoint rule on a k x k grid."""
    a = (np.arange(k) + 0.5) / k * 2 - 1
    A, B = np.meshgrid(a, a, indexing="ij")
    inside = (A ** 2 + B ** 2 <= 1.0) if ellipse else np.ones_like(A, bool)
    q = centre + A[..., None] * u + B[..., None] * v
    d = q - x
    r2 = (d ** 2).sum(-1)
    w = d / np.sqrt(r2)[..., None]
    cos_x = np.clip(w @ n, 0, None)
    cos_l = np.clip(-(w @ normal), 0, None)
    factor = np.ones_like(cos_l)
    if spread < math.pi:
        tan_t = np.sqrt(np.clip(1 - cos_l ** 2, 0, None)) / np.maximum(cos_l, 1e-12)
        factor = np.clip((math.tan(spread / 2) - tan_t) / (math.tan(spread / 2) - spread / 2), 0, None)
    dA = 4 * np.linalg.norm(np.cross(u, v)) / k ** 2
    return radiance * float((cos_x * cos_l * factor / r2 * inside).sum() * dA)


@pytest.mark.parametrize("ellipse,spread", [(False, math.pi), (True, math.pi), (False, math.radians(90)),
                                            (True, math.radians(120))])
def test_area_lamp_against_quadrature(rng, ellipse, spread):
    centre, u, v = np.array([0.3, -0.2, 1.5]), np.array([0.6, 0.0, 0.1]), np.array([0.0, 0.4, 0.0])
    normal = -np.cross(u, v) / np.linalg.norm(np.cross(u, v))  # emitting down
    scene = lamp("area", position=tuple(centre), axis_u=tuple(u), axis_v=tuple(v), direction=tuple(normal),
                 radiance=(3.0, 3.0, 3.0), ellipse=ellipse, spread=spread)
    x, n = np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.0, 1.0]) / math.hypot(0.1, 1.0)
    expected = quadrature_area(x, n, centre, u, v, normal, 3.0, ellipse, spread)
    assert_estimate(irradiance(samples(scene, x, n, rng), n), np.full(3, expected), rel_floor=2e-3)
    # The back side sends nothing.
    behind = samples(scene, centre - 0.5 * normal, normal, rng, 100)
    assert (behind["value"] == 0).all()


def chi2_p(counts, expected):
    keep = expected > 0
    assert counts[~keep].sum() == 0, "samples where the density is zero"
    return chi_square_p_value(counts[keep], expected[keep])


@pytest.mark.parametrize("case", ["sun", "sphere"])
def test_cone_samplers_chi_square(rng, case):
    """Directions in (cos theta, phi) about the cone axis: a uniform cone has equal mass per cos band."""
    if case == "sun":
        scene = lamp("sun", direction=(0, 0, 1), radiance=(1, 1, 1), half_angle=math.radians(20))
        axis = np.array([0, 0, 1.0])
        cos_max = math.cos(math.radians(20))
    else:
        scene = lamp("point", position=(0, 0, 2), intensity=(1, 1, 1), radius=1.0, sphere=True)
        axis = np.array([0, 0, 1.0])
        cos_max = math.sqrt(1 - 0.25)
    s = samples(scene, (0, 0, 0), (0, 0, 1), rng)
    cos_t = s["wi"] @ axis
    phi = np.arctan2(s["wi"][:, 1], s["wi"][:, 0])
    counts, _, _ = np.histogram2d(cos_t, phi, bins=[np.linspace(cos_max, 1, 11), np.linspace(-math.pi, math.pi, 13)])
    expected = np.ones_like(counts)
    assert chi2_p(counts.ravel(), expected.ravel()) >= P_MIN
    assert np.allclose(s["pdf"], 1 / (2 * math.pi * (1 - cos_max)), rtol=1e-4)


@pytest.mark.parametrize("ellipse", [False, True])
def test_area_samplers_chi_square(rng, ellipse):
    """Sampled points are uniform over the lamp's area (the density its pdf assumes)."""
    u, v = np.array([0.5, 0, 0]), np.array([0, 0.25, 0])
    scene = lamp("area", position=(0, 0, 1), axis_u=tuple(u), axis_v=tuple(v), direction=(0, 0, -1),
                 radiance=(1, 1, 1), ellipse=ellipse)
    s = samples(scene, (0, 0, 0), (0, 0, 1), rng)
    p = s["wi"] * s["distance"][:, None]
    a, b = p[:, 0] / 0.5, p[:, 1] / 0.25
    edges = np.linspace(-1, 1, 13)
    counts, _, _ = np.histogram2d(a, b, bins=[edges, edges])
    # Expected mass per cell: the cell's area inside the shape (fine sub-grid).
    sub = (np.arange(40) + 0.5) / 40
    expected = np.zeros((12, 12))
    for i in range(12):
        for j in range(12):
            ga = edges[i] + sub * (edges[i + 1] - edges[i])
            gb = edges[j] + sub * (edges[j + 1] - edges[j])
            A, B = np.meshgrid(ga, gb, indexing="ij")
            expected[i, j] = (A ** 2 + B ** 2 <= 1).mean() if ellipse else 1.0
    # Cells the ellipse's boundary cuts are approximated by the sub-grid: compare interior cells only.
    interior = (expected == 1.0) | (expected == 0.0)
    assert counts[expected == 0.0].sum() == 0
    assert chi2_p(counts[interior & (expected > 0)], expected[interior & (expected > 0)]) >= P_MIN


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_render_floor_under_a_point_lamp_matches_the_analytic_direct_light(sign):
    """A Lambertian floor (albedo 0.5) under a point lamp, seen from straight above by an orthographic
    camera, direct light only: pixel = albedo / pi * I cos / d^2, averaged over the pixel (box filter).
    A lamp of negative intensity subtracts exactly that (Cycles' negative lights)."""
    scene = core.Scene()
    white = scene.add_material("diffuse", albedo=(0.5, 0.5, 0.5))
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    mesh = scene.add_mesh(pos, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([white, white], np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.add_lamp("point", position=(0.2, 0.1, 1.0), intensity=(10.0 * sign,) * 3)
    camera = core.Camera()
    camera.projection = "orthographic"
    camera.ortho_scale = 2.0
    camera.matrix = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]], float)
    camera.width = camera.height = 32
    image, stats = core.render(scene, camera, make_settings(samples=64, max_depth=1, seed=1))
    assert stats["scene"]["lamps"] == 1 and stats["nonfinite_samples"] == 0
    k = 16  # sub-pixel quadrature of the pixel footprint
    c = (np.arange(32 * k) + 0.5) / (32 * k) * 2 - 1
    X, Y = np.meshgrid(c, -c)  # image rows run top (y = +1) to bottom
    d2 = (X - 0.2) ** 2 + (Y - 0.1) ** 2 + 1.0
    footprint = (0.5 / math.pi * 10.0 / d2 * (1.0 / np.sqrt(d2))).reshape(32, k, 32, k)
    analytic = sign * footprint.mean(axis=(1, 3))
    # The lamp is a delta light: the only noise is where in the pixel each of the 64 samples lands, whose
    # standard error is the footprint's spread over sqrt(64). 4.5 standard errors per pixel (1024 pixels).
    se = footprint.std(axis=(1, 3)) / 8.0
    assert np.all(np.abs(image[..., 0] - analytic) <= 4.5 * se + 1e-6)


def test_bad_lamps_are_clear_errors():
    scene = core.Scene()
    with pytest.raises(ValueError, match="kind: unknown value 'laser'"):
        scene.add_lamp("laser")
    with pytest.raises(ValueError, match="intensity must be finite"):
        scene.add_lamp("point", intensity=(math.nan, 0.0, 0.0))
    with pytest.raises(ValueError, match="area lamps need a non-zero size"):
        scene.add_lamp("area", axis_u=(0, 0, 0), radiance=(1, 1, 1), direction=(0, 0, -1))
    with pytest.raises(ValueError, match="must be finite"):
        scene.add_lamp("point", position=(math.nan, 0.0, 0.0), intensity=(1, 1, 1))
    with pytest.raises(ValueError, match="direction must be a unit vector"):
        scene.add_lamp("sun", direction=(0, 0, 2), irradiance=(1, 1, 1))
    # A lamp that emits nothing is left out of light sampling and counted.
    scene.add_lamp("point", intensity=(0.0, 0.0, 0.0))
    assert scene.commit()["dark_lamps"] == 1


# ---- BSDF rays hitting lamps (lamp_hit): the same density as sample_lamp, or MIS would be biased ------
HITTABLE = {
    "disk": dict(kind="point", position=(0.3, 0.1, 2), intensity=(4.0, 3.0, 2.0), radius=0.5),
    "sphere": dict(kind="point", position=(0.3, 0.1, 2), intensity=(3.0, 3.0, 3.0), radius=0.5, sphere=True),
    "spot_disk": dict(kind="spot", position=(0.0, 0.0, 2), intensity=(2.0, 2.0, 2.0), radius=0.3,
                      spot_cos_half=math.cos(math.radians(40)), spot_smooth=0.2),
    "rectangle": dict(kind="area", position=(0.2, 0.0, 1.5), axis_u=(0.4, 0.0, 0.0), axis_v=(0.0, 0.25, 0.0),
                      direction=(0, 0, -1), radiance=(1.0, 2.0, 3.0)),
    "ellipse_spread": dict(kind="area", position=(0.2, 0.0, 1.5), axis_u=(0.4, 0.0, 0.0), axis_v=(0.0, 0.25, 0.0),
                           direction=(0, 0, -1), radiance=(1.0, 1.0, 1.0), ellipse=True, spread=math.radians(60)),
    "sun_cone": dict(kind="sun", direction=(0.0, 0.6, 0.8), radiance=(5.0, 5.0, 5.0), half_angle=math.radians(10)),
    "sun_tangent_disk": dict(kind="sun", direction=(0.0, 0.6, 0.8), irradiance=(2.0, 2.0, 2.0),
                             half_angle=math.radians(10), tangent_disk=True),
}


def hittable_lamp(name):
    kw = dict(HITTABLE[name])
    return lamp(kw.pop("kind"), **kw)


@pytest.mark.parametrize("name", sorted(HITTABLE))
def test_lamp_hits_agree_with_lamp_samples(rng, name):
    """A ray along a sampled direction meets the lamp at the sampled point, with sample_lamp's pdf and
    radiance = value x pdf."""
    scene = hittable_lamp(name)
    x = (0.1, -0.2, 0.0)
    s = samples(scene, x, (0, 0, 1), rng, 20_000)
    ok = s["value"].max(axis=1) > 0
    h = _core.testing.lamp_hits(scene, 0, x, s["wi"][ok].astype(np.float32))
    assert h["hit"].all()
    np.testing.assert_allclose(h["pdf"], s["pdf"][ok], rtol=2e-3)
    np.testing.assert_allclose(h["radiance"], s["value"][ok] * s["pdf"][ok, None], rtol=2e-3, atol=1e-6)
    if np.isfinite(s["distance"][ok]).all():
        np.testing.assert_allclose(h["distance"], s["distance"][ok], rtol=1e-3)


@pytest.mark.parametrize("name", sorted(HITTABLE))
def test_lamp_hit_pdf_integrates_to_one(rng, name):
    """Over uniformly random directions, E[pdf * 4 pi * hit] = 1: the hit region is exactly where the
    sampler puts its mass (within 5 standard errors)."""
    scene = hittable_lamp(name)
    d = rng.normal(size=(400_000, 3)).astype(np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    h = _core.testing.lamp_hits(scene, 0, (0.1, -0.2, 0.0), d)
    est = np.where(h["hit"] == 1, h["pdf"].astype(np.float64) * 4 * math.pi, 0.0)
    mean, se = est.mean(), est.std() / math.sqrt(len(est))
    assert abs(mean - 1.0) <= 5 * se + 1e-3, (mean, se)


def test_delta_lamps_are_never_hit():
    d = np.array([[0, 0, 1], [0.1, 0, 0.99]], np.float32)
    for scene in (lamp("point", position=(0, 0, 2), intensity=(1, 1, 1)),
                  lamp("sun", direction=(0, 0, 1), irradiance=(1, 1, 1))):
        assert not _core.testing.lamp_hits(scene, 0, (0, 0, 0), d)["hit"].any()
