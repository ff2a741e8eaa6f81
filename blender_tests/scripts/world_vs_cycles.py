"""The Cornell box's floor and blocks (no walls) under an HDRI world: an equirectangular float image with a
sky gradient, a coloured horizon band and a small bright sun, on an Environment Texture rotated by a
Mapping node; the camera sees the world directly too. Rendered by ADRRS (the add-on) or by Cycles in this
Blender. Arguments: optionally "cubic" (Cubic interpolation), renderer (cycles | classic | adrrs), output
path, size, samples, max_depth, seed, tmp."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

args = _bootstrap.script_args()
# An optional first argument "cubic": the Environment Texture's Cubic interpolation instead of Closest.
case = args.pop(0) if args and args[0] == "cubic" else "default"
renderer, out, size, samples, max_depth, seed, tmp = args
scene = build_in_blender(cornell_box.build(int(size), int(size)))
for name in ("ceiling", "back", "left", "right", "light"):
    bpy.data.objects.remove(bpy.data.objects[name], do_unlink=True)

# The HDRI: rows bottom (v = 0, straight down) to top (v = 1, straight up).
h, w = 32, 64
v = (np.arange(h) + 0.5) / h
sky = np.zeros((h, w, 4), np.float32)
sky[..., 0] = (0.2 + 0.6 * v)[:, None]
sky[..., 1] = (0.3 + 0.5 * v)[:, None]
sky[..., 2] = (0.5 + 0.8 * v)[:, None]
sky[14:18, :, :3] = (0.9, 0.5, 0.2)          # a warm horizon band
sky[24:26, 40:42, :3] = (300.0, 280.0, 250.0)  # the sun, ~50 degrees up
sky[..., 3] = 1.0
image = bpy.data.images.new("hdri", w, h, alpha=True, float_buffer=True)
image.pixels.foreach_set(sky.ravel())
path = os.path.join(tmp, "hdri.exr")
image.filepath_raw = path
image.file_format = "OPEN_EXR"
image.save()
bpy.data.images.remove(image)
hdri = bpy.data.images.load(path)

world = scene.world
tree = world.node_tree
background = tree.nodes["Background"]
background.inputs["Strength"].default_value = 0.7
env = tree.nodes.new("ShaderNodeTexEnvironment")
env.image = hdri
# Closest: Cycles 5.0's Linear filtering of environment maps is sharper than bilinear (measured: a 2 x 2
# texel sun keeps ~2/3 of the energy bilinear gives it), while Closest matches texel for texel.
env.interpolation = "Cubic" if case == "cubic" else "Closest"
mapping = tree.nodes.new("ShaderNodeMapping")
mapping.inputs["Rotation"].default_value = (math.radians(10.0), 0.0, math.radians(40.0))
coords = tree.nodes.new("ShaderNodeTexCoord")
tree.links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
tree.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
tree.links.new(env.outputs["Color"], background.inputs["Color"])

cam = scene.camera
cam.location = (0.0, -3.6, 1.4)  # looking a little down at the floor with the sky behind

render_and_report(scene, renderer, out, samples, max_depth, seed)
