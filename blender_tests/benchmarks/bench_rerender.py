"""F12 to first pixel on a re-render: the add-on with Persistent Data on renders a ~1M-triangle scene
(bench_export.big_scene), then again with only the window width changed. The first render's set-up is
export + BVH + training (until the first complete pass after training, i.e. its first pixel with
decisions); the second's time to first pixel should be a small fraction of it: nothing is exported, the
BVH and the trained cache are reused. Also reported: a re-render after moving one object (meshes reused,
BVH rebuilt) and after editing the big mesh (re-read). Runs in the bpy 5.0 module (`python3 build.py
bench rerender`) or `blender -b --python blender_tests/benchmarks/bench_rerender.py --`. Prints a table and
one JSON line, and writes out/bench_rerender_<blender>.json."""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from tools.core_path import add_core_to_path  # noqa: E402

add_core_to_path()

import bpy  # noqa: E402

from bench_export import big_scene  # noqa: E402
from tools.blender_addon import enable_addon, engine_module  # noqa: E402


def render(scene):
    t0 = time.monotonic()
    bpy.ops.render.render()
    r = engine_module().last_render
    if r is None:
        raise RuntimeError("the render failed (see the log)")
    s = r["stats"]
    return {"wall": time.monotonic() - t0, "setup": s["setup_seconds"], "first_pixel": s["first_pixel_seconds"],
            "training": s["adrrs"]["training_seconds"], "reused_training": s["reused_training"],
            "skipped": s["skipped"], "triangles": s["export"]["triangles"], "export": s["export"]["seconds"]}


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--samples", type=int, default=64)
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    parser.add_argument("--quick", action="store_true", help="200k triangles, 16 samples")
    args = parser.parse_args(argv)
    if args.quick:
        args.triangles, args.samples = 200_000, 16

    enable_addon(prefer_installed=False)
    scene = big_scene(args.triangles)
    scene.render.engine = "ADRRS"
    scene.render.resolution_x = scene.render.resolution_y = args.size
    scene.adrrs.samples = args.samples
    scene.render.use_persistent_data = True

    first = render(scene)
    # The first pixel of the first render that has what ADRRS needs: set-up + training.
    first_setup = first["setup"] + first["training"]
    scene.adrrs.window_width = 12.0
    window = render(scene)
    bpy.data.objects["dup0"].location.x += 0.01
    moved = render(scene)
    grid = next(o for o in bpy.data.objects if o.name.startswith("Grid"))
    grid.data.vertices[0].co.z += 0.01
    grid.data.update()
    edited = render(scene)

    ratio = window["first_pixel"] / first_setup
    ratio_without_training = window["first_pixel"] / first["setup"]
    rows = [("first render", first), ("window width changed", window), ("one object moved", moved),
            ("big mesh edited", edited)]
    print(f"{'render':24s} {'first pixel s':>13s} {'set-up s':>9s} {'export s':>9s} {'training s':>10s}  skipped")
    for name, r in rows:
        print(f"{name:24s} {r['first_pixel']:13.3f} {r['setup']:9.3f} {r['export']:9.3f} {r['training']:10.3f}  "
              + "; ".join(s.split(':')[0] for s in r["skipped"]))
    print(f"triangles {first['triangles']:,}: F12 -> first pixel after a window-width change / first render's "
          f"set-up (export + BVH + training) = {window['first_pixel']:.3f} / {first_setup:.3f} = {ratio:.3f}; "
          f"/ (export + BVH) alone = {ratio_without_training:.3f}")
    result = {"blender": bpy.app.version_string, "triangles": first["triangles"], "size": args.size,
              "samples": args.samples, "first_render_setup_seconds": first_setup, "ratio": ratio,
              "ratio_to_export_and_bvh": ratio_without_training,
              "renders": {name: r for name, r in rows}}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"bench_rerender_{bpy.app.version_string.split()[0]}.json").write_text(json.dumps(result, indent=1))
    print("BENCH_RERENDER " + json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
