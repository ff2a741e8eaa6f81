"""Normal maps (Blender's Normal Map node): the mapped shading normal against the same surface given that
normal directly, in tangent, object, world and Blender's flipped spaces, the tangent frame's axes and
sign, strength, and the bend that keeps a tilted shading normal from turning a surface black or letting
light through at grazing views."""
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core
from render_helpers import make_settings

# A glossy 2 x 2 quad in z = 0 (UVs along x and y), seen from above at an angle, lit by a small emitting
# quad: the highlight moves with every change of the shading normal.
QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_TRIS = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
QUAD_UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)[QUAD_TRIS]
LIGHT = np.array([[-0.3, 0.9, 1.6], [0.3, 0.9, 1.6], [0.3, 1.3, 1.9], [-0.3, 1.3, 1.9]], np.float32)
# A glossy lobe: bump shadowing leaves it alone (only light from behind the smooth surface is cut), so a
# map shades it exactly as the same normal given directly.
GLOSSY = [{"type": "glossy", "color": (0.8, 0.8, 0.8), "roughness": 0.25}]
DIFFUSE = [{"type": "diffuse", "color": (0.8, 0.8, 0.8)}]


def camera(width=48, height=48):
    c = core.Camera()
    eye, target = np.array([0.0, -2.2, 1.6]), np.array([0.0, 0.0, 0.0])
    back = (eye - target) / np.linalg.norm(eye - target)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    c.matrix = m
    c.fov = 0.9
    c.width, c.height = width, height
    return c


def frame(tangent=(1.0, 0.0, 0.0), sign=1.0):
    t = np.zeros((2, 3, 4), np.float32)
    t[..., :3] = tangent
    t[..., 3] = sign
    return t


def render_quad(normal=None, texel=None, tangents=None, strength=1.0, samples=32, closures=GLOSSY, space="tangent",
                matrix=None, uvs=QUAD_UV, bump=None, bump_graph=None, normal_graph=None, **bump_args):
    """The quad with corner normals `normal` (a constant, object space) and, with `texel`, a constant
    normal map in `space`, with `bump` (an (H, W, 3) float height image, wrap 'extend') a bump map
    (`bump_args`: add_material's bump_strength, bump_distance, normal_bend_every_lobe); placed by `matrix`
    (object to world). bump_graph, normal_graph: shader-graph nodes for the height and the normal map's
    colour instead (an image node reads texture 0, `bump`); uvs None: a mesh without UVs."""
    scene = core.Scene()
    normal_map = bump_map = -1
    if texel is not None:
        normal_map = scene.add_texture(np.tile(np.asarray(texel, np.float32), (2, 2, 1)), srgb=False)
    if bump is not None:
        bump_map = scene.add_texture(np.asarray(bump, np.float32), srgb=False, wrap="extend")
    graphs = {}
    if bump_graph is not None:
        graphs["bump_graph"], bump_map = scene.add_graph(bump_graph), -1
    if normal_graph is not None:
        graphs["normal_map_graph"] = scene.add_graph(normal_graph)
    scene.add_material("surface", closures=closures, normal_map=normal_map, normal_space=space,
                       normal_strength=strength, bump=bump_map, **graphs, **bump_args)
    scene.add_material("emission", emission=(20.0, 20.0, 20.0))
    normals = None if normal is None else np.tile(np.asarray(normal, np.float32), (2, 3, 1))
    if tangents is None and (texel is not None or normal_graph is not None):
        tangents = frame()
    elif tangents is False:  # a mesh without tangents
        tangents = None
    quad = scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32), normals=normals, uvs=uvs, tangents=tangents)
    lamp = scene.add_mesh(LIGHT, QUAD_TRIS, np.ones(2, np.uint32))
    scene.add_instance(quad, np.eye(4) if matrix is None else matrix)
    scene.add_instance(lamp, np.eye(4))
    image, _ = core.render(scene, camera(), make_settings(samples=samples, seed=4, max_depth=3))
    return image[..., :3].astype(np.float64)


def assert_render_refuses(match, **material):
    """A quad whose material refers to what the scene lacks (add_material accepts the index; the render,
    which compiles the scene, refuses it with a ValueError matching `match`)."""
    scene = core.Scene()
    scene.add_material("surface", closures=GLOSSY, **material)
    scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32))
    scene.add_instance(0, np.eye(4))
    with pytest.raises(ValueError, match=match):
        core.render(scene, camera(8, 8), make_settings(samples=1))


