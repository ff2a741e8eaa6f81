"""Instance visibility in the core (Scene.add_instance's holdout / camera / shadow): exact checks, since
the flags change only what the rays they concern see, and every camera sample's random numbers depend on
(seed, pixel, sample) alone.
- holdout: pixels whose camera rays all miss the holdout render bit for bit as without the flag; pixels
  entirely on it are black with alpha 0;
- camera=False on a black occluder in front of an emitter: the image is the one without the occluder;
- shadow=False on an occluder (also hidden from the camera) with direct light only (max depth 1): the
  image is the one without the occluder, up to the few samples whose rays graze an edge shared by two
  triangles: with one more mesh the BVH differs, and such ties may fall to the other triangle (measured:
  12 of 576 pixels, by at most 0.07% of the brightest pixel)."""
import numpy as np

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import look_at, quad, to_core


def cornell(flags_short=None):
    spec = cornell_box.build()
    scene = core.Scene()
    for m in spec.materials:
        scene.add_material(m.kind, albedo=tuple(m.albedo), emission=tuple(m.emission), name=m.name)
    ids = {m.name: scene.add_mesh(m.positions, m.triangles, m.material_ids, name=m.name) for m in spec.meshes}
    for o in spec.objects:
        flags = flags_short if (o.name == "short_block" and flags_short) else {}
        scene.add_instance(ids[o.mesh], np.asarray(o.matrix, dtype=np.float64), **flags)
    _, camera = to_core(spec, 32, 32)
    return scene, camera


def test_holdout_cuts_a_black_transparent_hole_and_changes_nothing_else():
    settings = make_settings(samples=8, roulette="classic", seed=2, max_depth=8)
    plain_scene, camera = cornell()
    plain, _ = core.render(plain_scene, camera, settings)
    held_scene, _ = cornell({"holdout": True})
    held, _ = core.render(held_scene, camera, settings)
    untouched = held[..., 3] == 1.0
    hole = held[..., 3] == 0.0
    assert hole.sum() >= 10 and untouched.sum() > 600
    assert np.array_equal(held[untouched], plain[untouched])
    assert np.all(held[hole] == 0.0)
    edge = ~untouched & ~hole  # some of the pixel's samples hit the block: alpha is the share that missed
    assert np.all((held[edge][:, 3] > 0.0) & (held[edge][:, 3] < 1.0))


def square(y, half, towards_camera=True):
    """Corners of a square in the plane at y, facing -y (the camera at y = -4) or +y."""
    corners = [(-half, y, -half), (half, y, -half), (half, y, half), (-half, y, half)]
    return corners if towards_camera else [corners[0], corners[3], corners[2], corners[1]]


def quads_scene(lamp, surface=None, block_y=-1.0, block=None):
    """Emissive quad `lamp` (corners), optionally a quad `surface` = (corners, closure) and a black 0.8 m
    square at block_y placed with the flags `block`; the camera at (0, -4, 0) looking at the origin."""
    scene = core.Scene()
    scene.add_material("emission", emission=(2.0, 1.0, 0.5), name="lamp")
    scene.add_material("diffuse", albedo=(0.0, 0.0, 0.0), name="black")
    placed = [(lamp, 0, {})]
    if surface is not None:
        scene.add_material("surface", closures=[surface[1]], name="surface")
        placed.append((surface[0], 2, {}))
    if block is not None:
        placed.append((square(block_y, 0.4), 1, block))
    for corners, material, flags in placed:
        q = quad(corners, material, "quad")
        scene.add_instance(scene.add_mesh(q.positions, q.triangles, q.material_ids), np.eye(4), **flags)
    camera = core.Camera()
    camera.matrix = look_at((0.0, -4.0, 0.0), (0.0, 0.0, 0.0))
    camera.width = camera.height = 24
    return scene, camera


def emitter_scene(occluder=None):
    """An emissive quad facing the camera, optionally a black quad between them with the given flags."""
    return quads_scene(square(0.0, 1.0), block=occluder)


def test_camera_hidden_occluder_is_seen_through():
    settings = make_settings(samples=4, roulette="classic", seed=1, max_depth=4)
    none, camera = emitter_scene()
    reference, _ = core.render(none, camera, settings)
    visible, _ = core.render(emitter_scene({})[0], camera, settings)
    hidden, _ = core.render(emitter_scene({"camera": False})[0], camera, settings)
    assert not np.array_equal(visible, reference)  # the black quad covers part of the emitter ...
    assert np.array_equal(hidden, reference)       # ... unless the camera does not see it


def test_shadow_hidden_occluder_casts_no_shadow():
    spec = cornell_box.build()
    settings = make_settings(samples=8, roulette="classic", seed=4, max_depth=1)  # direct light only

    def scene_with(blocker):
        scene, camera = to_core(spec, 24, 24)
        if blocker is not None:  # a big plate under the ceiling light, between it and the room
            plate = quad([(-0.6, -0.6, 1.7), (0.6, -0.6, 1.7), (0.6, 0.6, 1.7), (-0.6, 0.6, 1.7)], 0, "plate")
            scene.add_instance(scene.add_mesh(plate.positions, plate.triangles, plate.material_ids), np.eye(4),
                               **blocker)
        return scene, camera
    reference, _ = core.render(*scene_with(None), settings)
    shadowed, _ = core.render(*scene_with({"camera": False}), settings)
    unshadowed, _ = core.render(*scene_with({"camera": False, "shadow": False}), settings)
    darker = shadowed[..., :3].sum(axis=2) < 0.5 * reference[..., :3].sum(axis=2)
    assert darker.mean() > 0.3  # the plate shades much of the room
    differs = np.abs(unshadowed - reference).max(axis=2) > 0.0
    assert differs.mean() < 0.05 and np.abs(unshadowed - reference).max() < 1e-3 * reference.max()


