"""Data passes (data_passes.h) on a scene whose answers are known: a square facing the camera at distance 3
in a grey world. Depth is 3 exactly (a plane perpendicular to the view axis), Position lies on the plane,
Normal faces the camera, the albedo is the square's colour; Depth and Position are the pixel centre's;
beyond the square Depth is 1e10 (Blender's background depth), Normal 0, the albedo the world's colour.
Asking for passes must not change the image (no random numbers drawn, no path changed)."""
import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings

COLOR = (0.2, 0.4, 0.6)
WORLD = (0.5, 0.5, 0.5)
SIZE = 32


def square_scene():
    scene = core.Scene()
    scene.add_material("diffuse", albedo=COLOR, emission=(0.0, 0.0, 0.0), name="square")
    positions = np.array([[-1, -1, -3], [1, -1, -3], [1, 1, -3], [-1, 1, -3]], np.float32)
    mesh = scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.zeros(2, np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.set_background(WORLD)
    camera = core.Camera()
    camera.matrix = np.eye(4)  # at the origin, looking down -Z
    camera.fov = 1.2  # the square covers the middle of the image, the world the rest
    camera.width = camera.height = SIZE
    return scene, camera


def render(threads=0, **settings):
    scene, camera = square_scene()
    session = core.RenderSession(scene, camera, make_settings(samples=8, seed=3, max_depth=4, threads=threads,
                                                              **settings))
    session.start()
    session.wait()
    return session


def test_passes_hold_what_the_camera_rays_hit():
    session = render(data_passes=sorted(core.DATA_PASSES))
    depth = session.data_pass("depth")[..., 0]
    position = session.data_pass("position")
    normal = session.data_pass("normal")
    albedo = session.data_pass("denoising_albedo")
    assert depth.shape == (SIZE, SIZE) and position.shape == normal.shape == albedo.shape == (SIZE, SIZE, 3)
    # Pixels wholly inside the square (every sample hit it).
    inside = np.zeros((SIZE, SIZE), bool)
    inside[12:20, 12:20] = True
    np.testing.assert_allclose(depth[inside], 3.0, rtol=1e-5)
    np.testing.assert_allclose(position[inside][:, 2], -3.0, atol=1e-5)
    assert np.abs(position[inside][:, :2]).max() < 1.0
    assert np.abs(normal[inside] - [0.0, 0.0, 1.0]).max() < 1e-6
    # In camera space with z forward (Cycles' convention): a surface facing the camera points at -z.
    assert np.abs(session.data_pass("denoising_normal")[inside] - [0.0, 0.0, -1.0]).max() < 1e-6
    assert np.abs(albedo[inside] - COLOR).max() < 1e-6
    # The corners see the world only.
    corners = [(0, 0), (0, SIZE - 1), (SIZE - 1, 0), (SIZE - 1, SIZE - 1)]
    for y, x in corners:
        assert depth[y, x] == np.float32(1e10)
        assert np.all(normal[y, x] == 0.0) and np.all(position[y, x] == 0.0)
        np.testing.assert_allclose(albedo[y, x], WORLD, atol=1e-6)
    # At the square's edge the mean passes mix the two, Depth stays the centre ray's answer.
    mixed = (np.linalg.norm(normal, axis=2) > 0.05) & (np.linalg.norm(normal, axis=2) < 0.95)
    assert mixed.any()
    assert np.all((depth == np.float32(1e10)) | (np.abs(depth - 3.0) < 1e-4))
    # The centre ray: pixel (i, j) sees the square where its centre's ray does (fov 1.2 over 32 pixels).
    half = 3.0 * np.tan(0.6)  # the image plane's half width at the square's distance
    centres = (np.arange(SIZE) + 0.5) / SIZE * 2 * half - half
    covered = np.abs(centres) < 1.0
    assert np.array_equal(depth < 1e9, covered[:, None] & covered[None, :])
    np.testing.assert_allclose(position[covered][:, covered][..., 0], np.tile(centres[covered], (covered.sum(), 1)),
                               atol=1e-5)


def test_asking_for_passes_leaves_the_image_alone():
    plain = render().image()
    with_passes = render(data_passes=["depth", "normal", "denoising_albedo"]).image()
    assert np.array_equal(plain, with_passes)


def mist_reference(distance, start, depth, falloff):
    return np.clip((distance - start) / depth, 0.0, 1.0) ** falloff


@pytest.mark.parametrize("falloff", [2.0, 1.0, 0.5])
def test_mist_is_blenders_factor_of_the_distance(falloff):
    # Perspective: the distance from the camera (at the origin), not the depth; each pixel's mean over
    # its samples, compared with the pixel centre's value. Within a pixel the distance changes by at most
    # 3.6 x 0.08 (half a pixel at the square's edge), so the mean of a smooth factor differs from the centre's
    # by the second-order term: below 2e-3 here (the inverse quadratic's sqrt is the steepest, away from 0).
    start, depth = 2.0, 4.0
    session = render(data_passes=["mist"], mist_start=start, mist_depth=depth, mist_falloff=falloff)
    mist = session.data_pass("mist")[..., 0]
    half = 3.0 * np.tan(0.6)
    centres = (np.arange(SIZE) + 0.5) / SIZE * 2 * half - half
    x, y = np.meshgrid(centres, -centres)
    expected = mist_reference(np.sqrt(x * x + y * y + 9.0), start, depth, falloff)
    inside = slice(12, 20)
    assert np.abs(mist[inside, inside] - expected[inside, inside]).max() < 2e-3
    assert np.all(mist[[0, 0, -1, -1], [0, -1, 0, -1]] == 1.0)  # the world: fully in the mist


def test_mist_of_an_orthographic_camera_is_along_the_view_axis():
    scene, camera = square_scene()
    camera.projection, camera.ortho_scale = "orthographic", 1.0  # the square fills the image at depth 3
    session = core.RenderSession(scene, camera, make_settings(samples=4, data_passes=["mist"], mist_start=1.0,
                                                              mist_depth=4.0, mist_falloff=2.0))
    session.start()
    session.wait()
    np.testing.assert_allclose(session.data_pass("mist"), 0.25, rtol=1e-5)  # ((3 - 1) / 4)^2 everywhere


def test_mist_settings_are_checked():
    for field, value in (("mist_depth", -1.0), ("mist_falloff", 0.0), ("mist_start", float("nan"))):
        with pytest.raises(ValueError, match=field):
            core.RenderSession(*square_scene(), make_settings(**{field: value}))


def test_cryptomatte_ranks_what_the_camera_rays_hit():
    session = render(data_passes=["cryptomatte_object", "cryptomatte_material"])
    for name in ("cryptomatte_object", "cryptomatte_material"):
        ranked = session.data_pass(name)
        assert ranked.shape == (SIZE, SIZE, 12)
        coverage = ranked[..., 1::2]
        # Inside the square: instance 0 / material 0 on every sample; the corners: nothing (the world).
        assert np.all(ranked[12:20, 12:20, 0] == 0.0) and np.all(coverage[12:20, 12:20, 0] == 1.0)
        assert not coverage[0, 0].any()
        # At the edges the square's share; ranks sorted, and never more than all samples.
        assert np.all(np.diff(coverage, axis=2) <= 0.0) and coverage.sum(axis=2).max() <= 1.0 + 1e-6
        edge = (coverage[..., 0] > 0.0) & (coverage[..., 0] < 1.0)
        assert edge.any() and np.all(coverage[edge][:, 0] == np.round(coverage[edge][:, 0] * 8) / 8)


def test_passes_are_the_same_on_any_thread_count():
    one, two = render(threads=1, data_passes=sorted(core.DATA_PASSES)), render(threads=2,
                                                                               data_passes=sorted(core.DATA_PASSES))
    for name in core.DATA_PASSES:
        assert np.array_equal(one.data_pass(name), two.data_pass(name)), name


def test_bad_pass_names_are_clear_errors():
    with pytest.raises(ValueError, match=r"unknown pass 'Z' \(known: depth, position, normal"):
        make_settings(data_passes=["Z"])
    session = render(data_passes=["depth"])
    with pytest.raises(ValueError, match="data pass 'normal' was not enabled"):
        session.data_pass("normal")
    with pytest.raises(ValueError, match="unknown pass 'albedo'"):
        session.data_pass("albedo")
    assert make_settings(data_passes=["normal", "depth"]).data_passes == ["depth", "normal"]


def test_a_panoramic_cameras_depth_is_the_distance():
    # Cycles' Z for a panorama: the distance from the camera, not along its view axis. An equirectangular
    # camera sees the square (z = -3, half-size 1) around the frame's centre; its hit point sits at
    # distance |p|, while its depth along the axis would stay 3.
    scene, camera = square_scene()
    camera.projection, camera.panorama_type = "panoramic", "equirectangular"
    session = core.RenderSession(scene, camera, make_settings(samples=8, seed=3, max_depth=4,
                                                              data_passes=["depth", "position"]))
    session.start()
    session.wait()
    depth = session.data_pass("depth")[..., 0]
    position = session.data_pass("position")
    hit = depth < 1e9
    assert hit.sum() > 4 and hit[SIZE // 2, SIZE // 2]
    distance = np.linalg.norm(position, axis=-1)
    np.testing.assert_allclose(depth[hit], distance[hit], rtol=1e-4)
    assert (np.abs(position[hit][:, 2]) < distance[hit] - 1e-3).any()  # off the axis: distance, not 3
