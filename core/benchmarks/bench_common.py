"""What the error benchmarks share (bench_error.py, bench_adrrs.py): the benchmark scenes at their sizes,
the max depth, an equal-time render of the core, Cycles and Mitsuba 3 renders for a time budget, and the two-half
references (one long classic and one long adrrs render; their mean is the reference, their difference
estimates its own error), cached under scene, size, time, depth and the engine's source digest."""
from __future__ import annotations

import functools
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import adrrs_core as core
from adrrs_core.image_io import read_exr, write_exr
from mitsuba_peer import unsupported
from scenes import built_in_blender, cornell_box, glossy_cornell, production, two_rooms
from scenes.spec import to_core

ROOT = Path(__file__).resolve().parents[2]
SCENES = {"two_rooms": (two_rooms, 128, 96), "cornell_box": (cornell_box, 128, 128),
          "glossy_cornell": (glossy_cornell, 128, 128), "production": (production, 144, 96)}
MAX_DEPTH = 64
CYCLES_SCRIPT = ROOT / "blender_tests" / "scripts" / "cycles_reference.py"
MITSUBA_SCRIPT = Path(__file__).resolve().parent / "mitsuba_peer.py"


def engine_digest() -> str:
    stamp = ROOT / ".venv" / ".adrrs-build"
    return stamp.read_text()[:16] if stamp.exists() else "unknown"


@functools.lru_cache(maxsize=None)
def _exported(scene_name):
    """(core Scene, Camera) of a scene of Blender nodes: built in this process's bpy module and exported
    by the add-on, as F12 would (once per process: the benchmarks render it many times)."""
    import tempfile
    from importlib import import_module

    import bpy

    from tools.blender_addon import enable_addon
    module, w, h = SCENES[scene_name]
    enable_addon(prefer_installed=False)
    export, bridge = (import_module(f"adrrs.{name}") for name in ("export", "core_bridge"))
    with tempfile.TemporaryDirectory() as images:
        module.build_in_blender(w, h, folder=images)
        exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    if exported.warnings:
        raise RuntimeError(f"{scene_name}: the export warned: {exported.warnings}")
    return bridge.build_core_scene(core, exported), bridge.build_core_camera(core, exported.camera)


def core_scene(scene_name):
    """(core Scene, Camera) of a benchmark scene."""
    module, w, h = SCENES[scene_name]
    return _exported(scene_name) if built_in_blender(module) else to_core(module.build(w, h))


def mitsuba_unsupported(scene_name) -> str | None:
    """Why the Mitsuba peer cannot render a benchmark scene exactly, or None."""
    module, _, _ = SCENES[scene_name]
    if built_in_blender(module):
        return "a scene of Blender nodes (images, normal maps, coat, sheen, cut-outs): the peer builds scene specs only"
    return unsupported(module.build())


# A core mode is a roulette mode with "+" suffixes: "+guiding" adds path guiding, "+adjoint" then also
# feeds the guide's radiance estimate to ADRRS's window (guiding_adjoint), "+sobol" draws with the Sobol
# sample pattern. adrrs+sobol is what the add-on renders by default.
ROULETTES = ("none", "classic", "adrrs", "ears")
# "+depthfirst": the depth-first tracer for every pass (RenderSettings.batched off), to measure against.
MODE_SUFFIXES = ("guiding", "adjoint", "sobol", "depthfirst")


def mode_settings(mode: str):
    """(roulette, the other RenderSettings fields) of a core mode such as "adrrs+guiding+sobol"."""
    roulette, *extras = mode.split("+")
    if roulette not in ROULETTES or any(x not in MODE_SUFFIXES for x in extras):
        raise ValueError(f"unknown core mode {mode!r}: a roulette mode {ROULETTES} with suffixes "
                         f"{tuple('+' + x for x in MODE_SUFFIXES)}")
    return roulette, {"guiding": "guiding" in extras, "guiding_adjoint": "adjoint" in extras,
                      "sample_pattern": "sobol" if "sobol" in extras else "independent",
                      "batched": "depthfirst" not in extras}


def render_core(scene_name, roulette, seconds, seed, **extra):
    """(image, stats) of the core rendering a benchmark scene for `seconds` (training included)."""
    scene, camera = core_scene(scene_name)
    settings = core.RenderSettings()
    settings.samples, settings.time_limit, settings.seed = 1 << 24, seconds, seed
    settings.roulette, settings.max_depth = roulette, MAX_DEPTH
    for name, value in extra.items():
        setattr(settings, name, value)
    return core.render(scene, camera, settings)


def _run_peer(what: str, cmd) -> dict:
    """Run a peer renderer's script in its own process; its ADRRS_RESULT line as a dict."""
    proc = subprocess.run([sys.executable, *map(str, cmd)], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    lines = [line for line in proc.stdout.splitlines() if line.startswith("ADRRS_RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{what} render failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return json.loads(lines[-1][len("ADRRS_RESULT "):])


def render_cycles(scene_name, seconds, seed, tmp: Path):
    """(image, seconds the render call took) of Cycles (reference settings) in the bpy module."""
    module, w, h = SCENES[scene_name]
    out = tmp / f"cycles_{scene_name}_{seconds}_{seed}.exr"
    result = _run_peer("Cycles", [CYCLES_SCRIPT, scene_name, out, w, h, 0, MAX_DEPTH, seed, seconds])
    return read_exr(out), result["seconds"]


def render_mitsuba(scene_name, seconds, seed, tmp: Path):
    """(image, seconds its passes took, spp) of Mitsuba 3 (mitsuba_peer.py) in its own process."""
    module, w, h = SCENES[scene_name]
    out = tmp / f"mitsuba_{scene_name}_{seconds}_{seed}.exr"
    result = _run_peer("Mitsuba", [MITSUBA_SCRIPT, scene_name, out, seconds, seed, w, h, MAX_DEPTH])
    return read_exr(out), result["seconds"], result["spp"]


def reference(scene_name, seconds, out: Path, log=print):
    """(reference image, estimate of its own relMSE), cached in `out`."""
    module, w, h = SCENES[scene_name]
    key = hashlib.sha256(f"{scene_name}-{w}x{h}-{seconds}-{MAX_DEPTH}-{engine_digest()}".encode()).hexdigest()[:12]
    paths = [out / f"reference_{scene_name}_{key}_{mode}.exr" for mode in ("classic", "adrrs")]
    if not all(p.exists() for p in paths):
        for p, mode, seed in zip(paths, ("classic", "adrrs"), (1_000_001, 1_000_002)):
            log(f"[{scene_name}] reference: {seconds:g} s {mode}")
            write_exr(p, render_core(scene_name, mode, seconds, seed)[0])
        (out / f"reference_{scene_name}_{key}.json").write_text(json.dumps(
            {"scene": scene_name, "size": [w, h], "seconds_each": seconds, "max_depth": MAX_DEPTH,
             "engine": engine_digest()}))
    a, b = (read_exr(p) for p in paths)
    ref = 0.5 * (a + b)
    # Two independent unbiased renders: E[(a - b)^2] is the sum of their variances, and their mean has a
    # quarter of that sum as its own squared error.
    own = float((((a[..., :3] - b[..., :3]) ** 2) / (ref[..., :3] ** 2 + 0.01)).mean() / 4.0)
    return ref, own
