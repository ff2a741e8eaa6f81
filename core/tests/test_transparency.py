"""Transparency (Blender's Transparent BSDF, Principled Alpha, cut-outs): a fully transparent surface renders
as if absent; a tinted one tints what is behind it and the shadows it casts; a lossless mix of transparent
and white diffuse leaves a furnace's uniform radiance unchanged; alpha textures cut holes and film alpha
measures coverage; the transparent-bounce cap; the roulette modes agree; bad input is a clear error."""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings, mean_and_standard_error
from scenes import cornell_box, furnace
from scenes.spec import to_core

QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_TRIS = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
QUAD_UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)[QUAD_TRIS]
WHITE_TRANSPARENT = [{"type": "transparent", "color": (1.0, 1.0, 1.0)}]


def place(scale, z, tilt=0.0):
    """A quad scaled by `scale`, at height z in the Cornell box (tilted about x by `tilt` radians)."""
    c, s = np.cos(tilt), np.sin(tilt)
    m = np.diag([scale, scale, 1.0, 1.0])
    m = np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]]) @ m
    m[:3, 3] = (0.0, 0.0, z)
    return m


def cornell(closures=None, matrix=None, uvs=None, alpha=None, **settings):
    """The Cornell box (64 x 64), with a quad of `closures` placed by `matrix` when given, its alpha
    texture `alpha` (an (H, W, 3) float image, Closest) read through `uvs`. Returns (image, stats)."""
    scene, camera = to_core(cornell_box.build(), 64, 64)
    if closures is not None:
        texture = -1 if alpha is None else scene.add_texture(np.asarray(alpha, np.float32), srgb=False,
                                                             filter="closest")
        material = scene.add_material("surface", closures=closures, alpha_texture=texture)
        quad = scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, material, np.uint32), uvs=uvs)
        scene.add_instance(quad, matrix)
    fields = {"samples": 8, "seed": 3, "max_depth": 8, "roulette": "none", **settings}
    image, stats = core.render(scene, camera, make_settings(**fields))
    assert stats["nonfinite_samples"] == 0
    return image, stats


# Across the box at mid height, tilted: camera rays, shadow rays from the floor to the ceiling light and
# scattered rays all cross it.
ACROSS = place(0.9, 0.9, tilt=0.3)


def test_a_fully_transparent_surface_renders_as_if_absent():
    # Passing with probability 1 draws no random number: the same paths, the same image but for rounding.
    absent, _ = cornell()
    present, stats = cornell(WHITE_TRANSPARENT, ACROSS)
    assert stats["transparent_passes"] > 0 and stats["shadow_transparent_hits"] > 0
    assert np.abs(present - absent).max() <= 1e-4 * absent.max()


def facing_camera(scale, y):
    """A quad scaled by `scale` stood up at distance y from the box's centre, facing the camera (-y)."""
    return np.array([[1, 0, 0, 0], [0, 0, -1, y], [0, 1, 0, 1.0], [0, 0, 0, 1]], float) @ place(scale, 0.0)


