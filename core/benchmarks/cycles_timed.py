"""Render a scene builder's scene with Cycles (reference settings) for a wall-time budget, in the bpy
module. Arguments: scene module, width, height, seconds, seed, max_depth, output EXR. Prints one line
'CYCLES_RESULT <json>' with the seconds the render call took."""
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import importlib  # noqa: E402

import bpy  # noqa: E402

from tools.blender_scene import build_in_blender, configure_cycles_reference  # noqa: E402

name, width, height, seconds, seed, max_depth, out = sys.argv[1:8]
scene = build_in_blender(importlib.import_module(f"scenes.{name}").build(int(width), int(height)))
configure_cycles_reference(scene, 1 << 24, int(max_depth), int(seed))
scene.cycles.time_limit = float(seconds)
scene.render.threads_mode = "AUTO"
scene.render.filepath = out
t0 = time.monotonic()
bpy.ops.render.render(write_still=True)
print("CYCLES_RESULT " + json.dumps({"seconds": time.monotonic() - t0}), flush=True)
