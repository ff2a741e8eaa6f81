"""Render the Cornell box with Cryptomatte Object and Material on, with Cycles or the ADRRS add-on, into a
multilayer EXR Blender writes itself. With a matte path (ADRRS in Blender 3.4), then let the compositor's
Cryptomatte node pick one object by name from our render and write its matte. Arguments: renderer
(cycles | adrrs), output path, samples[, object name, matte path]."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender, configure_cycles_reference, use_multilayer_exr  # noqa: E402

args = _bootstrap.script_args()
renderer, out, samples = args[:3]
scene = build_in_blender(cornell_box.build(48, 48))
layer = scene.view_layers[0]
layer.use_pass_cryptomatte_object = layer.use_pass_cryptomatte_material = True
if renderer == "cycles":
    configure_cycles_reference(scene, int(samples), 8, 1)
else:
    enable_addon(prefer_installed=False)
    scene.render.engine = "ADRRS"
    scene.adrrs.samples, scene.adrrs.max_depth = int(samples), 8
use_multilayer_exr(scene, out)
bpy.ops.render.render(write_still=True)
report = {"blender": bpy.app.version_string, "output": out}
if len(args) > 3:
    name, matte = args[3:5]
    # What an artist does: Render Layers -> Cryptomatte (the render's layer, the object's name) -> Composite.
    scene.use_nodes = True
    tree = scene.node_tree
    crypto = tree.nodes.new("CompositorNodeCryptomatteV2")
    crypto.source = "RENDER"
    crypto.scene = scene
    crypto.layer_name = f"{layer.name}.CryptoObject"
    crypto.matte_id = name
    composite = tree.nodes["Composite"]
    tree.links.new(crypto.outputs["Matte"], composite.inputs["Image"])
    scene.render.use_compositing = True
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = matte
    bpy.ops.render.render(write_still=True)
    report["matte"] = matte
_bootstrap.report(**report)