def test_a_tinted_surface_tints_what_is_behind_it_and_its_shadows():
    tint = (1.0, 0.5, 0.25)
    absent, _ = cornell(max_depth=1)
    # Between the camera and the box, filling the view: every camera ray passes it once, and the rays
    # that reach it from the box would have escaped into the black world anyway.
    in_front, _ = cornell([{"type": "transparent", "color": tint}], facing_camera(0.5, -3.0), max_depth=1)
    assert np.allclose(in_front[..., :3], absent[..., :3] * tint, rtol=1e-5, atol=1e-7)
    # Under the ceiling light, over the whole box: direct light (max_depth 1) reaches the floor tinted,
    # by light sampling and by BSDF rays alike, as if the light itself were that colour.
    under_light, _ = cornell([{"type": "transparent", "color": tint}], place(1.0, 1.9), max_depth=1)
    floor = np.zeros(absent.shape[:2], bool)
    floor[48:] = absent[48:, :, :3].min(axis=-1) > 0.0  # the floor near the camera, lit
    assert floor.sum() > 200
    assert np.allclose(under_light[floor][:, :3], absent[floor][:, :3] * tint, rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("coverage", [0.25, 0.7])
def test_a_lossless_transparent_mix_keeps_the_furnace_uniform(coverage):
    # Inside an enclosure of uniform radiance L (emission 1, albedo 0.5: L = 2) a lossless surface
    # (white diffuse + transparent, any mix) changes nothing: every pixel sees L, whether it looks at the
    # quad, through it or past it. Tolerance: 4 standard errors of the image mean (pixels independent).
    spec = furnace.build(0.5)
    scene, camera = to_core(spec)
    mix = [{"type": "diffuse", "color": (1.0, 1.0, 1.0), "weight": (coverage,) * 3},
           {"type": "transparent", "color": (1.0, 1.0, 1.0), "weight": (1.0 - coverage,) * 3}]
    quad = scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, scene.add_material("surface", closures=mix), np.uint32))
    scene.add_instance(quad, np.array([[0.5, 0, 0, 0], [0, 0, -0.5, 0.3], [0, 0.5, 0, 0], [0, 0, 0, 1]], float))
    image, stats = core.render(scene, camera, make_settings(samples=64, seed=5, roulette="classic", max_depth=64,
                                                            max_transparent_bounces=1000))
    expected = furnace.expected_radiance(0.5)
    mean, se = mean_and_standard_error(image[..., 0])
    assert stats["transparent_passes"] > 0
    assert se < 0.005 * expected
    assert abs(mean - expected) <= 4 * se, (mean, expected, se)
    # The cap is Cycles': a path ends at the surface after max_transparent_bounces transparent passes (at
    # least one), which loses what it would have brought: darker by many standard errors.
    capped, _ = core.render(scene, camera, make_settings(samples=64, seed=5, roulette="classic", max_depth=64,
                                                         max_transparent_bounces=0))
    assert mean_and_standard_error(capped[..., 0])[0] < expected - 8 * se


def facing_quad(closures, alpha=None, alpha_filter="linear", alpha_graph=None, **settings):
    """A 20 x 20 quad at z = 0 filling the view of a camera 3 above it, lit by a sun from the camera's
    side, the world black and the film transparent; UVs 0..1 across it, its alpha texture `alpha` (or the
    shader graph of nodes `alpha_graph`)."""
    scene = core.Scene()
    texture = -1 if alpha is None else scene.add_texture(alpha, srgb=False, filter=alpha_filter)
    graph = -1 if alpha_graph is None else scene.add_graph(alpha_graph)
    material = scene.add_material("surface", closures=closures, alpha_texture=texture, alpha_graph=graph)
    scene.add_instance(scene.add_mesh(QUAD * 10, QUAD_TRIS, np.full(2, material, np.uint32), uvs=QUAD_UV),
                       np.eye(4))
    scene.add_lamp("sun", direction=(0.0, 0.0, 1.0), irradiance=(1.0, 1.0, 1.0))  # towards the sun
    camera = core.Camera()
    camera.matrix = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3.0], [0, 0, 0, 1]], float)
    camera.fov, camera.width, camera.height = 0.5, 32, 32
    fields = {"samples": 16, "seed": 8, "transparent_background": True, **settings}
    return core.render(scene, camera, make_settings(**fields))


CUTOUT = [{"type": "diffuse", "color": (0.8, 0.8, 0.8), "coverage": "alpha"},
          {"type": "transparent", "color": (1.0, 1.0, 1.0), "coverage": "inverse_alpha"}]


