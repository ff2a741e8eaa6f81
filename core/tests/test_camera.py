"""Camera geometry: field of view, sensor fit, shift, orthographic scale and clipping, checked by where an
emissive square of known size lands in the image (its pixels are exactly its radiance, outside is 0)."""
import math

import numpy as np
import pytest

from render_helpers import render_spec
from scenes.spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, quad

LE = 2.0


def square_scene(camera: CameraSpec, half=1.0, z=-4.0):
    """An emitting square [-half, half]^2 on the plane z = `z`, seen by a camera at the origin looking down -Z."""
    corners = [(-half, -half, z), (half, -half, z), (half, half, z), (-half, half, z)]
    return SceneSpec("square", [MaterialSpec("e", kind="emission", emission=(LE,) * 3)], [quad(corners, 0, "sq")],
                     [ObjectSpec("sq", "sq")], camera)


def coverage(image):
    """Fraction of the square inside each pixel (samples are 0 or LE)."""
    return image[..., 0] / LE


def lit_extent(image):
    """Bounds (x0, x1, y0, y1) in pixels of the lit region, from the coverage's row/column sums."""
    c = coverage(image)
    return c.sum(axis=0), c.sum(axis=1)


@pytest.mark.parametrize("width,height,fit", [(64, 64, "auto"), (96, 48, "auto"), (48, 96, "auto"),
                                              (96, 48, "vertical"), (48, 96, "horizontal")])
def test_field_of_view_and_sensor_fit(width, height, fit):
    # fov across the fit axis spans [-2, 2] at distance 4: the square covers half of that axis.
    fov = 2 * math.atan(2.0 / 4.0)
    spec = square_scene(CameraSpec(np.eye(4), fov=fov, sensor_fit=fit, width=width, height=height))
    image, _ = render_spec(spec, samples=64, seed=3)
    horizontal = fit == "horizontal" or (fit == "auto" and width >= height)
    span = 4.0  # scene units across the fit axis at the square's distance
    px_per_unit_x = width / (span if horizontal else span * width / height)
    px_per_unit_y = height / (span * height / width if horizontal else span)
    area_px = coverage(image).sum()
    expected = (2 * px_per_unit_x) * (2 * px_per_unit_y)
    assert abs(area_px - expected) < 0.01 * expected, (area_px, expected)
    # Centred: the lit region's centroid is the image centre.
    c = coverage(image)
    ys, xs = np.mgrid[0:height, 0:width] + 0.5
    assert abs((c * xs).sum() / c.sum() - width / 2) < 0.05
    assert abs((c * ys).sum() / c.sum() - height / 2) < 0.05


# Non-square pixels (Blender's pixel aspect): the frame spans width x (height * aspect) in square units,
# and Auto fits the sensor to the wider side of that frame, not of the pixel grid. The last two cases
# are the ones where the two rules disagree (a grid wider than high whose frame is higher, and back).
@pytest.mark.parametrize("width,height,aspect,fit,horizontal", [(64, 32, 2.0, "auto", True),
                                                                (64, 48, 2.0, "auto", False),
                                                                (48, 64, 0.5, "auto", True),
                                                                (64, 48, 0.5, "vertical", False)])
def test_non_square_pixels(width, height, aspect, fit, horizontal):
    fov = 2 * math.atan(2.0 / 4.0)
    spec = square_scene(CameraSpec(np.eye(4), fov=fov, sensor_fit=fit, width=width, height=height,
                                   pixel_aspect=aspect, shift_x=0.0625))
    image, _ = render_spec(spec, samples=64, seed=3)
    frame_w, frame_h = width, height * aspect  # in square units
    span = 4.0  # scene units across the fit axis at the square's distance
    units_x = span if horizontal else span * frame_w / frame_h
    units_y = span * frame_h / frame_w if horizontal else span
    expected = (2 * width / units_x) * (2 * height / units_y)
    c = coverage(image)
    assert abs(c.sum() - expected) < 0.01 * expected, (c.sum(), expected)
    # The shift is in units of the fit span: 1/16 of it moves the square left by span / 16 scene units.
    ys, xs = np.mgrid[0:height, 0:width] + 0.5
    assert abs((c * xs).sum() / c.sum() - (width / 2 - span / 16 * width / units_x)) < 0.05
    assert abs((c * ys).sum() / c.sum() - height / 2) < 0.05


def test_shift_moves_the_image_by_the_fit_span():
    fov = 2 * math.atan(2.0 / 4.0)
    spec = square_scene(CameraSpec(np.eye(4), fov=fov, shift_x=0.125, shift_y=-0.0625, width=64, height=64))
    image, _ = render_spec(spec, samples=64, seed=4)
    c = coverage(image)
    ys, xs = np.mgrid[0:64, 0:64] + 0.5
    # Shifting the view right by 1/8 of the span moves the square left by 8 px; down by 1/16 moves it up 4 px.
    assert abs((c * xs).sum() / c.sum() - (32 - 8)) < 0.05
    assert abs((c * ys).sum() / c.sum() - (32 - 4)) < 0.05


def test_orthographic_scale():
    spec = square_scene(CameraSpec(np.eye(4), projection="orthographic", ortho_scale=8.0, width=64, height=32),
                        z=-100.0)
    image, _ = render_spec(spec, samples=64, seed=5)
    # 8 units across 64 px: the 2x2 square covers 16 x 16 px wherever it is along the view axis.
    assert abs(coverage(image).sum() - 256) < 2.5


def test_pixels_fully_inside_are_exact():
    fov = 2 * math.atan(2.0 / 4.0)
    image, _ = render_spec(square_scene(CameraSpec(np.eye(4), fov=fov, width=32, height=32)), samples=16)
    inner = image[9:23, 9:23, :3]  # the square spans pixels 8..24
    assert (inner == LE).all() and (image[:7, :, :3] == 0).all()


@pytest.mark.parametrize("clip_start,clip_end,visible", [(0.1, 100.0, True), (0.1, 3.9, False), (4.1, 100.0, False)])
def test_clipping_planes(clip_start, clip_end, visible):
    fov = 2 * math.atan(2.0 / 4.0)
    spec = square_scene(CameraSpec(np.eye(4), fov=fov, clip_start=clip_start, clip_end=clip_end, width=16,
                                   height=16))
    image, _ = render_spec(spec, samples=4)
    assert (image[..., 0].max() > 0) == visible
    # Clipping is by plane, not by sphere: the square's corners (further along the ray) clip with its centre.
    if not visible:
        assert image[..., 0].max() == 0


def test_transparent_background_alpha_is_coverage():
    fov = 2 * math.atan(2.0 / 4.0)
    spec = square_scene(CameraSpec(np.eye(4), fov=fov, width=32, height=32))
    spec.background = (0.5, 0.5, 0.5)
    image, _ = render_spec(spec, samples=16, transparent_background=True)
    assert np.allclose(image[..., 3], coverage(image))
    assert (image[:7, :, :3] == 0).all()
    opaque, _ = render_spec(spec, samples=16)
    assert (opaque[..., 3] == 1).all() and (opaque[:7, :, :3] == 0.5).all()
