"""Viewport latency in Blender 3.4 with a window (under Xvfb): how long after a view change (orbit) and
after a material change the 3D viewport draws the new image, on a ~1M-triangle scene
(bench_export.big_scene) in Rendered shading.

`python3 build.py bench viewport [--triangles N] [--repeats K]` starts a virtual X server and Blender with
a window running this file; inside Blender the same file drives the session from a timer. Reported per
change (median and max over the repeats):
- restart -> image: the core's first (coarse) image of the new view or scene is ready;
- restart -> drawn: view_draw drew it (the same redraw, for a view change);
- change -> drawn: from the edit to that draw, which includes Blender getting to its next redraw;
- for a material change also the sync (export + core scene update) in view_update;
- the redraw floor: one redraw of the same viewport in Solid shading (software OpenGL under Xvfb costs
  a tenth of a second or more; on a GPU it is milliseconds), so change -> drawn can be read against it.
Writes out/bench_viewport.json."""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
INSIDE = os.environ.get("ADRRS_BENCH_INSIDE") == "1"


def parse(argv):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=8)
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    parser.add_argument("--blender", default="blender", help="the Blender binary (default: blender on PATH)")
    parser.add_argument("--quick", action="store_true", help="200k triangles, 3 repeats")
    args = parser.parse_args(argv)
    if args.quick:
        args.triangles, args.repeats = 200_000, 3
    return args


# ---- outside Blender: start the X server and Blender -----------------------------------------------

def launch(args):
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "blender_tests"))
    import site

    from blender_helpers import VirtualDisplay
    from build import blender_env
    args.out.mkdir(parents=True, exist_ok=True)
    empty = args.out / "bench_viewport_empty.blend"
    env = dict(blender_env(os.environ), PYTHONPATH=str(ROOT), ADRRS_SITE_PACKAGES=site.getsitepackages()[0])
    # A file on the command line: Blender then shows no splash screen over the viewport.
    subprocess.run([args.blender, "-b", "--factory-startup", "--python-expr",
                    f"import bpy; bpy.ops.wm.save_as_mainfile(filepath={str(empty)!r})"],
                   env=env, check=True, capture_output=True)
    with VirtualDisplay() as display:
        proc = subprocess.run([args.blender, "--factory-startup", str(empty), "--python", __file__, "--",
                               "--triangles", str(args.triangles), "--repeats", str(args.repeats), "--out",
                               str(args.out)], env=dict(env, DISPLAY=display, ADRRS_BENCH_INSIDE="1"),
                              capture_output=True, text=True, timeout=1800)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("ADRRS_BENCH ")]
    if proc.returncode != 0 or not lines:
        sys.stdout.write(proc.stdout[-4000:] + proc.stderr[-4000:])
        raise SystemExit(f"the viewport benchmark failed (exit {proc.returncode})")
    result = json.loads(lines[-1][len("ADRRS_BENCH "):])
    empty.unlink(missing_ok=True)
    report(result)
    (args.out / "bench_viewport.json").write_text(json.dumps(result, indent=1))
    print(json.dumps(result))


def report(r):
    def row(name, values):
        values = [v for v in values if v is not None]
        if not values:
            return f"{name:34s} {'-':>10s} {'-':>10s}"
        return f"{name:34s} {1000 * statistics.median(values):10.1f} {1000 * max(values):10.1f}"
    print(f"Blender {r['blender']}, {r['triangles']:,} triangles, viewport {r['region']}, {r['repeats']} repeats")
    print(f"{'':34s} {'median ms':>10s} {'max ms':>10s}")
    view, material = r["view_changes"], r["material_changes"]
    print(row("view change: restart -> image", [t["restart_to_image"] for t in view]))
    print(row("view change: restart -> drawn", [t["restart_to_draw"] for t in view]))
    print(row("view change: change -> drawn", [t["change_to_draw"] for t in view]))
    print(row("material: sync (export + scene)", [t["sync_seconds"] for t in material]))
    print(row("material: restart -> drawn", [t["restart_to_draw"] for t in material]))
    print(row("material: change -> drawn", [t["change_to_draw"] for t in material]))
    print(row("redraw floor (Solid shading)", r["solid_redraws"]))
    print(f"material updates: {[t['core_scene'] for t in material]}")