def test_an_alpha_texture_cuts_holes_that_film_alpha_sees():
    # Alpha 1 on the image's left half (x < 0), 0 on its right (Closest: a sharp edge at x = 0), as one
    # channel of bytes (how the add-on hands over an image's alpha). Where it is 1 the quad renders
    # exactly as an opaque one (alpha 0 or 1 draws no random numbers); through the holes the empty
    # world: black, alpha 0.
    alpha = np.zeros((2, 2, 1), np.uint8)
    alpha[:, 0] = 255
    image, stats = facing_quad(CUTOUT, alpha, "closest")
    opaque, _ = facing_quad([{"type": "diffuse", "color": (0.8, 0.8, 0.8)}])
    left, right = (slice(None), slice(0, 14)), (slice(None), slice(18, 32))
    assert opaque[left][..., :3].min() > 0.0 and (opaque[..., 3] == 1.0).all()
    assert np.array_equal(image[left], opaque[left])
    assert (image[right] == 0.0).all()
    assert stats["transparent_passes"] > 0


def test_an_alpha_graph_cuts_holes_as_the_texture_does():
    # The same cut-out from nodes: alpha = (object x < 0), so the left half is opaque and the right a hole.
    nodes = [{"op": "coordinates", "mode": "object"}, {"op": "separate", "mode": "r", "inputs": [0]},
             {"op": "constant", "value": 0.0}, {"op": "math", "mode": "less_than", "inputs": [1, 2, 2]}]
    image, stats = facing_quad(CUTOUT, alpha_graph=nodes)
    opaque, _ = facing_quad([{"type": "diffuse", "color": (0.8, 0.8, 0.8)}])
    left, right = (slice(None), slice(0, 14)), (slice(None), slice(18, 32))
    assert np.array_equal(image[left], opaque[left])
    assert (image[right] == 0.0).all() and stats["transparent_passes"] > 0


def test_film_alpha_is_one_minus_what_gets_through():
    # Alpha 0.3 everywhere: diffuse x 0.3 + transparent x 0.7, so the film's alpha is 1 - 0.7 = 0.3 in
    # expectation; each sample's is 0 or 1 - 0.7 / p, independent across pixels: the tolerance is 4
    # standard errors of the image mean.
    image, stats = facing_quad(CUTOUT, np.full((1, 1, 1), 0.3, np.float32))
    mean, se = mean_and_standard_error(image[..., 3])
    assert stats["transparent_passes"] > 0 and se < 0.01
    assert abs(mean - 0.3) <= 4 * se, (mean, se)


def test_the_transparent_bounce_cap_blocks_paths_and_shadows():
    # Ten fully transparent layers in front of the camera: with the default cap of 8 the path ends at the
    # ninth (Cycles' rule) and the camera sees black; with 16 the box. Shadow rays may pass the cap less
    # the path's passes: eight layers under the light, the floor lit through them with the default cap
    # (the camera ray passed none), dark with 7.
    scene, camera = to_core(cornell_box.build(), 32, 32)
    material = scene.add_material("surface", closures=WHITE_TRANSPARENT)
    quad = scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, material, np.uint32))
    for i in range(10):
        scene.add_instance(quad, facing_camera(0.5, -3.0 + 0.05 * i))
    blocked, _ = core.render(scene, camera, make_settings(samples=2, seed=1))
    through, _ = core.render(scene, camera, make_settings(samples=2, seed=1, max_transparent_bounces=16))
    assert blocked[..., :3].max() == 0.0
    assert through[..., :3].mean() > 0.05

    scene, camera = to_core(cornell_box.build(), 32, 32)
    quad = scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, scene.add_material("surface", closures=WHITE_TRANSPARENT),
                                                  np.uint32))
    for i in range(8):
        scene.add_instance(quad, place(1.0, 1.9 - 0.02 * i))
    floor = (slice(26, 32), slice(8, 24))
    lit, _ = core.render(scene, camera, make_settings(samples=2, seed=1, max_depth=1))
    dark, _ = core.render(scene, camera, make_settings(samples=2, seed=1, max_depth=1, max_transparent_bounces=7))
    assert lit[floor][..., :3].mean() > 0.01 and dark[floor][..., :3].max() == 0.0


