"""Image textures on the albedo (core/src/texture.h): a quad under a uniform white sky, seen straight on
by an orthographic camera with one scattering, shows albedo(uv) x sky exactly (the sky is unoccluded), so
each pixel is the texture averaged over the pixel's footprint. Checked against an independent numpy
evaluation of Blender's conventions: texel centres at (i + 0.5) / W, v = 0 at the bottom row, bilinear,
Repeat / Extend / Clip, sRGB bytes filtered as encoded values and then decoded (as Cycles does)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings

W, H = 16, 8  # image pixels; the quad fills the view


def render_textured(pixels, uv_range=(0.0, 1.0), samples=64, udim=None, **texture):
    """udim: (number, pixels, srgb) tiles instead of pixels, and uv_range then ((u0, v0), (u1, v1))."""
    scene = core.Scene()
    tex = scene.add_udim_texture(udim, **texture) if udim else scene.add_texture(pixels, **texture)
    mat = scene.add_material("diffuse", albedo=(1.0, 1.0, 1.0), albedo_texture=tex)
    (ulo, vlo), (uhi, vhi) = uv_range if udim else ((uv_range[0],) * 2, (uv_range[1],) * 2)
    pos = np.array([[-1, -0.5, 0], [1, -0.5, 0], [1, 0.5, 0], [-1, 0.5, 0]], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    uv_corner = np.array([[ulo, vlo], [uhi, vlo], [uhi, vhi], [ulo, vhi]], np.float32)
    uvs = uv_corner[tris]
    mesh = scene.add_mesh(pos, tris, np.array([mat, mat], np.uint32), uvs=uvs)
    scene.add_instance(mesh, np.eye(4))
    scene.set_background((1.0, 1.0, 1.0))
    camera = core.Camera()
    camera.projection = "orthographic"
    camera.ortho_scale = 2.0
    camera.matrix = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]], float)
    camera.width, camera.height = W, H
    image, stats = core.render(scene, camera, make_settings(samples=samples, max_depth=1, seed=2))
    assert stats["nonfinite_samples"] == 0
    return image[..., :3]


def srgb_decode(b):
    c = b / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def reference(texels, uv_range, wrap, filter, k=32, decode=None):
    """Per-pixel mean of the texture over each pixel's footprint (k x k points), rows top to bottom."""
    th, tw = texels.shape[:2]
    lo, hi = uv_range
    xs = (np.arange(W * k) + 0.5) / (W * k)
    ys = (np.arange(H * k) + 0.5) / (H * k)
    u = lo + (hi - lo) * xs[None, :].repeat(H * k, 0)
    v = lo + (hi - lo) * (1.0 - ys)[:, None].repeat(W * k, 1)  # image row 0 is the top: v = hi

    def fetch(ix, iy):
        if wrap == "repeat":
            ix, iy = ix % tw, iy % th
            return texels[iy, ix]
        if wrap == "mirror":  # every other copy flipped, the edge texel twice at each seam
            mx, my = ix % (2 * tw), iy % (2 * th)
            return texels[np.where(my < th, my, 2 * th - 1 - my), np.where(mx < tw, mx, 2 * tw - 1 - mx)]
        if wrap == "extend":
            return texels[np.clip(iy, 0, th - 1), np.clip(ix, 0, tw - 1)]
        inside = (ix >= 0) & (ix < tw) & (iy >= 0) & (iy < th)
        return np.where(inside[..., None], texels[np.clip(iy, 0, th - 1), np.clip(ix, 0, tw - 1)], 0.0)

    if wrap == "repeat":
        u, v = u - np.floor(u), v - np.floor(v)
    x, y = u * tw, v * th
    if filter == "closest":
        value = fetch(np.floor(x).astype(int), np.floor(y).astype(int))
    elif filter == "cubic":  # the uniform cubic B-spline over the 4 x 4 texels around the point
        fx, fy = x - 0.5, y - 0.5
        x0, y0 = np.floor(fx), np.floor(fy)
        tx, ty = fx - x0, fy - y0

        def weights(t):
            return [(1 - t) ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6, (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6,
                    t ** 3 / 6]
        wx, wy = weights(tx), weights(ty)
        ix, iy = x0.astype(int) - 1, y0.astype(int) - 1
        value = sum(fetch(ix + i, iy + j) * (wx[i] * wy[j])[..., None] for i in range(4) for j in range(4))
    else:
        fx, fy = x - 0.5, y - 0.5
        x0, y0 = np.floor(fx), np.floor(fy)
        tx, ty = (fx - x0)[..., None], (fy - y0)[..., None]
        ix, iy = x0.astype(int), y0.astype(int)
        value = (fetch(ix, iy) * (1 - tx) * (1 - ty) + fetch(ix + 1, iy) * tx * (1 - ty) +
                 fetch(ix, iy + 1) * (1 - tx) * ty + fetch(ix + 1, iy + 1) * tx * ty)
    if decode is not None:
        value = decode(value)
    per_pixel = value.reshape(H, k, W, k, 3)
    return per_pixel.mean(axis=(1, 3)), per_pixel.std(axis=(1, 3))


def check(image, texels, uv_range, wrap, filter, samples=64, decode=None):
    mean, spread = reference(texels, uv_range, wrap, filter, decode=decode)
    # The only noise: where in its pixel each sample lands (std of the footprint / sqrt(samples)).
    tol = 4.5 * spread / math.sqrt(samples) + 2e-5
    assert np.all(np.abs(image - mean) <= tol), f"max error {np.abs(image - mean).max():.4g}"


@pytest.fixture
def bytes_texture(rng):
    return rng.integers(0, 256, size=(4, 8, 3), dtype=np.uint8)  # rows bottom to top


def test_closest_texels_land_on_their_pixels_with_srgb_decoding(bytes_texture):
    # 8 x 4 texels on 16 x 8 pixels: every pixel lies inside one texel.
    image = render_textured(bytes_texture, filter="closest")
    texels = srgb_decode(bytes_texture.astype(np.float64))
    expected = np.repeat(np.repeat(texels[::-1], 2, axis=0), 2, axis=1)  # bottom row last in the image
    assert np.allclose(image, expected, rtol=1e-5, atol=1e-6)


def test_non_color_bytes_are_linear(bytes_texture):
    image = render_textured(bytes_texture, filter="closest", srgb=False)
    expected = np.repeat(np.repeat(bytes_texture[::-1] / 255.0, 2, axis=0), 2, axis=1)
    assert np.allclose(image, expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("wrap", ["repeat", "extend", "clip"])
def test_bilinear_and_wrap_modes(rng, wrap):
    texels = rng.random((5, 7, 3), dtype=np.float32) * 2.0  # float texels: linear, HDR allowed
    image = render_textured(texels, uv_range=(-0.6, 1.7), wrap=wrap)
    # An albedo above 1 reflects more than it receives: textures are not clamped by the core; the
    # add-on clamps colours. Here the check is just the lookup.
    check(image, texels.astype(np.float64), (-0.6, 1.7), wrap, "linear")


def test_mirror_extension(rng):
    texels = rng.random((5, 7, 3), dtype=np.float32)
    image = render_textured(texels, uv_range=(-1.3, 2.2), wrap="mirror")
    check(image, texels.astype(np.float64), (-1.3, 2.2), "mirror", "linear")
    closest = render_textured(texels, uv_range=(-1.3, 2.2), wrap="mirror", filter="closest")
    check(closest, texels.astype(np.float64), (-1.3, 2.2), "mirror", "closest")


@pytest.mark.parametrize("wrap", ["repeat", "extend", "clip", "mirror"])
def test_cubic_is_the_b_spline(rng, wrap):
    texels = rng.random((5, 7, 3), dtype=np.float32) * 2.0
    image = render_textured(texels, uv_range=(-0.6, 1.7), wrap=wrap, filter="cubic")
    check(image, texels.astype(np.float64), (-0.6, 1.7), wrap, "cubic")
    # Not bilinear: the spline smooths (its weights never reach 1 on a texel centre).
    bilinear, _ = reference(texels.astype(np.float64), (-0.6, 1.7), wrap, "linear")
    assert np.abs(image - bilinear).max() > 0.05


def test_cubic_gradient_is_the_splines_derivative(rng):
    texels = rng.random((5, 7, 3), dtype=np.float32)
    def at(u, v):
        return [np.array(x) for x in core._core.testing.texture_gradient(texels, False, "repeat", "cubic", u, v)]
    u, v, h = 0.37, 0.61, 1e-3
    _, du, dv = at(u, v)
    assert np.allclose(du, (at(u + h, v)[0] - at(u - h, v)[0]) / (2 * h), rtol=1e-2, atol=1e-3)
    assert np.allclose(dv, (at(u, v + h)[0] - at(u, v - h)[0]) / (2 * h), rtol=1e-2, atol=1e-3)


def test_srgb_bytes_are_filtered_encoded_then_decoded(bytes_texture):
    image = render_textured(bytes_texture, uv_range=(0.1, 2.3))
    check(image, bytes_texture / 255.0, (0.1, 2.3), "repeat", "linear", decode=lambda c: srgb_decode(c * 255.0))
    # Decoding before filtering would be measurably brighter here (the decoding curve is convex).
    linear_first, _ = reference(srgb_decode(bytes_texture.astype(np.float64)), (0.1, 2.3), "repeat", "linear")
    assert image.mean() < linear_first.mean() * 0.99


def test_nonfinite_texels_are_black_not_nan():
    texels = np.ones((2, 2, 3), np.float32)
    texels[0, 0] = np.nan
    texels[1, 1] = np.inf
    image = render_textured(texels, filter="closest")
    assert np.isfinite(image).all()


def test_bad_textures_are_clear_errors():
    scene = core.Scene()
    with pytest.raises(ValueError, match=r"pixels: expected an \(H, W, 3\)"):
        scene.add_texture(np.zeros((4, 4), np.uint8))
    with pytest.raises(ValueError, match="uint8 or float32"):
        scene.add_texture(np.zeros((4, 4, 3), np.float64))
    with pytest.raises(ValueError, match="wrap: unknown value 'wobble'"):
        scene.add_texture(np.zeros((4, 4, 3), np.uint8), wrap="wobble")
    with pytest.raises(ValueError, match="filter: unknown value 'sinc'"):
        scene.add_texture(np.zeros((4, 4, 3), np.uint8), filter="sinc")
    scene.add_material("diffuse", albedo_texture=3)
    with pytest.raises(ValueError, match="uses texture 3 but the scene has 0 textures"):
        scene.commit()


def test_udim_tiles_are_picked_as_cycles_picks_them():
    # u in [-1, 3], v in [0, 2] over 16 x 8 pixels: 0.25 UV per pixel, so no pixel straddles a tile edge.
    colours = {1001: (1.0, 0.0, 0.0), 1002: (0.0, 0.0, 1.0), 1012: (0.0, 1.0, 0.0)}
    tiles = [(n, np.full((2, 3, 3), c, np.float32), False) for n, c in colours.items()]
    image = render_textured(None, uv_range=((-1.0, 0.0), (3.0, 2.0)), udim=tiles, filter="closest")
    expected = np.empty((H, W, 3))
    for row in range(H):
        for col in range(W):
            u, v = -1.0 + 0.25 * (col + 0.5), 2.0 - 0.25 * (row + 0.5)
            tu, tv = int(u), int(v)  # truncation: u in (-1, 0) reads the first column of tiles
            expected[row, col] = colours.get(1001 + tu + 10 * tv, (1.0, 0.0, 1.0)) if u > -1 else (1, 0, 1)
    assert np.allclose(image, expected, rtol=1e-5, atol=1e-6)


def test_udim_tile_lookups_wrap_inside_their_tile(bytes_texture):
    # One tile: the UDIM texture on [0, 1]^2 equals the plain texture.
    plain = render_textured(bytes_texture, uv_range=(0.1, 0.9))
    tiled = render_textured(None, uv_range=((0.1, 0.1), (0.9, 0.9)), udim=[(1001, bytes_texture, True)])
    assert np.array_equal(plain, tiled)


def test_bad_udim_tiles_are_clear_errors():
    scene = core.Scene()
    tile = np.zeros((2, 2, 3), np.uint8)
    with pytest.raises(ValueError, match="no tiles"):
        scene.add_udim_texture([])
    with pytest.raises(ValueError, match="tile number 1000 is outside 1001..1999"):
        scene.add_udim_texture([(1000, tile, True)])
    with pytest.raises(ValueError, match="tile 1001 given twice"):
        scene.add_udim_texture([(1001, tile, True), (1001, tile, True)])
    with pytest.raises(ValueError, match=r"\(number, pixels, srgb\)"):
        scene.add_udim_texture([(1001, tile)])
