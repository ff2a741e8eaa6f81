"""The compositor's Denoise node on our Denoising passes (Blender 5.0's compositing node group): the
Cornell box rendered by the ADRRS add-on with Denoising Data on, Render Layers -> Denoise (Image, Normal,
Albedo) -> the group's output, written with compositing on; then the same render with compositing off.
Arguments: output directory, samples."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

out_dir, samples = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(64, 64))
enable_addon(prefer_installed=False)
scene.render.engine = "ADRRS"
scene.adrrs.samples = int(samples)
# Independent numbers: the test's smoothness bound (0.6 of the noisy image's) was set on that noise.
# Sobol's 8-sample image is already smoother, so the denoiser has less to take away (measured 0.602).
scene.adrrs.sample_pattern = "INDEPENDENT"
scene.view_layers[0].adrrs.use_pass_denoising_data = True
tree = bpy.data.node_groups.new("Compositing", "CompositorNodeTree")
scene.compositing_node_group = tree
tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
layers, denoise, output = (tree.nodes.new(kind) for kind in
                           ("CompositorNodeRLayers", "CompositorNodeDenoise", "NodeGroupOutput"))
layers.scene = scene
sockets = [o.name for o in layers.outputs if o.enabled]
tree.links.new(layers.outputs["Image"], denoise.inputs["Image"])
tree.links.new(layers.outputs["Denoising Normal"], denoise.inputs["Normal"])
tree.links.new(layers.outputs["Denoising Albedo"], denoise.inputs["Albedo"])
tree.links.new(denoise.outputs["Image"], output.inputs[0])
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
written = {}
for compositing in (True, False):
    scene.render.use_compositing = compositing
    scene.render.filepath = written["denoised" if compositing else "noisy"] = os.path.join(
        out_dir, "denoised.exr" if compositing else "noisy.exr")
    bpy.ops.render.render(write_still=True)
_bootstrap.report(blender=bpy.app.version_string, sockets=sockets, **written)
