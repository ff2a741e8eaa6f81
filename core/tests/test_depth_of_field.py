"""Depth of field: the aperture sampler against its shape, and the thin lens against closed forms.

An emitting square facing the camera at depth d, with the lens focused at f, images as the square
convolved with the aperture scaled to a blur radius of A |1/d - 1/f| (perspective, in units of the image
plane at unit depth) or A |1 - d/f| (orthographic, scene units), A the lens radius; the image's total
is the pinhole image's (every lens point sees the square as large). Blender's conventions (Cycles
draws the same) are checked against Cycles in blender_tests/test_depth_of_field_vs_cycles.py."""
import math

import numpy as np
import pytest

from adrrs_core import _core
from render_helpers import render_spec
from scenes.spec import CameraSpec, LensSpec, MaterialSpec, ObjectSpec, SceneSpec, quad

LE = 4.0
SIZE = 64
SPAN = 1.0  # perspective: the image plane at unit depth spans 1 across; orthographic scale 1
FOV = 2.0 * math.atan(0.5 * SPAN)


def polygon_inside(points, blades, rotation):
    """Points inside the unit-circumradius polygon whose corners are at rotation + (2k + 1) pi / blades."""
    inside = np.ones(len(points), dtype=bool)
    apothem = math.cos(math.pi / blades)
    for k in range(blades):  # side k's outward normal points at rotation + 2 pi k / blades
        a = rotation + 2.0 * math.pi * k / blades
        inside &= points[:, 0] * math.cos(a) + points[:, 1] * math.sin(a) <= apothem + 1e-6
    return inside


@pytest.mark.parametrize("blades,rotation", [(0, 0.0), (3, 0.0), (5, 0.7), (6, -0.3)])
def test_the_aperture_is_sampled_uniformly_over_its_shape(blades, rotation):
    rng = np.random.default_rng(11)
    n = 200_000
    points = _core.testing.sample_aperture(blades, rotation, rng.random((n, 2), dtype=np.float32))
    if blades >= 3:
        assert polygon_inside(points, blades, rotation).all()
        # The first corner is where the header says: the farthest point along its direction is ~1, and
        # along the direction half a side before it (a side's middle) the apothem cos(pi / n).
        corner = rotation + math.pi / blades
        assert (points @ np.array([math.cos(corner), math.sin(corner)])).max() == pytest.approx(1.0, abs=0.01)
        reach = (points @ np.array([math.cos(rotation), math.sin(rotation)])).max()
        assert reach == pytest.approx(math.cos(math.pi / blades), abs=1e-3)
    else:
        assert (np.hypot(points[:, 0], points[:, 1]) <= 1.0 + 1e-6).all()
    # Two-sample chi-square on a 12 x 12 grid against uniform points of the same shape by rejection.
    candidates = rng.uniform(-1.0, 1.0, (4 * n, 2))
    keep = (polygon_inside(candidates, blades, rotation) if blades >= 3
            else np.hypot(candidates[:, 0], candidates[:, 1]) <= 1.0)
    reference = candidates[keep][:n]
    assert len(reference) == n
    edges = np.linspace(-1.0, 1.0, 13)
    a, _, _ = np.histogram2d(points[:, 0], points[:, 1], bins=[edges, edges])
    b, _, _ = np.histogram2d(reference[:, 0], reference[:, 1], bins=[edges, edges])
    used = (a + b) >= 20
    chi2 = float(((a[used] - b[used]) ** 2 / (a[used] + b[used])).sum())
    dof = int(used.sum()) - 1
    # chi2 with `dof` degrees of freedom: mean dof, standard deviation sqrt(2 dof); 5 of those is far
    # beyond chance (p < 1e-5), and a sampler off by a few percent in any region exceeds it.
    assert chi2 < dof + 5.0 * math.sqrt(2.0 * dof), (chi2, dof)


def square_scene(depth, lens, projection="perspective", half=0.1):
    corners = [(-half, -half, -depth), (half, -half, -depth), (half, half, -depth), (-half, half, -depth)]
    camera = CameraSpec(np.eye(4), fov=FOV, projection=projection, ortho_scale=SPAN, width=SIZE, height=SIZE,
                        lens=lens)
    return SceneSpec("square", [MaterialSpec("e", kind="emission", emission=(LE,) * 3)], [quad(corners, 0, "sq")],
                     [ObjectSpec("sq", "sq")], camera)


def moments(image):
    """Total, centroid and central second moments (xx, yy, xy) and third moment along a unit direction
    function, of the image's first channel as a distribution over pixel centres (raster x right, y down)."""
    w = image[..., 0].astype(np.float64)
    ys, xs = np.mgrid[0:w.shape[0], 0:w.shape[1]] + 0.5
    total = w.sum()
    mx, my = (w * xs).sum() / total, (w * ys).sum() / total
    dx, dy = xs - mx, ys - my
    return {"total": total, "xx": (w * dx * dx).sum() / total, "yy": (w * dy * dy).sum() / total,
            "skew": lambda ux, uy: (w * (dx * ux + dy * uy) ** 3).sum() / total}


def per_pixel(length, projection):
    """Scene length on the image plane (perspective: at unit depth) in pixels."""
    return length * SIZE / SPAN


