"""Render a .blend file or a scene script of scenes/ with the ADRRS add-on inside headless Blender.

Runs under the bpy module (``python tools/render_in_blender.py ARGS``) or a Blender binary
(``blender -b --python tools/render_in_blender.py -- ARGS``); ``python3 build.py render`` starts it.
Writes a float32 scene-linear EXR (settings and statistics as JSON in its header: ``adrrs_settings``,
``adrrs_stats``) and a PNG preview, and prints one JSON line: output paths, seconds, samples per pixel
and the core's statistics. Exit code 1 (and the artist-facing message on stderr) when the render fails.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
from tools.core_path import add_core_to_path  # noqa: E402

add_core_to_path()

import bpy  # noqa: E402

DEFAULT_SCENE = "two_rooms"


def _addon_module(name: str):
    """A module of the add-on's folder, read without importing the add-on package (it is enabled later,
    maybe from an installed copy): the one place its lists live."""
    import importlib
    import types
    if "_adrrs_lists" not in sys.modules:
        # A package over the add-on's folder whose __init__ (bpy registration) never runs, so the modules'
        # relative imports of each other (passes -> cryptomatte) resolve there.
        package = types.ModuleType("_adrrs_lists")
        package.__path__ = [str(ROOT / "addon")]
        sys.modules["_adrrs_lists"] = package
    return importlib.import_module(f"_adrrs_lists.{name}")


# The add-on's Roulette menu and its passes (the core's pass names on the command line; Cryptomatte's
# stands for its three Blender passes).
RR = {identifier.lower(): identifier for identifier, _, _ in _addon_module("properties").RR_MODES}
_passes = _addon_module("passes")
PASSES = {}
for _p in _passes.PASSES:
    PASSES.setdefault(_p.core, []).append(_p)
PASS_NAMES = sorted(PASSES)
NOISY_IMAGE = _passes.NOISY_IMAGE


def _pass_list(text: str) -> list:
    names = [n.strip().lower() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in PASSES]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown pass {', '.join(unknown)} (passes: {', '.join(PASS_NAMES)})")
    return names


def parse(argv):
    parser = argparse.ArgumentParser(prog="build.py render", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", nargs="?", default=DEFAULT_SCENE,
                        help=f"a .blend file, or a scene script in scenes/ (name or path); default {DEFAULT_SCENE}")
    parser.add_argument("--samples", type=int)
    parser.add_argument("--time", type=float, help="time limit in seconds (0: none)")
    parser.add_argument("--rr", choices=sorted(RR), help="roulette mode")
    parser.add_argument("--cache-resolution", type=int)
    parser.add_argument("--window-width", type=float)
    parser.add_argument("--guiding", choices=("on", "off"), help="path guiding")
    parser.add_argument("--denoise", choices=("on", "off"), default="on",
                        help="denoise the image (default on: the EXR and PNG are denoised, the noisy image is "
                             "beside them as the EXR's 'Noisy Image' layer and <out>_noisy.png)")
    parser.add_argument("--max-depth", type=int)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--pattern", choices=("independent", "sobol"),
                        help="sample pattern (Render > Sampling > Pattern)")
    parser.add_argument("--sample-offset", type=int,
                        help="first sample index (farm chunks of a frame: 0, n, 2n...; `build.py merge` joins them)")
    parser.add_argument("--threads", type=int, help="render threads (0: all cores)")
    parser.add_argument("--width", type=int, help="override the resolution (pixels at 100%%)")
    parser.add_argument("--height", type=int)
    parser.add_argument("--passes", type=_pass_list, default=[],
                        help="data passes to write beside Combined, comma-separated: " + ", ".join(PASS_NAMES))
    parser.add_argument("--out", type=Path, help="output EXR path (default out/<scene>.exr)")
    return parser.parse_args(argv)


def load_scene(name: str):
    """Open a .blend, or build a scene script's scene (its build() -> SceneSpec, or its build_in_blender())."""
    from tools.blender_scene import build_scene_module

    if name.endswith(".blend"):
        path = Path(name).resolve()
        if not path.is_file():
            raise SystemExit(f"render: no such .blend file: {path}")
        try:
            bpy.ops.wm.open_mainfile(filepath=str(path))
        except RuntimeError as error:  # not a .blend, truncated, or from a newer Blender
            message = str(error).strip().splitlines()[-1] if str(error).strip() else "unreadable"
            raise SystemExit(f"render: cannot open {path}: {message}") from None
        return bpy.context.scene, path.stem
    from scenes import SCENES
    module_name = Path(name).stem if name.endswith(".py") else name
    if module_name not in SCENES:
        raise SystemExit(f"render: '{name}' is neither a .blend file nor a scene script in scenes/ "
                         f"(scene scripts: {', '.join(SCENES)})")
    return build_scene_module(importlib.import_module(f"scenes.{module_name}")), module_name


