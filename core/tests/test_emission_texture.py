"""Textured emission (an Image Texture on an Emission colour): seen directly it is the texture times the
emission; as a light it lights a room as the same emitter cut into constant-coloured pieces does (light
sampling picks triangles by a fixed estimate of their textured power, MIS weighs BSDF rays by the same);
bad indices are clear errors."""
import numpy as np
import pytest

import adrrs_core as core
from adrrs_core.metrics import tile_means, welch_t
from render_helpers import make_settings

FLOOR = np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], np.float32)
TRIS = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
# The lamp: a 1 x 1 quad facing down at height 1.5, texture coordinates u along x, v along y.
LAMP = np.array([[-0.5, -0.5, 1.5], [-0.5, 0.5, 1.5], [0.5, 0.5, 1.5], [0.5, -0.5, 1.5]], np.float32)
LAMP_UV = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], np.float32)[TRIS]
# Two texels along u: bright warm on the left (x < 0), dim blue on the right.
TEXELS = np.array([[[4.0, 3.0, 1.0], [0.2, 0.3, 1.5]]], np.float32)
EMISSION = (2.0, 2.0, 2.0)


def camera(eye, target, size=32, fov=0.9):
    c = core.Camera()
    back = np.asarray(eye, float) - np.asarray(target, float)
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 1.0, 0.0] if abs(back[2]) > 0.9 else [0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    c.matrix, c.fov, c.width, c.height = m, fov, size, size
    return c


# The same two colours from a shader graph of the lamp's object-space x: warm where x < 0, else blue.
HALVES = [{"op": "coordinates", "mode": "object"}, {"op": "separate", "mode": "r", "inputs": [0]},
          {"op": "constant", "value": 0.0}, {"op": "math", "mode": "less_than", "inputs": [1, 2, 2]},
          {"op": "constant", "value": tuple(map(float, TEXELS[0, 1]))},
          {"op": "constant", "value": tuple(map(float, TEXELS[0, 0]))}, {"op": "mix", "inputs": [3, 4, 5]}]


def room(textured=True):
    """A grey floor lit by the lamp: with the texture (textured=True, or "graph": the same from nodes), or
    as two half lamps of the texels' colours."""
    scene = core.Scene()
    scene.add_material("surface", closures=[{"type": "diffuse", "color": (0.7, 0.7, 0.7)}])
    scene.add_instance(scene.add_mesh(FLOOR, TRIS, np.zeros(2, np.uint32)), np.eye(4))
    if textured:
        source = ({"emission_graph": scene.add_graph(HALVES)} if textured == "graph" else
                  {"emission_texture": scene.add_texture(TEXELS, filter="closest")})
        lamp = scene.add_material("emission", emission=EMISSION, **source)
        scene.add_instance(scene.add_mesh(LAMP, TRIS, np.full(2, lamp, np.uint32), uvs=LAMP_UV), np.eye(4))
        return scene
    for half, texel in ((LAMP * [0.5, 1, 1] - [0.25, 0, 0], TEXELS[0, 0]), (LAMP * [0.5, 1, 1] + [0.25, 0, 0],
                                                                           TEXELS[0, 1])):
        lamp = scene.add_material("emission", emission=tuple(np.asarray(EMISSION) * texel))
        scene.add_instance(scene.add_mesh(half.astype(np.float32), TRIS, np.full(2, lamp, np.uint32)), np.eye(4))
    return scene


@pytest.mark.parametrize("source", [True, "graph"], ids=["texture", "graph"])
def test_seen_directly_it_is_the_texture_times_the_emission(source):
    image, _ = core.render(room(source), camera((0.0, 0.0, 0.2), (0.0, 0.0, 1.5), fov=0.4), make_settings(samples=4))
    # Looking up, the image's left is the lamp's +x half (the dim texel); away from the texel edge at x = 0.
    left, right = image[:, 2:12, :3], image[:, 20:30, :3]
    assert np.allclose(left, np.asarray(EMISSION) * TEXELS[0, 1], rtol=1e-5)
    assert np.allclose(right, np.asarray(EMISSION) * TEXELS[0, 0], rtol=1e-5)


@pytest.mark.parametrize("roulette,source", [("classic", True), ("adrrs", True), ("classic", "graph")])
def test_it_lights_a_room_as_the_same_light_in_constant_pieces(roulette, source):
    # Welch t per 8 x 8 tile and channel over 6 seeds each (|t| <= 5, as test_modes_agree): the two
    # scenes have the same radiance everywhere; only how light sampling picks points differs.
    view = camera((0.0, -3.0, 2.0), (0.0, 0.0, 0.3))

    def tiles(textured):
        return np.stack([tile_means(core.render(room(textured), view, make_settings(
            samples=16, seed=50 + s, roulette=roulette, max_depth=4))[0], 8) for s in range(6)])
    textured, pieces = tiles(source), tiles(False)
    t = welch_t(textured, pieces)
    assert np.abs(t).max() <= 5.0, np.abs(t).max()
    assert textured[..., 2].mean() > 0.05 and abs(textured.mean() / pieces.mean() - 1.0) < 0.05


def test_a_bad_emission_texture_is_a_clear_error():
    scene = core.Scene()
    with pytest.raises(ValueError, match="emission_texture"):
        scene.add_material("emission", emission=EMISSION, emission_texture=-2)
    scene.add_material("emission", emission=EMISSION, emission_texture=2)
    scene.add_instance(scene.add_mesh(LAMP, TRIS, np.zeros(2, np.uint32), uvs=LAMP_UV), np.eye(4))
    with pytest.raises(ValueError, match="emission texture 2"):
        core.render(scene, camera((0, 0, 0), (0, 0, 1.5)), make_settings(samples=1))