def texel_of(n):
    n = np.asarray(n, np.float64) / np.linalg.norm(n)
    return tuple((n + 1.0) / 2.0)


def tilted(degrees, axis):
    a = math.radians(degrees)
    return (math.sin(a), 0.0, math.cos(a)) if axis == "x" else (0.0, math.sin(a), math.cos(a))


def close(a, b):
    """The same random numbers and the same shading normal up to float rounding: the same image, but for
    the rare sample that rounding sends the other way at a lobe or light boundary."""
    return np.abs(a - b).mean() < 1e-3 * a.mean() and np.mean(np.abs(a - b) > 1e-3 * a.mean()) < 0.01


@pytest.mark.parametrize("degrees,axis", [(20, "x"), (-15, "y"), (10, "y")])
def test_a_constant_map_shades_as_that_normal(degrees, axis):
    n = tilted(degrees, axis)
    direct = render_quad(normal=n)
    mapped = render_quad(texel=texel_of((n[0], n[1], n[2])))
    assert direct.mean() > 1e-3 and np.abs(direct - render_quad()).mean() > 0.05 * direct.mean()  # it shows
    assert close(mapped, direct)


def test_the_tangent_frame_follows_the_tangent_and_the_sign():
    # Texel "towards +B": B = sign N x T. T = +y, sign +1: B = z x y = -x; sign -1: +x.
    towards_b = texel_of((0.0, math.sin(0.3), math.cos(0.3)))
    assert close(render_quad(texel=towards_b, tangents=frame((0.0, 1.0, 0.0), 1.0)),
                 render_quad(normal=(-math.sin(0.3), 0.0, math.cos(0.3))))
    assert close(render_quad(texel=towards_b, tangents=frame((0.0, 1.0, 0.0), -1.0)),
                 render_quad(normal=(math.sin(0.3), 0.0, math.cos(0.3))))


# The square quad turned a quarter about z is the same surface; its object axes are not the world's.
QUARTER_TURN = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], np.float64)


def test_object_and_world_space_maps_are_normals_in_those_spaces():
    # A world normal whose highlight the camera sees, and the same normal in the turned quad's object space.
    world = np.array(tilted(-15, "y"))
    n = QUARTER_TURN[:3, :3].T @ world
    direct = render_quad(normal=n, matrix=QUARTER_TURN)  # a normal given directly is object space
    assert close(direct, render_quad(normal=world))
    assert np.abs(direct - render_quad(normal=n)).mean() > 0.05 * direct.mean()  # the turn shows
    # Object space turns with the object, world space does not.
    assert close(render_quad(texel=texel_of(n), space="object", matrix=QUARTER_TURN), direct)
    assert close(render_quad(texel=texel_of(world), space="world", matrix=QUARTER_TURN), direct)
    assert close(render_quad(texel=texel_of(world), space="world"), direct)
    # Blender's variants read 2t - 1 with y and z negated.
    assert close(render_quad(texel=texel_of(n * [1, -1, -1]), space="blender_object", matrix=QUARTER_TURN), direct)
    assert close(render_quad(texel=texel_of(world * [1, -1, -1]), space="blender_world"), direct)
    # A tangent-space map needs the mesh's tangents, the others only its UVs.
    assert close(render_quad(texel=texel_of(world), tangents=False), render_quad())
    assert close(render_quad(texel=texel_of(world), space="world", tangents=False), direct)


def test_an_unknown_space_is_a_clear_error():
    with pytest.raises(ValueError, match="normal_space"):
        core.Scene().add_material("surface", closures=DIFFUSE, normal_space="screen")


def test_strength_blends_with_the_surface_normal():
    n = tilted(30, "x")
    flat = render_quad()
    assert close(render_quad(texel=texel_of(n), strength=0.0), flat)
    half = np.asarray(n) + (np.array([0.0, 0.0, 1.0]))  # N + (n - N) * 0.5, normalised
    assert close(render_quad(texel=texel_of(n), strength=0.5), render_quad(normal=half / np.linalg.norm(half)))


