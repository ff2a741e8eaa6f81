"""Camera geometry: field of view, sensor fit, shift, orthographic scale and clipping, checked by where an
emissive square of known size lands in the image (its pixels are exactly its radiance, outside is 0)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from render_helpers import render_spec
from scenes.spec import CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, quad, to_core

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


# ---- Panoramic cameras: the frame's unit square (u right, v up, moved by the shift) mapped to
# directions as Cycles maps them; camera at the origin looking down -Z, +Y up, +X right. -------------

def panoramic(kind, width=64, height=32, **fields):
    camera = core.Camera()
    camera.projection, camera.panorama_type = "panoramic", kind
    camera.width, camera.height = width, height
    for name, value in fields.items():
        setattr(camera, name, value)
    return camera


def rays_at(camera, uv):
    """The rays at frame coordinates (u, v) (v up), through the pinhole."""
    uv = np.asarray(uv, np.float32)
    raster = np.stack([uv[:, 0] * camera.width, (1 - uv[:, 1]) * camera.height,
                       np.full(len(uv), 0.5), np.full(len(uv), 0.5)], axis=1).astype(np.float32)
    return core._core.testing.camera_rays(camera, raster)


def angle_from_view_axis(d):
    return np.degrees(np.arccos(np.clip(-d[:, 2], -1, 1)))


def test_equirectangular_maps_longitude_across_and_latitude_up():
    camera = panoramic("equirectangular", longitude_min=-math.pi, longitude_max=math.pi,
                       latitude_min=-math.pi / 2, latitude_max=math.pi / 2)
    uv = [(0.5, 0.5), (0.75, 0.5), (0.25, 0.5), (0.5, 1.0), (0.5, 0.0), (0.0, 0.5), (0.625, 0.75)]
    _, d, _, valid = rays_at(camera, uv)
    assert valid.all()
    lat, lon = math.radians(45), math.radians(45)
    expected = [(0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1),
                (math.cos(lat) * math.sin(lon), math.sin(lat), -math.cos(lat) * math.cos(lon))]
    assert np.allclose(d, expected, atol=1e-5)
    # A narrower range spans the frame: the right edge is longitude_max, the top latitude_max.
    narrow = panoramic("equirectangular", longitude_min=-0.5, longitude_max=1.0, latitude_min=-0.2, latitude_max=0.4)
    _, d, _, _ = rays_at(narrow, [(1.0, 0.5), (0.5, 1.0)])
    assert math.atan2(d[0, 0], -d[0, 2]) == pytest.approx(1.0, abs=1e-5)
    assert math.asin(d[1, 1]) == pytest.approx(0.4, abs=1e-5)


def test_fisheye_equidistant_angle_grows_with_the_radius():
    camera = panoramic("fisheye_equidistant", width=48, height=48, fisheye_fov=math.radians(180))
    r = np.array([0.0, 0.25, 0.5, 0.9])
    uv = np.stack([0.5 + 0.5 * r, np.full(4, 0.5)], axis=1)  # right of the centre
    _, d, _, valid = rays_at(camera, uv)
    assert valid.all() and np.allclose(angle_from_view_axis(d), 90 * r, atol=1e-3)
    assert (d[1:, 0] > 0).all() and np.allclose(d[:, 1], 0, atol=1e-6)  # towards the right
    _, d, _, valid = rays_at(camera, [(0.5, 0.5 + 0.5 * 0.5)])  # above the centre: up
    assert d[0, 1] > 0 and angle_from_view_axis(d)[0] == pytest.approx(45, abs=1e-3)
    _, _, _, valid = rays_at(camera, [(0.95, 0.95), (0.02, 0.5), (0.98, 0.5)])  # outside, inside, inside
    assert valid.tolist() == [0, 1, 1]


def test_fisheye_equisolid_follows_its_lens():
    lens, fov = 10.5, math.radians(180)
    camera = panoramic("fisheye_equisolid", width=48, height=32, fisheye_lens=lens, fisheye_fov=fov,
                       sensor_width=36.0, sensor_height=24.0)
    r_mm = np.array([0.0, 3.0, 8.0, 14.0])
    uv = np.stack([0.5 + r_mm / 36.0, np.full(4, 0.5)], axis=1)
    _, d, _, valid = rays_at(camera, uv)
    assert valid.all()
    assert np.allclose(angle_from_view_axis(d), np.degrees(2 * np.arcsin(r_mm / (2 * lens))), atol=1e-3)
    # Beyond the radius the field of view reaches (2 f sin(fov / 4) = 14.85 mm): no ray.
    _, _, _, valid = rays_at(camera, [(0.5 + 15.5 / 36.0, 0.5)])
    assert valid.tolist() == [0]


def test_fisheye_lens_polynomial():
    k = (0.0, -0.05, 0.0, 0.0, 0.0)  # angle = 0.05 rad per mm
    camera = panoramic("fisheye_lens_polynomial", width=36, height=24, fisheye_polynomial=k,
                       fisheye_fov=math.radians(90), sensor_width=36.0, sensor_height=24.0)
    _, d, _, valid = rays_at(camera, [(0.5 + 10 / 36.0, 0.5), (0.5, 0.5 + 6 / 24.0), (0.5 + 17 / 36.0, 0.5)])
    assert valid.tolist() == [1, 1, 0]  # 17 mm is 0.85 rad, beyond half the field of view (0.785)
    assert angle_from_view_axis(d[:2]) == pytest.approx([math.degrees(0.5), math.degrees(0.3)], abs=1e-3)
    assert d[1, 1] > 0


def test_mirror_ball_sees_behind_at_its_rim():
    camera = panoramic("mirrorball", width=32, height=32)
    _, d, _, valid = rays_at(camera, [(0.5, 0.5), (0.5 + 0.5 * math.sin(math.radians(22.5)), 0.5),
                                      (0.5, 0.5 + 0.5 * math.sqrt(0.5)), (0.95, 0.95)])
    assert valid.tolist() == [1, 1, 1, 0]
    # A ball's normal at angle a from the view reflects the view by 2a: 45 degrees right, 90 up.
    assert angle_from_view_axis(d[:3]) == pytest.approx([0, 45, 90], abs=1e-3)
    assert d[1, 0] > 0 and d[2, 1] > 0.999


def test_cubemap_face_spans_ninety_degrees():
    camera = panoramic("equiangular_cubemap_face", width=32, height=32)
    _, d, _, valid = rays_at(camera, [(0.5, 0.5), (1.0, 0.5), (0.5, 0.0), (0.75, 0.5)])
    assert valid.all()
    assert angle_from_view_axis(d) == pytest.approx([0, 45, 45, 22.5], abs=1e-3)
    assert d[1, 0] > 0 and d[2, 1] < 0


def test_central_cylindrical_maps_longitude_across_and_height_up():
    camera = panoramic("central_cylindrical", longitude_min=-1.0, longitude_max=2.0, cylinder_height_min=-0.5,
                       cylinder_height_max=1.5)
    _, d, _, valid = rays_at(camera, [(0.5, 0.25), (0.0, 1.0), (1.0, 0.0)])
    assert valid.all()
    for (u, v), got in zip([(0.5, 0.25), (0.0, 1.0), (1.0, 0.0)], d):
        lon, h = -1.0 + 3.0 * u, -0.5 + 2.0 * v
        want = np.array([math.sin(lon), h, -math.cos(lon)])
        assert np.allclose(got, want / np.linalg.norm(want), atol=1e-5)


def test_panorama_frame_places_the_frame_inside_the_image():
    # The viewport looking through a panoramic camera maps its region's edges into the camera frame: a
    # region twice the frame's size, the frame in its middle, holds the render's rays there.
    render = panoramic("fisheye_equisolid", width=24, height=16, sensor_width=30.0, sensor_height=20.0)
    region = panoramic("fisheye_equisolid", width=48, height=32, sensor_width=30.0, sensor_height=20.0,
                       panorama_frame=(-0.5, -0.5, 1.5, 1.5))
    ys, xs = np.mgrid[0:16, 0:24] + 0.5
    inner = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.5), np.full(xs.size, 0.5)], 1).astype(np.float32)
    outer = inner + np.array([12.0, 8.0, 0.0, 0.0], np.float32)
    _, d_render, _, v_render = core._core.testing.camera_rays(render, inner)
    _, d_region, _, v_region = core._core.testing.camera_rays(region, outer)
    assert np.array_equal(v_render, v_region)
    assert np.allclose(d_render[v_render > 0], d_region[v_region > 0], atol=1e-5)


def test_panoramic_shift_clipping_and_depth_of_field():
    camera = panoramic("equirectangular", shift_x=0.25, clip_start=0.5, clip_end=20.0)
    o, d, t, valid = rays_at(camera, [(0.5, 0.5)])
    assert np.allclose(d, [(1, 0, 0)], atol=1e-5)  # shifted a quarter of the frame: longitude 90 degrees
    assert np.allclose(o, 0) and t[0].tolist() == pytest.approx([0.5, 20.0])  # clipped along the ray
    # Depth of field: every ray through the lens meets the pinhole ray at the focus distance.
    camera.aperture_radius, camera.focus_distance = 0.2, 3.0
    lens = np.random.default_rng(1).random((64, 2)).astype(np.float32)
    raster = np.concatenate([np.tile([[48.0, 12.0]], (64, 1)), lens], axis=1).astype(np.float32)
    o, d, _, _ = core._core.testing.camera_rays(camera, raster)
    _, pinhole, _, _ = core._core.testing.camera_rays(camera, np.array([[48.0, 12.0, 0.5, 0.5]], np.float32))
    focus = pinhole[0] * 3.0
    to_focus = focus - o
    along = np.einsum("ij,ij->i", to_focus, d)
    assert np.allclose(o + d * along[:, None], focus, atol=1e-4)
    assert np.linalg.norm(o, axis=1).max() <= 0.2 + 1e-6 and np.linalg.norm(o, axis=1).max() > 0.1
    assert np.allclose(o @ pinhole[0], 0, atol=1e-5)  # the lens lies across the ray
    # A ray straight along the view axis (where the lens's first axis is undefined) still gets a lens.
    camera.shift_x = 0.0
    centre = np.array([[32.0, 16.0, 0.3, 0.7]], np.float32)
    o, d, _, valid = core._core.testing.camera_rays(camera, centre)
    assert valid[0] == 1 and np.isfinite(o).all() and np.isfinite(d).all() and np.linalg.norm(o) > 0.01


def test_outside_a_fisheye_is_opaque_black():
    spec = square_scene(CameraSpec(np.eye(4), width=32, height=32), half=40.0, z=-4.0)
    scene, _ = to_core(spec)
    camera = panoramic("fisheye_equidistant", width=32, height=32, fisheye_fov=math.radians(90))
    settings = core.RenderSettings()
    settings.samples, settings.transparent_background = 16, True
    image, _ = core.render(scene, camera, settings)
    ys, xs = np.mgrid[0:32, 0:32] + 0.5
    r = np.hypot(xs / 16 - 1, ys / 16 - 1)
    inside, outside = r < 0.9, r > 1.1
    assert np.allclose(image[inside, :3], LE) and np.allclose(image[inside, 3], 1.0)
    assert np.all(image[outside, :3] == 0) and np.allclose(image[outside, 3], 1.0)


@pytest.mark.parametrize("field,value", [("fisheye_fov", 0.0), ("fisheye_lens", -1.0), ("sensor_width", 0.0),
                                         ("latitude_max", math.inf)])
def test_bad_panorama_settings_are_named(field, value):
    camera = panoramic("fisheye_equisolid", **{field: value})
    with pytest.raises(ValueError, match=field.split("_")[0]):
        core._core.testing.camera_rays(camera, np.zeros((1, 4), np.float32))
