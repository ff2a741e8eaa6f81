"""Light passes (data_passes.h, LightSplit): each sample's radiance split by the kind of lobe (diffuse,
glossy, transmission) the light left the first hit by, after one bounce (direct) or more (indirect), plus
the emitters and the world the camera sees directly; Direct and Indirect are stored over their Color pass
as Cycles stores them.

- The parts add up to the image: Emission + Environment + sum over kinds of Color x (Direct + Indirect)
  equals Combined up to float rounding, in every roulette mode, with guiding and splitting, on every bench
  scene (the split is exact per sample, not only in expectation).
- Known answers: the furnace (an enclosure emitting Le with albedo a; scenes/furnace.py), a diffuse square
  and a smooth glass square lit only by a grey world. Means are compared within 4 standard errors of the
  image mean (pixels as independent estimates) and the error must itself be small.
"""
import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings, mean_and_standard_error
from scenes import cornell_box, furnace, glossy_cornell, two_rooms
from scenes.spec import to_core

KINDS = ("diffuse", "glossy", "transmission")
LIGHT = sorted([f"{k}_{part}" for k in KINDS for part in ("direct", "indirect", "color")] + ["emission", "environment"])
WORLD = 0.5


def render(scene, camera, samples=16, **settings):
    settings = {"seed": 4, "max_depth": 8, **settings}
    session = core.RenderSession(scene, camera, make_settings(samples=samples, data_passes=LIGHT, **settings))
    session.start()
    session.wait()
    return session, {name: session.data_pass(name).astype(np.float64) for name in LIGHT}


def recombined(p, environment=True):
    total = p["emission"] + (p["environment"] if environment else 0.0)
    for k in KINDS:
        total = total + p[f"{k}_color"] * (p[f"{k}_direct"] + p[f"{k}_indirect"])
    return total


def square(closure):
    """A 2 x 2 square at distance 3 facing the camera, in a grey world (nothing else)."""
    scene = core.Scene()
    scene.add_material("surface", closures=[closure], name="square")
    positions = np.array([[-1, -1, -3], [1, -1, -3], [1, 1, -3], [-1, 1, -3]], np.float32)
    mesh = scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.zeros(2, np.uint32))
    scene.add_instance(mesh, np.eye(4))
    scene.set_background((WORLD,) * 3)
    camera = core.Camera()
    camera.matrix = np.eye(4)
    camera.fov = 1.2
    camera.width = camera.height = 24
    return scene, camera


SCENES = {
    "cornell_box": lambda: to_core(cornell_box.build(24, 24)),
    "glossy_cornell": lambda: to_core(glossy_cornell.build(24, 24)),
    "two_rooms": lambda: to_core(two_rooms.build(32, 24)),
    "glass_in_a_world": lambda: square({"type": "glass", "color": (1.0, 0.9, 0.8), "roughness": 0.2, "ior": 1.5}),
    "transparent_in_a_box": lambda: half_transparent_box(),
}


def half_transparent_box():
    """The Cornell box with a tilted quad across it, diffuse x 0.4 + tinted transparent x 0.6: camera
    rays pass it (the light passes then hold what lies behind, times its tint) or scatter on it."""
    scene, camera = to_core(cornell_box.build(24, 24))
    closures = [{"type": "diffuse", "color": (0.7, 0.6, 0.5), "weight": (0.4,) * 3},
                {"type": "transparent", "color": (0.9, 0.8, 1.0), "weight": (0.6,) * 3}]
    quad = scene.add_mesh(np.array([[-0.9, -0.9, 0.9], [0.9, -0.9, 0.6], [0.9, 0.9, 1.2], [-0.9, 0.9, 1.5]],
                                   np.float32), np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
                          np.full(2, scene.add_material("surface", closures=closures), np.uint32))
    scene.add_instance(quad, np.eye(4))
    return scene, camera
MODES = {"classic": {}, "adrrs": {"roulette": "adrrs"}, "ears": {"roulette": "ears"},
         "adrrs+guiding": {"roulette": "adrrs", "guiding": True}}


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_parts_add_up_to_the_image(name, mode):
    session, p = render(*SCENES[name](), samples=24, **MODES[mode])
    image = session.image()[..., :3].astype(np.float64)
    assert np.abs(recombined(p) - image).max() <= 1e-5 * image.max() + 1e-6
    if mode != "classic" and name != "glass_in_a_world":  # (there every path leaves after the first hit)
        stats = session.stats()
        assert stats["adrrs"]["decisions"] > 0 or stats["guided_samples"] > 0  # the learned paths were taken


