"""Unusual but legal inputs inside both Blenders (the bpy 5.0 module and `blender -b` 3.4): every value
Blender accepts renders, with at most a warning naming what was approximated. Usage: inputs_checks.py
CHECK TMPDIR; facts as JSON, assertions in test_inputs.py."""
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from addon_checks import cornell, load_pixels, render  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import node_material  # noqa: E402

checks = _bootstrap.Checks()
check = checks.add


def on_tall_block(material):
    """The Cornell box's tall block (its own copy of the block mesh) with this one material."""
    block = bpy.data.objects["tall_block"]
    block.data = block.data.copy()
    block.data.materials.clear()
    block.data.materials.append(material)


def outcome(last, error):
    return {"error": error, "rendered": last is not None,
            "finite": bool(np.isfinite(last["image"]).all()) if last else None,
            "mean": float(last["image"][..., :3].mean()) if last else None,
            "warnings": last["stats"]["warnings"] if last else None,
            "skipped": last["stats"]["skipped"] if last else None,
            "shape": list(last["image"].shape[:2]) if last else None}


@check
def frame_sizes(tmp):
    """Resolution x percentage sweep: the image the engine renders against the file Blender writes from
    its Render Result (Blender's own size), with and without a cropped render region."""
    enable_addon(prefer_installed=False)
    scene = cornell(8, 8, 1)
    for obj in list(scene.objects):  # nothing emits: each frame renders black at once
        if obj.name == "light":
            bpy.data.objects.remove(obj)
    cases = [(1280, 720, 70), (1920, 1080, 33), (1000, 1000, 1), (7, 3, 99), (4096, 2160, 13), (333, 777, 71),
             (1080, 1920, 57), (101, 99, 100)]
    out = []
    for n, (x, y, pct) in enumerate(cases):
        for crop in (False, True):
            scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = x, y, pct
            scene.render.use_border = crop
            scene.render.use_crop_to_border = crop
            scene.render.border_min_x, scene.render.border_max_x = 0.13, 0.71
            scene.render.border_min_y, scene.render.border_max_y = 0.29, 0.93
            path = os.path.join(tmp, f"size_{n}_{int(crop)}.exr")
            last, error, _ = render(scene, path)
            written = load_pixels(path) if os.path.exists(path) else None
            out.append({"case": [x, y, pct, crop], "error": error,
                        "engine": list(last["image"].shape[:2]) if last else None,
                        "written": list(written.shape[:2]) if written is not None else None})
    return {"sizes": out}


@check
def zero_scale(tmp):
    """An object scaled to 0 (or 1e-20) on each axis: skipped (it has no area), the render goes on."""
    enable_addon(prefer_installed=False)
    out = {}
    for axis, value in ((0, 0.0), (1, 0.0), (2, 0.0), (0, 1e-20)):
        scene = cornell(16, 16, 2)
        scale = [0.6, 0.6, 0.6]
        scale[axis] = value
        bpy.data.objects["short_block"].scale = scale
        last, error, _ = render(scene)
        out[f"axis{axis}_{value:g}"] = outcome(last, error)
    return out


@check
def ior_values(tmp):
    """IOR 0 and NaN on Glass and Principled (Blender accepts both; Cycles clamps to 1e-5)."""
    enable_addon(prefer_installed=False)
    out = {}
    for node_type in ("ShaderNodeBsdfGlass", "ShaderNodeBsdfPrincipled"):
        for value in (0.0, float("nan")):
            scene = cornell(16, 16, 2)

            def build(tree, node_type=node_type, value=value):
                n = tree.nodes.new(node_type)
                n.inputs["IOR"].default_value = value
                if node_type == "ShaderNodeBsdfPrincipled":
                    socket = n.inputs.get("Transmission Weight") or n.inputs["Transmission"]
                    socket.default_value = 1.0
                return n
            on_tall_block(node_material(f"ior_{node_type}_{value}", build))
            last, error, _ = render(scene)
            out[f"{node_type}_{value}"] = outcome(last, error)
    return out