def test_unknown_or_default_flags():
    scene, _ = emitter_scene()
    assert scene.add_instance(0, np.eye(4), holdout=False, camera=True, shadow=True) == 1


def test_diffuse_hidden_plate_is_passed_by_diffuse_rays():
    """The Cornell box (all diffuse) with a plate under its light, hidden from camera and shadow rays:
    diffuse bounces still meet it and the room darkens, unless it is hidden from diffuse rays too; hiding
    it from glossy rays only changes nothing (no glossy lobe here). Exact up to BVH ties, as above."""
    spec = cornell_box.build()
    settings = make_settings(samples=8, roulette="classic", seed=4, max_depth=6)

    def scene_with(blocker):
        scene, camera = to_core(spec, 24, 24)
        if blocker is not None:  # black: what bounces meet there is darkness
            black = scene.add_material("diffuse", albedo=(0.0, 0.0, 0.0), name="black")
            plate = quad([(-0.6, -0.6, 1.7), (0.6, -0.6, 1.7), (0.6, 0.6, 1.7), (-0.6, 0.6, 1.7)], black, "plate")
            scene.add_instance(scene.add_mesh(plate.positions, plate.triangles, plate.material_ids), np.eye(4),
                               camera=False, shadow=False, **blocker)
        return scene, camera
    reference, _ = core.render(*scene_with(None), settings)
    seen, _ = core.render(*scene_with({}), settings)
    glossy_hidden, _ = core.render(*scene_with({"glossy": False, "transmission": False}), settings)
    diffuse_hidden, _ = core.render(*scene_with({"diffuse": False}), settings)
    assert seen[..., :3].mean() < 0.95 * reference[..., :3].mean()  # bounces meet the plate
    assert np.array_equal(glossy_hidden, seen)
    differs = np.abs(diffuse_hidden - reference).max(axis=2) > 0.0
    assert differs.mean() < 0.05 and np.abs(diffuse_hidden - reference).max() < 1e-3 * reference.max()


def mirror_scene(occluder=None):
    """A camera looks at a perfect mirror that shows an emitter behind the camera; a small black quad
    between them, hidden from the camera, with the given flags."""
    mirror = {"type": "glossy", "color": (1.0, 1.0, 1.0), "roughness": 0.0}
    return quads_scene(square(-6.0, 3.0, towards_camera=False), surface=(square(0.0, 2.0), mirror), block_y=-2.0,
                       block=None if occluder is None else {"camera": False, **occluder})


def test_glossy_hidden_occluder_is_not_seen_in_a_mirror():
    settings = make_settings(samples=4, roulette="classic", seed=1, max_depth=4)
    reference, _ = core.render(*mirror_scene(), settings)
    seen, _ = core.render(*mirror_scene({}), settings)
    diffuse_hidden, _ = core.render(*mirror_scene({"diffuse": False, "transmission": False}), settings)
    glossy_hidden, _ = core.render(*mirror_scene({"glossy": False}), settings)
    assert (seen[..., :3].sum(axis=2) < 0.5 * reference[..., :3].sum(axis=2)).mean() > 0.02  # its reflection
    assert np.array_equal(diffuse_hidden, seen)
    assert np.array_equal(glossy_hidden, reference)


def test_transmission_hidden_occluder_is_not_seen_through_glass():
    glass = {"type": "glass", "color": (1.0, 1.0, 1.0), "roughness": 0.0, "ior": 1.5}
    settings = make_settings(samples=16, roulette="classic", seed=3, max_depth=6)
    # The camera looks through a glass sheet at the emitter; the black quad behind the sheet.
    def through_glass(occluder=None):
        return quads_scene(square(2.0, 3.0), surface=(square(-2.0, 3.0), glass), block_y=0.0,
                           block=None if occluder is None else {"camera": False, **occluder})
    reference, _ = core.render(*through_glass(), settings)
    seen, _ = core.render(*through_glass({}), settings)
    glossy_hidden, _ = core.render(*through_glass({"glossy": False, "diffuse": False}), settings)
    hidden, _ = core.render(*through_glass({"transmission": False}), settings)
    assert (seen[..., :3].sum(axis=2) < 0.5 * reference[..., :3].sum(axis=2)).mean() > 0.02
    assert np.array_equal(glossy_hidden, seen)
    assert np.array_equal(hidden, reference)


def test_emitters_stay_visible_to_scattered_rays():
    """An emitting quad hidden from glossy rays is still seen in the mirror: light sampling would still
    find it, so leaving it out of BSDF rays alone would bias the MIS weighting."""
    settings = make_settings(samples=4, roulette="classic", seed=1, max_depth=4)
    reference, _ = core.render(*mirror_scene(), settings)
    scene, camera = mirror_scene()
    scene.add_material("emission", emission=(0.0, 5.0, 0.0), name="green")
    block = quad(square(-2.0, 0.4), 3, "green_block")
    scene.add_instance(scene.add_mesh(block.positions, block.triangles, block.material_ids), np.eye(4),
                       camera=False, glossy=False)
    image, _ = core.render(scene, camera, settings)
    assert (image[..., 1] > reference[..., 1] + 1.0).mean() > 0.02