def test_bump_shadowing_dims_diffuse_light_grazing_the_smooth_surface():
    # A diffuse quad mapped to tilt 40 degrees away from the lamp's side: Cycles 4+'s term (GGX shadowing
    # as rough as the tilt, at the smooth normal's cosine) dims it below the same normal given directly,
    # never above; with the lamp's light arriving at 30-60 degrees from the smooth normal, by a few percent.
    n = tilted(-40, "y")
    direct = render_quad(normal=n, closures=DIFFUSE, samples=64)
    mapped = render_quad(texel=texel_of(n), closures=DIFFUSE, samples=64)
    lit = direct.sum(axis=2) > 1e-3 * direct.mean()
    ratio = mapped[lit].sum() / direct[lit].sum()
    assert 0.85 < ratio < 0.995, ratio
    assert (mapped[lit] <= direct[lit] * (1 + 1e-4) + 1e-6).mean() > 0.99  # the same paths, each dimmed


def test_a_map_without_tangents_or_uvs_is_the_surface_normal():
    scene = core.Scene()
    with pytest.raises(ValueError, match="tangents"):
        scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32), tangents=frame())
    with pytest.raises(ValueError, match="normal_map"):
        scene.add_material("surface", closures=GLOSSY, normal_map=-2)
    assert_render_refuses("normal map texture 3", normal_map=3)


@pytest.mark.parametrize("seed", range(4))
def test_bent_normals_reflect_above_the_surface(seed):
    rng = np.random.default_rng(seed)
    ng = np.array([0.0, 0.0, 1.0])
    for _ in range(200):
        wo = rng.normal(size=3)
        wo[2] = abs(wo[2]) * rng.uniform(0.01, 1.0)  # from grazing to steep views
        wo /= np.linalg.norm(wo)
        n = rng.normal(size=3)
        n[2] = abs(n[2]) + 0.05
        n /= np.linalg.norm(n)
        bent = np.array(_core.testing.valid_shading_normal(tuple(ng), tuple(wo), tuple(n)))
        mirror = 2.0 * wo.dot(bent) * bent - wo
        margin = min(0.01, 0.9 * wo[2])
        assert mirror[2] >= margin - 1e-3  # the closed form's float rounding near grazing views
        assert abs(np.linalg.norm(bent) - 1.0) < 1e-5
        if (2.0 * wo.dot(n) * n - wo)[2] >= margin:
            assert np.allclose(bent, n, atol=1e-6)  # a usable normal is kept as it is
        else:  # bent no further than needed: between n and ng, just at the margin
            assert np.cross(np.cross(n, ng), bent).dot(ng - n) >= -1e-4 or np.allclose(bent, ng, atol=1e-4)
            assert mirror[2] < margin + 0.02


def test_the_legacy_bend_stays_in_the_plane_and_agrees_where_one_root_is_valid():
    # Cycles 3.x's choice between the two roots: a unit normal in the plane of n and ng, the same as the
    # modern choice for most views (where the other root is invalid or sinks the mirror direction).
    rng = np.random.default_rng(9)
    ng = np.array([0.0, 0.0, 1.0])
    same = 0
    for _ in range(400):
        wo = rng.normal(size=3)
        wo[2] = abs(wo[2]) * rng.uniform(0.05, 1.0)
        wo /= np.linalg.norm(wo)
        n = rng.normal(size=3)
        n[2] = abs(n[2]) + 0.05
        n /= np.linalg.norm(n)
        legacy = np.array(_core.testing.valid_shading_normal(tuple(ng), tuple(wo), tuple(n), legacy=True))
        modern = np.array(_core.testing.valid_shading_normal(tuple(ng), tuple(wo), tuple(n)))
        assert abs(np.linalg.norm(legacy) - 1.0) < 1e-5 and abs(np.dot(np.cross(n, ng), legacy)) < 1e-4
        same += np.allclose(legacy, modern, atol=1e-4)
    assert same > 300


def test_a_steep_map_at_a_grazing_view_stays_lit():
    # Tilted 70 degrees away from a low camera: unbent, most of the quad's pixels see the BSDF from
    # below its shading hemisphere and turn black; bent, it reflects like a surface.
    mapped = render_quad(texel=texel_of(tilted(70, "y")), samples=16)
    lit = (mapped.sum(axis=2) > 1e-4).mean()
    assert lit > 0.4, lit