@check
def lamps(tmp):
    """Lamps with values Blender accepts: NaN sun angle, zero-scale sun and spot, negative strength,
    infinite radius."""
    enable_addon(prefer_installed=False)
    out = {}

    def lamp(kind, **settings):
        scene = cornell(16, 16, 2)
        data = bpy.data.lights.new(f"lamp_{kind}", kind)
        obj = bpy.data.objects.new(f"lamp_{kind}", data)
        obj.location = (0.0, -0.5, 1.5)
        scene.collection.objects.link(obj)
        for key, value in settings.items():
            if key == "nodes":  # a builder of the lamp's node tree
                data.use_nodes = True
                value(data.node_tree)
                continue
            target = obj if key in ("scale",) else data
            setattr(target, key, value)
        return scene

    def noise_colour(tree):  # differs over the lamp (a gobo): warned, the plain colour
        noise = tree.nodes.new("ShaderNodeTexNoise")
        tree.links.new(noise.outputs["Color"], next(n for n in tree.nodes if n.type == "EMISSION").inputs["Color"])

    def falloff(tree):  # Light Falloff: not a graph node yet, warned
        node = tree.nodes.new("ShaderNodeLightFalloff")
        tree.links.new(node.outputs["Linear"], next(n for n in tree.nodes if n.type == "EMISSION").inputs["Strength"])

    def attribute_strength(tree):  # a mesh attribute on a lamp: varies over it, warned
        node = tree.nodes.new("ShaderNodeAttribute")
        node.attribute_name = "warmth"
        tree.links.new(node.outputs["Fac"], next(n for n in tree.nodes if n.type == "EMISSION").inputs["Strength"])

    def image_colour(tree):  # a gobo: an image on the lamp's colour, warned
        node = tree.nodes.new("ShaderNodeTexImage")
        node.image = bpy.data.images.new("gobo", 4, 4)
        tree.links.new(node.outputs["Color"], next(n for n in tree.nodes if n.type == "EMISSION").inputs["Color"])

    def no_output(tree):  # nothing on the Light Output: emits nothing (Cycles too), warned
        tree.nodes.remove(next(n for n in tree.nodes if n.type == "OUTPUT_LIGHT"))

    cases = {"sun_nan_angle": ("SUN", {"angle": float("nan")}), "sun_zero_scale": ("SUN", {"scale": (0, 0, 0)}),
             "spot_zero_scale": ("SPOT", {"scale": (0, 1, 1)}), "point_negative": ("POINT", {"energy": -100.0}),
             "area_zero_size": ("AREA", {"size": 0.0}),
             "point_inf_radius": ("POINT", {"shadow_soft_size": float("inf")}),
             "point_noise_nodes": ("POINT", {"nodes": noise_colour}), "point_falloff": ("POINT", {"nodes": falloff}),
             "point_no_output": ("POINT", {"nodes": no_output}),
             "point_attribute_nodes": ("POINT", {"nodes": attribute_strength}),
             "point_image_nodes": ("POINT", {"nodes": image_colour})}
    for name, (kind, settings) in cases.items():
        last, error, _ = render(lamp(kind, **settings))
        out[name] = outcome(last, error)
    return out


@check
def missing_and_tiled_images(tmp):
    """A missing image on a diffuse colour (Cycles: magenta), a missing environment image (magenta world),
    and a UDIM (tiled) image (first tile, with a warning)."""
    enable_addon(prefer_installed=False)
    out = {}
    scene = cornell(16, 16, 8)
    # An image whose file is gone (what a moved texture folder leaves): Blender keeps the data block.
    missing = bpy.data.images.new("missing", 4, 4)
    missing.source = "FILE"
    missing.filepath = os.path.join(tmp, "does_not_exist.png")
    missing.reload()

    def textured(tree, image=missing):
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        t = tree.nodes.new("ShaderNodeTexImage")
        t.image = image
        tree.links.new(t.outputs["Color"], d.inputs["Color"])
        return d
    mat = node_material("missing", textured)
    back = bpy.data.objects["back"]
    back.data.materials.clear()
    back.data.materials.append(mat)
    last, error, _ = render(scene)
    out["diffuse"] = outcome(last, error)
    if last:
        image = last["image"]
        out["diffuse"]["centre_rgb"] = image[4:8, 6:10, :3].mean(axis=(0, 1)).tolist()  # the back wall

    scene = cornell(16, 16, 2)
    world = scene.world
    tree = world.node_tree
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = missing
    background = next(n for n in tree.nodes if n.type == "BACKGROUND")
    tree.links.new(env.outputs["Color"], background.inputs["Color"])
    bpy.data.objects["back"].hide_render = True  # the camera sees the world through the missing wall
    last, error, _ = render(scene)
    out["environment"] = outcome(last, error)

    scene = cornell(16, 16, 2)
    tiled = bpy.data.images.new("udim", 4, 4, tiled=True)  # generated, never saved: no tile files
    mat = node_material("tiled", lambda tree: textured(tree, tiled))
    back = bpy.data.objects["back"]
    back.data.materials.clear()
    back.data.materials.append(mat)
    last, error, _ = render(scene)
    out["udim_generated"] = outcome(last, error)
    out["udim_files"] = udim_on_disk(tmp)
    return out


