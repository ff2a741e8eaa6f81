"""Bump maps (Blender's Bump node): a height ramp shades as the tilted normal its gradient gives, with
Invert, strength, the object's scale and a normal map under it; the texture's gradient against finite
differences; degenerate UVs and bad indices. Heights and normal-map colours from shader graphs (nodes
between the texture and the Bump or Normal Map): a linear height of the object coordinates, an image
through a graph against the same image as a bump texture, a constant normal-map colour."""
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core
from render_helpers import make_settings
from test_normal_map import (GLOSSY, QUAD, QUAD_TRIS, QUAD_UV, assert_render_refuses, camera, close, frame, render_quad,
                             texel_of, tilted)
from test_shader_graph import const

# The quad's UVs squeezed to [0.25, 0.75]: the bilinear interpolant of a ramp is exactly linear between
# the first and last texel centres (1/16 and 15/16 for 8 texels), so the height's gradient is constant.
# u = 0.25 + (x + 1) / 4: dP/du = (4, 0, 0), dP/dv = (0, 4, 0) on the unit-scaled quad.
INNER_UV = 0.25 + 0.5 * QUAD_UV
TEXELS = 8
DP_DU = np.array([4.0, 0.0, 0.0])
DP_DV = np.array([0.0, 4.0, 0.0])


def ramp(step, axis):
    """Height rising by `step` per texel along u ('x') or v ('y'): dh/du = 8 step (or dh/dv)."""
    h = step * np.arange(TEXELS, dtype=np.float32)
    image = np.tile(h[None, :], (2, 1)) if axis == "x" else np.tile(h[:, None], (1, 2))
    return np.repeat(image[..., None], 3, axis=2)


def step_for(degrees, distance=1.0):
    """The ramp step whose bump tilts the normal by `degrees` away from uphill: the world gradient is
    8 step / 4 = 2 step per unit, N' = normalize(N - distance 2 step e)."""
    return math.tan(math.radians(degrees)) / (2.0 * distance)


@pytest.mark.parametrize("degrees,axis,distance", [(20, "x", 1.0), (12, "y", 1.0), (25, "x", 0.3)])
def test_a_height_ramp_shades_as_the_normal_its_gradient_gives(degrees, axis, distance):
    bumped = render_quad(bump=ramp(step_for(degrees, distance), axis), uvs=INNER_UV, bump_distance=distance)
    direct = render_quad(normal=tilted(-degrees, axis))  # away from uphill
    assert np.abs(direct - render_quad()).mean() > 0.05 * direct.mean()  # the tilt shows
    assert close(bumped, direct)


def test_mirrored_uvs_turn_the_slope_with_them():
    # u running against x (dP/du = (-4, 0, 0), so dP/du . (dP/dv x N) < 0): uphill is now towards -x.
    mirrored = INNER_UV.copy()
    mirrored[..., 0] = 1.0 - mirrored[..., 0]
    assert close(render_quad(bump=ramp(step_for(20), "x"), uvs=mirrored), render_quad(normal=tilted(20, "x")))


def test_invert_and_strength():
    height = ramp(step_for(20), "x")
    # Blender's Invert is a negative distance: the ramp becomes a slope down, the normal tilts the other way.
    assert close(render_quad(bump=height, uvs=INNER_UV, bump_distance=-1.0), render_quad(normal=tilted(20, "x")))
    assert close(render_quad(bump=height, uvs=INNER_UV, bump_strength=0.0), render_quad())
    half = np.asarray(tilted(-20, "x")) + np.array([0.0, 0.0, 1.0])  # normalize(0.5 N' + 0.5 N)
    assert close(render_quad(bump=height, uvs=INNER_UV, bump_strength=0.5),
                 render_quad(normal=half / np.linalg.norm(half)))


def test_the_gradient_is_the_worlds():
    # The quad stretched twice as wide: the same height over twice the distance tilts half as much (in
    # tangent), and a normal given directly is object space (turned by the inverse transpose, diag(1/2, 1, 1)).
    stretch = np.diag([2.0, 1.0, 1.0, 1.0])
    world = np.array([-math.tan(math.radians(20)) / 2.0, 0.0, 1.0])
    world /= np.linalg.norm(world)
    direct = render_quad(normal=world * [2.0, 1.0, 1.0], matrix=stretch)
    assert close(render_quad(bump=ramp(step_for(20), "x"), uvs=INNER_UV, matrix=stretch), direct)