def tiles(roulette, seeds=range(8)):
    closures = [{"type": "diffuse", "color": (0.7, 0.6, 0.5), "weight": (0.4,) * 3},
                {"type": "transparent", "color": (0.9, 0.9, 1.0), "weight": (0.6,) * 3}]
    return np.stack([tile_means(cornell(closures, ACROSS, samples=16, seed=100 + s, roulette=roulette,
                                        max_depth=24)[0], 8) for s in seeds])


@pytest.mark.statistical
def test_roulette_modes_agree_through_transparency():
    # Welch t per 8 x 8 tile and channel over 8 seeds each (|t| <= 5, as test_modes_agree).
    none = tiles("none")
    for mode in ("classic", "adrrs"):
        t = welch_t(none, tiles(mode))
        assert np.abs(t).max() <= 5.0, (mode, np.abs(t).max())


def test_bad_transparency_input_is_a_clear_error():
    scene = core.Scene()
    with pytest.raises(ValueError, match="coverage"):
        scene.add_material("surface", closures=[{"type": "diffuse", "coverage": "sideways"}])
    with pytest.raises(ValueError, match="alpha_texture"):
        scene.add_material("surface", closures=WHITE_TRANSPARENT, alpha_texture=-2)
    scene.add_material("surface", closures=WHITE_TRANSPARENT, alpha_texture=4)
    scene.add_instance(scene.add_mesh(QUAD, QUAD_TRIS, np.zeros(2, np.uint32)), np.eye(4))
    camera = core.Camera()
    camera.width = camera.height = 4
    with pytest.raises(ValueError, match="alpha texture 4"):
        core.render(scene, camera, make_settings(samples=1))


def data_passes(closures=None, matrix=None):
    scene, camera = to_core(cornell_box.build(), 32, 32)
    if closures is not None:
        material = scene.add_material("surface", closures=closures)
        scene.add_instance(scene.add_mesh(QUAD, QUAD_TRIS, np.full(2, material, np.uint32)), matrix)
    session = core.RenderSession(scene, camera, make_settings(samples=4, seed=2, data_passes=["depth", "normal"]))
    session.start()
    session.wait()
    return {name: session.data_pass(name) for name in ("depth", "normal")}


def test_data_passes_are_the_first_surface_at_least_half_opaque():
    # Cycles' rule (pass alpha threshold 0.5): a surface mostly transparent leaves the data passes to
    # what is behind it; one mostly opaque keeps them (its depth, wherever the sample then went). Depth
    # is the pixel centre's; the normal a mean over samples, of which those that scattered on the faint
    # surface wrote none (as in Cycles): a shorter normal, the same direction.
    absent = data_passes()
    faint = [{"type": "diffuse", "weight": (0.2,) * 3}, {"type": "transparent", "weight": (0.8,) * 3}]
    through = data_passes(faint, facing_camera(0.5, -3.0))
    assert np.allclose(through["depth"], absent["depth"])
    n, n0 = through["normal"].reshape(-1, 3), absent["normal"].reshape(-1, 3)
    one_surface = np.linalg.norm(n0, axis=1) > 0.999  # pixels whose samples all see one wall
    n, n0 = n[one_surface], n0[one_surface]
    assert one_surface.mean() > 0.5
    assert np.abs(np.cross(n, n0)).max() < 1e-5 and (np.einsum("ij,ij->i", n, n0) >= 0.0).all()
    assert np.linalg.norm(n, axis=1).mean() > 0.5 * np.linalg.norm(n0, axis=1).mean()
    solid = [{"type": "diffuse", "weight": (0.8,) * 3}, {"type": "transparent", "weight": (0.2,) * 3}]
    kept = data_passes(solid, facing_camera(0.5, -3.0))
    assert np.allclose(kept["depth"], 0.9, atol=1e-3)  # the quad stands 0.9 in front of the camera