@pytest.mark.statistical
def test_the_furnace_is_analytic():
    # Every wall emits Le = 1 with albedo a = 0.5, at most D = 5 scatterings, no roulette: the camera sees
    # Le (Emission), the colour is a, one bounce brings a Le (Direct = Le over the colour), the bounces
    # after it a^2 Le (1 - a^(D-1)) / (1 - a) (Indirect = that over a), and nothing is glossy.
    a, depth = 0.5, 5
    session, p = render(*to_core(furnace.build(a)), samples=32, roulette="none", max_depth=depth)
    assert np.all(p["emission"] == 1.0) and np.all(p["diffuse_color"] == a) and np.all(p["environment"] == 0.0)
    direct, indirect = 1.0, a * (1 - a ** (depth - 1)) / (1 - a)
    for name, expected in (("diffuse_direct", direct), ("diffuse_indirect", indirect)):
        mean, se = mean_and_standard_error(p[name][..., 0])
        assert se < 0.01 * expected and abs(mean - expected) <= 4 * se, (name, mean, expected, se)
    for k in ("glossy", "transmission"):
        assert not p[f"{k}_color"].any() and not p[f"{k}_direct"].any() and not p[f"{k}_indirect"].any()


def inside(values):
    return values[8:16, 8:16].reshape(-1, values.shape[2])


def test_a_square_in_a_world_is_lit_directly():
    # A diffuse square under a uniform world of radiance 0.5 sees the world over its whole hemisphere:
    # Direct = 0.5, nothing indirect; the corners see the world itself.
    colour = (0.2, 0.4, 0.6)
    session, p = render(*square({"type": "diffuse", "color": colour}), samples=64)
    np.testing.assert_allclose(inside(p["diffuse_color"]), np.tile(colour, (64, 1)), rtol=1e-6)
    mean, se = mean_and_standard_error(inside(p["diffuse_direct"]))
    assert se < 0.005 and abs(mean - WORLD) <= 4 * se, (mean, se)
    assert not p["diffuse_indirect"].any() and not p["emission"].any()
    assert np.all(p["environment"][0, 0] == WORLD)
    # Transparent film: the world is not in the image, but Environment still holds it (Cycles' rule,
    # for compositing it back), and the other parts still add up.
    session, p = render(*square({"type": "diffuse", "color": colour}), samples=4, transparent_background=True)
    assert np.all(p["environment"][0, 0] == WORLD) and np.all(session.image()[0, 0, :3] == 0.0)
    assert np.abs(recombined(p, environment=False) - session.image()[..., :3]).max() < 1e-6


@pytest.mark.statistical
def test_smooth_glass_splits_into_reflection_and_refraction():
    # A smooth glass sheet in the grey world: what it reflects and what it lets through are both the world
    # after one bounce (Direct = 0.5 over each kind's colour), the colours split by Fresnel (about 4% and
    # 96% of the tint at normal incidence).
    tint = (1.0, 0.9, 0.8)
    # (Reflection is picked about 4% of the time: 2048 samples give each pixel about 80 reflections.)
    _, p = render(*square({"type": "glass", "color": tint, "roughness": 0.0, "ior": 1.5}), samples=2048)
    for kind in ("glossy", "transmission"):
        mean, se = mean_and_standard_error(inside(p[f"{kind}_direct"]))
        assert se < 0.02 and abs(mean - WORLD) <= 4 * se, (kind, mean, se)
        assert not p[f"{kind}_indirect"].any()
    share = inside(p["glossy_color"])[:, 0] / (inside(p["glossy_color"])[:, 0] + inside(p["transmission_color"])[:, 0])
    assert np.all((0.035 < share) & (share < 0.06)), share.min()  # F(eta 1.5) = 0.04 at normal incidence
    assert not p["diffuse_color"].any() and not p["diffuse_direct"].any()


@pytest.mark.parametrize("batched", [False, True])
def test_asking_for_light_passes_leaves_the_image_alone(batched):
    """Light passes need what each continuation brings back, so their passes trace depth first: the same
    rays as the breadth-first tracer (test_batched.py), the image the same to float rounding; bit for bit
    when the render traces depth first anyway."""
    scene, camera = SCENES["glossy_cornell"]()
    images = []
    for passes in ([], LIGHT):
        session = core.RenderSession(scene, camera, make_settings(samples=8, seed=2, roulette="adrrs",
                                                                  data_passes=passes, batched=batched))
        session.start()
        session.wait()
        images.append(session.image())
    if not batched:
        assert np.array_equal(*images)
    else:
        np.testing.assert_allclose(images[1], images[0], rtol=1e-5, atol=1e-7)


def test_a_direct_pass_alone_keeps_its_colour_to_divide_by():
    scene, camera = SCENES["cornell_box"]()
    session = core.RenderSession(scene, camera, make_settings(samples=8, seed=2, data_passes=["diffuse_direct"]))
    session.start()
    session.wait()
    direct = session.data_pass("diffuse_direct")
    assert direct.max() > 0.0
    with pytest.raises(ValueError, match="'diffuse_color' was not enabled"):
        session.data_pass("diffuse_color")