def apply_settings(scene, args):
    props = scene.adrrs
    if args.samples is not None:
        props.samples = args.samples
    if args.time is not None:
        props.time_limit = args.time
    if args.rr is not None:
        props.rr_mode = RR[args.rr]
    if args.cache_resolution is not None:
        props.cache_resolution = args.cache_resolution
    if args.window_width is not None:
        props.window_width = args.window_width
    if args.guiding is not None:
        props.use_guiding = args.guiding == "on"
    props.use_denoising = args.denoise == "on"
    if args.max_depth is not None:
        props.max_depth = args.max_depth
    if args.seed is not None:
        props.seed = args.seed
    if args.pattern is not None:
        props.sample_pattern = args.pattern.upper()
    if args.sample_offset is not None:
        props.sample_offset = args.sample_offset
    if args.threads is not None:
        scene.render.threads_mode = "FIXED" if args.threads > 0 else "AUTO"
        if args.threads > 0:
            scene.render.threads = args.threads
    layer = scene.view_layers[0]
    for name in args.passes:
        setattr(*_passes.toggle_property(layer, PASSES[name][0].toggle), True)
    if args.width:
        scene.render.resolution_x = args.width
    if args.height:
        scene.render.resolution_y = args.height


def main(argv) -> int:
    from tools.blender_addon import enable_addon, engine_module

    args = parse(argv)
    t0 = time.monotonic()
    scene, stem = load_scene(args.scene)
    source = enable_addon()
    scene.render.engine = "ADRRS"
    if scene.render.engine != "ADRRS":
        raise SystemExit("render: the ADRRS engine is not registered")
    apply_settings(scene, args)
    out = (args.out or ROOT / "out" / f"{stem}.exr").resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    print(f"Rendering {args.scene} with ADRRS in Blender {bpy.app.version_string} (add-on: {source})",
          file=sys.stderr)
    try:
        bpy.ops.render.render(write_still=False)
    except RuntimeError as error:  # the engine's self.report({'ERROR'}) arrives here
        print(f"render failed: {error}", file=sys.stderr)
        return 1
    last = engine_module().last_render
    if last is None:
        print("render failed: the ADRRS engine produced no image (see the messages above)", file=sys.stderr)
        return 1

    result = {"output": str(out), "preview": str(out.with_suffix(".png")), "seconds": round(time.monotonic() - t0, 3),
              "denoised": last["noisy_image"] is not None,
              "samples_per_pixel": last["stats"]["samples_per_pixel"], "blender": bpy.app.version_string,
              "stats": last["stats"]}
    attributes = {"adrrs_settings": json.dumps(last["settings"]), "adrrs_stats": json.dumps(last["stats"]),
                  "adrrs_blender": bpy.app.version_string, **last["header"]}
    # The passes asked for: name -> (channel letters, (H, W, channels)), as Blender lays them out.
    layers = {}
    for n in args.passes:
        for render_pass in PASSES[n]:
            name = _passes.pass_name(render_pass)
            layers[name] = (render_pass.channel_ids, last["passes"][name])
    try:
        from tools.render_outputs import write_outputs
        write_outputs(out, last["image"], attributes, layers, noisy=last["noisy_image"])
        print(f"Wrote {out} and {out.with_suffix('.png')}", file=sys.stderr)
    except (ImportError, RuntimeError, OSError) as error:
        # Inside a Blender binary whose own OpenEXR library clashes with the OpenEXR wheel (Debian's 3.4):
        # hand the image over; `build.py render` writes the EXR and PNG outside Blender.
        handoff = out.with_suffix(".npz")
        import numpy as np
        extra = {f"layer {name}|{letters}": image for name, (letters, image) in layers.items()}
        if last["noisy_image"] is not None:
            extra["noisy"] = last["noisy_image"]
        np.savez(handoff, image=last["image"], attributes=json.dumps(attributes), **extra)
        result["handoff"] = str(handoff)
        print(f"Could not write the EXR inside this Blender ({error}); image saved to {handoff}", file=sys.stderr)
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    code = main(argv)
    if code:
        sys.exit(code)