def test_a_bump_over_a_normal_map_bumps_the_mapped_normal():
    # Blender's chain Normal Map -> Bump's Normal: the gradient is projected along the map's normal n,
    # N' = normalize(n - distance (h_u (dP/dv x n) + h_v (n x dP/du)) / (dP/du . (dP/dv x n))).
    n = np.array(tilted(-15, "y"))
    step = step_for(20)
    rx = np.cross(DP_DV, n)  # h_v = 0: the n x dP/du term drops out
    expected = n - (rx * TEXELS * step) / DP_DU.dot(rx)
    expected /= np.linalg.norm(expected)
    chained = render_quad(texel=texel_of(n), bump=ramp(step, "x"), uvs=INNER_UV)
    assert np.abs(chained - render_quad(texel=texel_of(n))).mean() > 0.05 * chained.mean()
    assert close(chained, render_quad(normal=expected))


def test_no_gradient_no_bump():
    # A constant height, UVs that do not vary (no gradient to take), a mesh without UVs: the surface normal.
    flat = render_quad()
    assert close(render_quad(bump=np.full((4, 4, 3), 0.7, np.float32)), flat)
    assert close(render_quad(bump=ramp(0.1, "x"), uvs=np.full_like(QUAD_UV, 0.5)), flat)
    scene = core.Scene()
    scene.add_material("surface", closures=GLOSSY, bump=scene.add_texture(ramp(0.1, "x"), srgb=False))
    scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32))
    scene.add_instance(0, np.eye(4))
    image, _ = core.render(scene, camera(8, 8), make_settings(samples=1))
    assert np.isfinite(image).all()


def test_bad_bump_arguments_are_clear_errors():
    scene = core.Scene()
    with pytest.raises(ValueError, match="bump"):
        scene.add_material("surface", closures=GLOSSY, bump=-2)
    with pytest.raises(ValueError, match="bump_distance"):
        scene.add_material("surface", closures=GLOSSY, bump=0, bump_distance=float("nan"))
    scene.add_material("surface", closures=GLOSSY, bump=3)
    scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32), uvs=QUAD_UV, tangents=frame())
    scene.add_instance(0, np.eye(4))
    with pytest.raises(ValueError, match="bump texture 3"):
        core.render(scene, camera(8, 8), make_settings(samples=1))


@pytest.mark.parametrize("srgb,wrap", [(False, "repeat"), (True, "repeat"), (True, "extend"), (False, "clip")])
def test_the_texture_gradient_is_the_interpolants_derivative(srgb, wrap):
    # Central differences of the looked-up colour, at points at least 0.1 texel from a texel-centre line
    # (where the bilinear interpolant's derivative jumps): within a texel cell the interpolant is linear
    # along u and v, so only the sRGB decoding's curvature (~step^2) and float rounding (~1e-7 / step)
    # separate the two, both far below the 2e-3 relative tolerance with a 0.02-texel step.
    rng = np.random.default_rng(3)
    width, height = 5, 4
    pixels = (rng.uniform(0, 255, (height, width, 3)).astype(np.uint8) if srgb else
              rng.uniform(0, 2, (height, width, 3)).astype(np.float32))
    checked = 0
    for u, v in rng.uniform(-0.3, 1.3, (400, 2)):
        fx, fy = (u * width - 0.5) % 1.0, (v * height - 0.5) % 1.0
        if not (0.1 < fx < 0.9 and 0.1 < fy < 0.9):
            continue
        value, d_du, d_dv = (np.array(x) for x in _core.testing.texture_gradient(pixels, srgb, wrap, "linear", u, v))
        for derivative, du, dv in ((d_du, 0.02 / width, 0.0), (d_dv, 0.0, 0.02 / height)):
            ahead = np.array(_core.testing.texture_gradient(pixels, srgb, wrap, "linear", u + du, v + dv)[0])
            behind = np.array(_core.testing.texture_gradient(pixels, srgb, wrap, "linear", u - du, v - dv)[0])
            numeric = (ahead - behind) / (2.0 * (du + dv))
            scale = np.abs(numeric).max() + 0.05 * max(width, height)
            assert np.abs(derivative - numeric).max() < 2e-3 * scale, (u, v, derivative, numeric)
        checked += 1
    assert checked > 150
    value, d_du, d_dv = _core.testing.texture_gradient(pixels, srgb, wrap, "closest", 0.33, 0.61)
    assert d_du == (0.0, 0.0, 0.0) and d_dv == (0.0, 0.0, 0.0)  # piecewise constant


def differenced(a, b):
    """The same image up to a height graph's finite difference: over a step of 1e-4 of the object's
    size (2e-4 on the quad) float32 coordinates near 1 round by ~1e-7, a relative gradient error of
    ~5e-4 and a tilt error of ~0.006 degrees: mean image difference 1.1e-3 measured, where a tilt off
    by 0.05 degrees gives 9e-3. Bound 4e-3."""
    return np.abs(a - b).mean() < 4e-3 * a.mean()