UDIM_COLOURS = {1001: (1.0, 0.0, 0.0), 1002: (0.0, 0.0, 1.0), 1012: (0.0, 1.0, 0.0)}


def udim_on_disk(tmp):
    """A UDIM image loaded from tile files (tex.1001.png, ...) on a diffuse plane that fills an orthographic
    view under a white world: each pixel shows its tile's colour times 1 (the plane sees only the sky).
    UV u in [-1, 3], v in [0, 2] over 16 x 8 pixels."""
    for number, colour in UDIM_COLOURS.items():
        tile = bpy.data.images.new(f"tile{number}", 4, 4)
        tile.pixels.foreach_set(np.tile(np.array([*colour, 1.0], np.float32), 16))
        tile.filepath_raw = os.path.join(tmp, f"tex.{number}.png")
        tile.file_format = "PNG"
        tile.save()
        bpy.data.images.remove(tile)
    image = bpy.data.images.load(os.path.join(tmp, "tex.1001.png"))
    image.source = "TILED"  # Blender finds the other tiles beside it
    scene = cornell(16, 8, 4)
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj)
    mesh = bpy.data.meshes.new("udim_plane")
    mesh.from_pydata([(-2, -1, 0), (2, -1, 0), (2, 1, 0), (-2, 1, 0)], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new()
    for loop, coords in zip(uv.data, ((-1, 0), (3, 0), (3, 2), (-1, 2))):
        loop.uv = coords

    def diffuse(tree):
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        t = tree.nodes.new("ShaderNodeTexImage")
        t.image, t.interpolation = image, "Closest"
        tree.links.new(t.outputs["Color"], d.inputs["Color"])
        return d
    mesh.materials.append(node_material("udim", diffuse))
    plane = bpy.data.objects.new("udim_plane", mesh)
    scene.collection.objects.link(plane)
    camera = bpy.data.objects.new("ortho", bpy.data.cameras.new("ortho"))
    camera.data.type, camera.data.ortho_scale = "ORTHO", 4.0
    camera.location = (0, 0, 5)
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.world = bpy.data.worlds.new("white")  # not the world the checks before this one textured
    scene.world.color = (1, 1, 1)
    if scene.world.node_tree is None:  # Blender < 5 creates node trees on request
        scene.world.use_nodes = True
    background = next(n for n in scene.world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (1, 1, 1, 1)
    background.inputs["Strength"].default_value = 1.0
    last, error, _ = render(scene)
    result = outcome(last, error)
    result["tiles"] = [int(t.number) for t in image.tiles]
    if last:
        result["rgb"] = last["image"][..., :3].tolist()
    return result


@check
def hidden_emitter(tmp):
    """The Cornell box's emissive quad hidden from diffuse rays: kept visible to them, with a warning."""
    enable_addon(prefer_installed=False)
    scene = cornell(16, 16, 2)
    bpy.data.objects["light"].visible_diffuse = False
    last, error, _ = render(scene)
    return outcome(last, error)


@check
def hair(tmp):
    """A hair Curves object: not rendered yet, with a warning naming it."""
    enable_addon(prefer_installed=False)
    scene = cornell(16, 16, 2)
    if not hasattr(bpy.data, "hair_curves"):
        return {"supported": False}
    curves = bpy.data.hair_curves.new("hair")
    obj = bpy.data.objects.new("hair", curves)
    scene.collection.objects.link(obj)
    last, error, _ = render(scene)
    return {"supported": True, **outcome(last, error)}


# Every supported node and the inputs the add-on reads; the fuzzer sets them to random values Blender
# accepts (within the socket's hard range) and, sometimes, to NaN, 0 and the range's ends.
FUZZ_NODES = ("ShaderNodeBsdfDiffuse", "ShaderNodeBsdfGlossy", "ShaderNodeBsdfGlass", "ShaderNodeBsdfPrincipled",
              "ShaderNodeEmission")


def _random_value(socket, rng):
    prop = socket.bl_rna.properties["default_value"]
    lo, hi = getattr(prop, "hard_min", -1e9), getattr(prop, "hard_max", 1e9)
    lo, hi = max(lo, -1e6), min(hi, 1e6)
    pick = rng.random()
    if pick < 0.1:
        x = float("nan")
    elif pick < 0.2:
        x = lo
    elif pick < 0.3:
        x = hi
    elif pick < 0.4:
        x = 0.0
    else:
        x = rng.uniform(lo, min(hi, lo + 20.0) if hi - lo > 100 else hi)
    return x


@check
def fuzz_sockets(tmp):
    """Random legal socket values on every supported node (seeded): each render finishes, finite."""
    enable_addon(prefer_installed=False)
    rng = random.Random(20261216)
    out = []
    for trial in range(24):
        scene = cornell(8, 8, 1)
        node_type = FUZZ_NODES[trial % len(FUZZ_NODES)]
        values = {}

        def build(tree, node_type=node_type, values=values):
            mix = tree.nodes.new("ShaderNodeMixShader")
            mix.inputs["Fac"].default_value = _random_value(mix.inputs["Fac"], rng)
            n = tree.nodes.new(node_type)
            for socket in n.inputs:
                if not getattr(socket, "enabled", True) or not hasattr(socket, "default_value"):
                    continue
                if socket.type == "VALUE":
                    socket.default_value = values[socket.name] = _random_value(socket, rng)
                elif socket.type == "RGBA":
                    socket.default_value = (*[rng.choice([0.0, 1.0, rng.uniform(0, 2), float("nan")])
                                              for _ in range(3)], 1.0)
                    values[socket.name] = list(socket.default_value)[:3]
            d = tree.nodes.new("ShaderNodeBsdfDiffuse")
            tree.links.new(n.outputs[0], mix.inputs[1])
            tree.links.new(d.outputs[0], mix.inputs[2])
            return mix
        on_tall_block(node_material(f"fuzz{trial}", build))
        last, error, _ = render(scene)
        result = outcome(last, error)
        result.update(node=node_type, values={k: (None if isinstance(v, float) and math.isnan(v) else v)
                                              for k, v in values.items() if not isinstance(v, list)})
        out.append(result)
    return {"trials": out}


def _random_property(owner, name, rng):
    """A random value Blender accepts for a float/int/enum/bool RNA property of `owner` (hard range,
    its ends, 0, and sometimes NaN for floats)."""
    prop = owner.bl_rna.properties[name]
    if prop.type == "ENUM":
        return rng.choice([item.identifier for item in prop.enum_items])
    if prop.type == "BOOLEAN":
        return rng.random() < 0.5
    lo, hi = max(prop.hard_min, -1e6), min(prop.hard_max, 1e6)
    pick = rng.random()
    x = float("nan") if pick < 0.1 and prop.type == "FLOAT" else lo if pick < 0.25 else hi if pick < 0.4 else \
        0.0 if pick < 0.5 and lo <= 0.0 <= hi else rng.uniform(lo, min(hi, lo + 50.0))
    return int(x) if prop.type == "INT" else x


LAMP_PROPERTIES = ("energy", "shadow_soft_size", "spot_size", "spot_blend", "angle", "size", "size_y", "shape",
                   "spread", "exposure", "normalize", "use_soft_falloff")


@check
def fuzz_lamps_and_world(tmp):
    """Random legal values on every lamp property the add-on reads (point, spot, sun, area) and on the
    world's Background colour and strength (seeded): each render finishes, finite."""
    enable_addon(prefer_installed=False)
    rng = random.Random(16122026)
    out = []
    for trial in range(24):
        scene = cornell(8, 8, 1)
        kind = ("POINT", "SPOT", "SUN", "AREA")[trial % 4]
        data = bpy.data.lights.new(f"fuzz_{trial}", kind)
        values = {}
        for name in LAMP_PROPERTIES:
            if name in data.bl_rna.properties and not data.bl_rna.properties[name].is_readonly:
                try:
                    setattr(data, name, _random_property(data, name, rng))
                except (TypeError, ValueError):
                    continue  # e.g. NaN refused by this property: Blender keeps the old value
                values[name] = getattr(data, name)
        data.color = tuple(rng.choice([0.0, 1.0, rng.uniform(0, 2)]) for _ in range(3))
        lamp = bpy.data.objects.new(f"fuzz_{trial}", data)
        lamp.location = (0.0, -0.5, 1.5)
        lamp.rotation_euler = tuple(rng.uniform(-3.2, 3.2) for _ in range(3))
        lamp.scale = tuple(rng.choice([1.0, 0.0, rng.uniform(0.01, 5.0)]) for _ in range(3))
        scene.collection.objects.link(lamp)
        background = next(n for n in scene.world.node_tree.nodes if n.type == "BACKGROUND")
        background.inputs["Strength"].default_value = _random_value(background.inputs["Strength"], rng)
        background.inputs["Color"].default_value = (*[rng.choice([0.0, 0.5, float("nan")]) for _ in range(3)], 1.0)
        last, error, _ = render(scene)
        result = outcome(last, error)
        result.update(kind=kind, values={k: (None if isinstance(v, float) and math.isnan(v) else v)
                                         for k, v in values.items()})
        out.append(result)
    return {"trials": out}


if __name__ == "__main__":
    checks.run()