# Binned into pixels, each axis's variance grows by 1/12 (Sheppard); the square of side s pixels adds
# s^2 / 12 per axis; the aperture of radius R adds k R^2 over both axes: 1/2 for a disc, (2 + cos(2 pi/n))/6
# for a regular n-gon of circumradius R.
def shape_factor(blades):
    return 0.5 if blades < 3 else (2.0 + math.cos(2.0 * math.pi / blades)) / 6.0


@pytest.mark.statistical
@pytest.mark.parametrize("projection,depth,focus,blades", [
    ("perspective", 4.0, 2.0, 0), ("perspective", 2.0, 4.0, 6), ("orthographic", 4.0, 2.0, 0),
    ("orthographic", 3.0, 6.0, 5)])
def test_the_blur_radius_is_the_thin_lens_one(projection, depth, focus, blades):
    radius = 0.6 if projection == "perspective" else 0.3
    lens = LensSpec(radius, focus, aperture_blades=blades, aperture_rotation=0.4)
    if projection == "perspective":
        expected = per_pixel(radius * abs(1.0 / depth - 1.0 / focus), projection)
        side = per_pixel(0.2 / depth, projection)
    else:
        expected = per_pixel(radius * abs(1.0 - depth / focus), projection)
        side = per_pixel(0.2, projection)
    # 8 seeds: the blur radius per seed, then their mean and standard error.
    radii, totals = [], []
    for seed in range(8):
        image, _ = render_spec(square_scene(depth, lens, projection), samples=128, seed=seed + 1, max_depth=0)
        m = moments(image)
        spread = m["xx"] + m["yy"] - 2.0 * (1.0 / 12.0 + side * side / 12.0)
        radii.append(math.sqrt(spread / shape_factor(blades)))
        totals.append(m["total"])
    mean, se = float(np.mean(radii)), float(np.std(radii, ddof=1) / math.sqrt(len(radii)))
    assert expected > 6.0  # blurred well beyond the square and the pixels
    assert abs(mean - expected) < 4.0 * se + 0.01 * expected, (mean, se, expected)
    # Every lens point sees the square as large: the total is the pinhole's (s^2 pixels of radiance LE).
    total, total_se = float(np.mean(totals)), float(np.std(totals, ddof=1) / math.sqrt(len(totals)))
    assert abs(total - LE * side * side) < 4.0 * total_se, (total, total_se, LE * side * side)


@pytest.mark.parametrize("depth,focus,sign", [(4.0, 2.0, 1.0), (2.0, 4.0, -1.0)])
def test_the_bokeh_is_the_aperture_upright_behind_focus_and_flipped_before(depth, focus, sign):
    # A triangle's image leans towards its first corner (angle rotation + pi/3 on the lens: x right,
    # y up) behind the plane of focus, and away from it in front (the rays cross at the focus).
    rotation = 0.5
    lens = LensSpec(0.6, focus, aperture_blades=3, aperture_rotation=rotation)
    image, _ = render_spec(square_scene(depth, lens), samples=256, seed=5, max_depth=0)
    corner = rotation + math.pi / 3.0
    m = moments(image)
    along = m["skew"](math.cos(corner), -math.sin(corner))  # raster y points down
    scale = (m["xx"] + m["yy"]) ** 1.5
    assert sign * along / scale > 0.1, along / scale  # a uniform triangle's is ~0.57 along its corner


def test_anamorphic_ratio_narrows_the_bokeh():
    lens = LensSpec(0.6, 2.0, aperture_ratio=2.0)
    image, _ = render_spec(square_scene(4.0, lens), samples=256, seed=7, max_depth=0)
    m = moments(image)
    side = per_pixel(0.2 / 4.0, "perspective")
    extra = 1.0 / 12.0 + side * side / 12.0
    ratio = (m["xx"] - extra) / (m["yy"] - extra)  # a disc squeezed to half its width: 1/4
    assert ratio == pytest.approx(0.25, rel=0.08)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_in_focus_and_vanishing_apertures_equal_the_pinhole(projection):
    # The lens's numbers come after the pixel jitter's: a square in the plane of focus, or any square
    # through a vanishing aperture, is hit by the same jittered rays as through the pinhole.
    pinhole, _ = render_spec(square_scene(3.0, None, projection), samples=16, seed=3, max_depth=0)
    for lens in (LensSpec(0.5, 3.0, aperture_blades=5), LensSpec(1e-7, 1.0)):
        image, _ = render_spec(square_scene(3.0, lens, projection), samples=16, seed=3, max_depth=0)
        assert np.abs(image - pinhole).mean() < 1e-4 * LE
        assert np.abs(image - pinhole).max() <= LE / 16 + 1e-6  # at most one edge sample of a pixel


def test_bad_lens_values_are_refused_with_the_field_named():
    for field, value, words in [("aperture_radius", -1.0, "aperture_radius"), ("aperture_radius", math.nan,
                                "aperture_radius"), ("focus_distance", 0.0, "focus_distance"),
                                ("aperture_ratio", 0.0, "aperture_ratio"), ("aperture_rotation", math.inf,
                                "aperture_rotation")]:
        lens = LensSpec(0.1, 2.0)
        setattr(lens, field, value)
        with pytest.raises(ValueError, match=words):
            render_spec(square_scene(3.0, lens), samples=1, max_depth=0)