# ---- inside Blender (a window) ---------------------------------------------------------------------

def inside(args):
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(HERE))
    from tools.core_path import add_core_to_path
    add_core_to_path()
    import bpy
    from mathutils import Quaternion

    from bench_export import big_scene
    from tools.blender_addon import enable_addon

    enable_addon(prefer_installed=False)
    viewport = sys.modules["adrrs"].viewport
    result = {"blender": bpy.app.version_string, "repeats": args.repeats}

    def view_area():
        return next(a for a in bpy.context.window_manager.windows[0].screen.areas if a.type == "VIEW_3D")

    def steps():
        yield 1.0
        scene = big_scene(args.triangles)
        scene.render.engine = "ADRRS"
        scene.adrrs.viewport_samples = 0
        area = view_area()
        space = area.spaces.active
        region = next(r for r in area.regions if r.type == "WINDOW")
        result["region"] = f"{region.width}x{region.height}"
        result["triangles"] = sum(len(o.data.polygons) * 2 for o in scene.objects if o.type == "MESH"
                                  and o.name.startswith("Grid"))
        space.region_3d.view_perspective = "CAMERA"
        space.shading.type = "RENDERED"
        t0 = time.monotonic()
        while time.monotonic() - t0 < 120:
            yield 0.5
            renders = viewport.live()
            if renders and renders[0].divisor == 1 and renders[0].first_image_seconds is not None:
                break
        render = viewport.live()[0]
        result["first_update"] = render.update_log[0] if render.update_log else None
        yield 2.0

        space.region_3d.view_perspective = "PERSP"
        yield 2.0
        view_changes = []
        for _ in range(args.repeats):
            rv3d = space.region_3d
            rv3d.view_rotation = Quaternion((0.0, 0.0, 1.0), 0.03) @ rv3d.view_rotation
            changed = time.monotonic()
            area.tag_redraw()
            yield 1.5
            view_changes.append({"restart_to_image": render.first_image_seconds,
                                 "restart_to_draw": render.first_draw_seconds,
                                 "change_to_draw": None if render.first_drawn_at is None
                                 else render.first_drawn_at - changed})
        result["view_changes"] = view_changes

        material = bpy.data.materials["red"]
        node = next(n for n in material.node_tree.nodes if n.type in ("BSDF_DIFFUSE", "BSDF_PRINCIPLED"))
        material_changes = []
        for k in range(args.repeats):
            syncs = len(render.update_log)
            node.inputs[0].default_value = (0.63, 0.075 + 0.01 * (k % 2), 0.05, 1.0)  # never the start value
            changed = time.monotonic()
            t0 = time.monotonic()
            while time.monotonic() - t0 < 10 and (render.first_drawn_at is None or render.first_drawn_at < changed
                                                 or len(render.update_log) == syncs):
                yield 0.02
            entry = render.update_log[-1] if len(render.update_log) > syncs else {}
            material_changes.append({"sync_seconds": entry.get("seconds"), "core_scene": entry.get("core_scene"),
                                     "meshes_read": entry.get("meshes_read"),
                                     "restart_to_draw": render.first_draw_seconds,
                                     "change_to_draw": None if render.first_drawn_at is None
                                     else render.first_drawn_at - changed})
            yield 1.0
        result["material_changes"] = material_changes

        space.shading.type = "SOLID"
        yield 1.0
        gaps, last = [], time.monotonic()
        for _ in range(12):
            area.tag_redraw()
            yield 0.0
            now = time.monotonic()
            gaps.append(now - last)
            last = now
        result["solid_redraws"] = gaps[2:]

    runner = steps()

    def tick():
        try:
            return next(runner)
        except StopIteration:
            print("ADRRS_BENCH " + json.dumps(result), flush=True)
            os._exit(0)
        except Exception:
            import traceback
            traceback.print_exc()
            sys.stderr.flush()
            os._exit(1)

    bpy.app.timers.register(tick, first_interval=0.5)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    if INSIDE:
        inside(parse(argv))
    else:
        launch(parse(argv))