def linear_height(slope, column="r", coordinates="object"):
    """A graph whose height is slope x one object (or generated) coordinate."""
    return [{"op": "coordinates", "mode": coordinates}, {"op": "separate", "mode": column, "inputs": [0]},
            const(slope), const(0.0), {"op": "math", "mode": "multiply", "inputs": [1, 2, 3]}]


@pytest.mark.parametrize("degrees,axis,uvs", [(20, "x", QUAD_UV), (-12, "y", QUAD_UV), (15, "x", None)])
def test_a_height_graph_shades_as_the_normal_its_gradient_gives(degrees, axis, uvs):
    """h = tan(a) x (object x or y): N' = normalize(N - grad h) tilts by a away from uphill; the graph's
    coordinates need no UVs."""
    slope = math.tan(math.radians(degrees))
    bumped = render_quad(bump_graph=linear_height(slope, "r" if axis == "x" else "g"), uvs=uvs)
    direct = render_quad(normal=tilted(-degrees, axis), uvs=uvs)
    assert np.abs(direct - render_quad(uvs=uvs)).mean() > 0.05 * direct.mean()
    assert differenced(bumped, direct)


def test_a_height_graph_is_differenced_in_the_worlds_units():
    """The quad stretched twice as wide in x: a height of the object x changes half as fast per world
    unit (as test_the_gradient_is_the_worlds for a texture); Generated x, (x + 1) / 2 on the quad, half
    as fast as object x; with Invert and half strength as the texture's bump."""
    stretch = np.diag([2.0, 1.0, 1.0, 1.0])
    slope = math.tan(math.radians(20))
    world = np.array([-slope / 2.0, 0.0, 1.0])
    world /= np.linalg.norm(world)
    assert differenced(render_quad(bump_graph=linear_height(slope), matrix=stretch),
                       render_quad(normal=world * [2.0, 1.0, 1.0], matrix=stretch))
    assert differenced(render_quad(bump_graph=linear_height(2 * slope, coordinates="generated")),
                       render_quad(normal=tilted(-20, "x")))
    assert differenced(render_quad(bump_graph=linear_height(slope), bump_distance=-1.0),
                       render_quad(normal=tilted(20, "x")))
    half = np.asarray(tilted(-20, "x")) + np.array([0.0, 0.0, 1.0])
    assert differenced(render_quad(bump_graph=linear_height(slope), bump_strength=0.5),
                       render_quad(normal=half / np.linalg.norm(half)))


def test_an_image_height_through_a_graph_bumps_as_the_image_itself():
    """An Image node in a graph (read at the UVs) gives the bump its texture gives directly: finite
    differences of the bilinear ramp equal its analytic gradient."""
    height = ramp(step_for(20), "x")
    image_graph = [{"op": "coordinates", "mode": "uv"}, {"op": "image", "texture": 0, "inputs": [0]},
                   {"op": "luminance", "inputs": [1]}]
    direct = render_quad(bump=height, uvs=INNER_UV)
    assert np.abs(direct - render_quad(uvs=INNER_UV)).mean() > 0.05 * direct.mean()
    assert differenced(render_quad(bump=height, bump_graph=image_graph, uvs=INNER_UV), direct)


def test_a_normal_map_colour_graph_and_a_bump_graph_over_it():
    """A graph's colour as the normal map's texel (here a constant) shades as that texel in a texture;
    a height graph over it bumps the mapped normal as a height texture does."""
    n = np.array(tilted(-15, "y"))
    colour = [const(tuple(float(x) for x in texel_of(n)))]
    mapped = render_quad(texel=texel_of(n))
    assert np.abs(mapped - render_quad()).mean() > 0.05 * mapped.mean()
    assert close(render_quad(normal_graph=colour), mapped)
    slope = 8 * step_for(20) / 4  # the ramp's world gradient (dh/du = 8 step, du/dx = 1/4)
    assert differenced(render_quad(normal_graph=colour, bump_graph=linear_height(slope)),
                       render_quad(texel=texel_of(n), bump=ramp(step_for(20), "x"), uvs=INNER_UV))


def test_a_height_graph_without_a_gradient_or_with_bad_indices():
    flat = render_quad()
    assert close(render_quad(bump_graph=[const(0.4)]), flat)
    scene = core.Scene()
    with pytest.raises(ValueError, match="not both"):
        scene.add_material("surface", closures=GLOSSY, bump=0, bump_graph=0)
    with pytest.raises(ValueError, match="bump_graph"):
        scene.add_material("surface", closures=GLOSSY, bump_graph=-3)
    assert_render_refuses("bump graph 2", bump_graph=2)
