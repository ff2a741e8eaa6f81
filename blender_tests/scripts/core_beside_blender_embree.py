"""Render the analytic furnace with the core inside a Blender process that holds its own Embree, then
render with Cycles in the same process. Argument: 'core-first' or 'bpy-first' (import order)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

order = (_bootstrap.script_args() or ["bpy-first"])[0]
_bootstrap.add_core_to_path()
if order == "core-first":
    import adrrs_core as core
    import bpy
else:
    import bpy
    import adrrs_core as core

import numpy as np  # noqa: E402

from scenes import furnace  # noqa: E402
from scenes.spec import to_core  # noqa: E402

scene, camera = to_core(furnace.build(0.5))
settings = core.RenderSettings()
settings.samples, settings.roulette, settings.max_depth, settings.seed = 64, "none", 5, 11
image, stats = core.render(scene, camera, settings)
values = image[..., :3].astype(np.float64).ravel()

# Blender's renderer still works with our Embree loaded beside its own.
bpy_scene = bpy.context.scene
bpy_scene.render.engine = "CYCLES"
bpy_scene.cycles.samples = 4
bpy_scene.cycles.use_denoising = False  # Debian's Blender is built without OpenImageDenoise
bpy_scene.render.resolution_x = bpy_scene.render.resolution_y = 16
bpy_scene.render.resolution_percentage = 100
bpy.ops.render.render()

_bootstrap.report(blender=bpy.app.version_string, embree=core.EMBREE_DESCRIPTION, mean=values.mean(),
                  standard_error=values.std(ddof=1) / np.sqrt(values.size),
                  expected=furnace.expected_radiance(0.5, max_depth=5), nonfinite=stats["nonfinite_samples"],
                  libraries=_bootstrap.loaded_embree_libraries(), cycles_rendered=True)
