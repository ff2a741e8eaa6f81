"""Export time of a large mesh: the depsgraph -> numpy arrays step of the add-on (export.export_scene),
and for context the core's scene build + BVH (RenderSession construction) of the result.

Runs in the bpy 5.0 module (`python3 build.py bench export`) or in a Blender binary
(`blender -b --python blender_tests/benchmarks/bench_export.py -- --triangles N`). The mesh: a grid of
~N triangles, smooth shaded, with a UV map and two material slots, placed once; plus 100 linked
duplicates of a small mesh. Prints a table and one JSON line."""
import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from tools.core_path import add_core_to_path  # noqa: E402

add_core_to_path()

import bpy  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon, engine_module  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402


def big_scene(triangles: int):
    scene = build_in_blender(cornell_box.build(64, 64))
    n = max(2, int(math.sqrt(triangles / 2)))  # n x n quads -> 2 n^2 triangles
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=n + 1, y_subdivisions=n + 1, size=1.5, location=(0, 0, 0.5),
                                    calc_uvs=True)
    grid = bpy.context.active_object
    mesh = grid.data
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    mesh.materials.append(bpy.data.materials["white"])
    mesh.materials.append(bpy.data.materials["red"])
    mesh.polygons.foreach_set("material_index", [i % 2 for i in range(len(mesh.polygons))])
    mesh.update()
    small = bpy.data.meshes.new("small")
    small.from_pydata([(0, 0, 0), (0.05, 0, 0), (0, 0.05, 0)], [], [(0, 1, 2)])
    for i in range(100):
        obj = bpy.data.objects.new(f"dup{i}", small)
        obj.location = (-0.9 + 0.018 * i, 0.8, 0.1)
        scene.collection.objects.link(obj)
    return scene


def _proc_mib(key: str) -> float:
    import re
    with open("/proc/self/status") as f:
        return int(re.search(key + r":\s+(\d+)", f.read()).group(1)) / 1024.0


def texture_export(export, size: int) -> dict:
    """Seconds and peak memory of reading one size x size 8-bit image (images.image_texels): the peak
    resident size is reset just before (Linux /proc/self/clear_refs), so the peak is this read's."""
    import numpy as np
    image = bpy.data.images.new("bench_texture", size, size)
    image.pixels.foreach_set(np.random.default_rng(1).random(size * size * 4, dtype=np.float32))
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    base = _proc_mib("VmRSS")
    t0 = time.perf_counter()
    texels, _ = sys.modules[export.__package__ + ".images"].image_texels(image, [])
    seconds = time.perf_counter() - t0
    peak = _proc_mib("VmHWM") - base
    bpy.data.images.remove(image)
    return {"size": size, "seconds": seconds, "peak_mib": peak, "float_copy_mib": size * size * 16 / 2**20,
            "texels_mib": texels.nbytes / 2**20}


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    parser.add_argument("--texture-size", type=int, default=8192,
                        help="also read one 8-bit RGBA image of this size (0: skip), with its peak memory")
    parser.add_argument("--quick", action="store_true", help="200k triangles, one repeat, a 2048^2 texture")
    args = parser.parse_args(argv)
    if args.quick:
        args.triangles, args.repeats, args.texture_size = 200_000, 1, 2048

    enable_addon(prefer_installed=False)
    package = engine_module().__name__.rsplit(".", 1)[0]
    export = sys.modules[package + ".export"]
    bridge = sys.modules[package + ".core_bridge"]
    core = sys.modules[package + ".core_loader"].core()
    scene = big_scene(args.triangles)
    scene.render.engine = "ADRRS"
    depsgraph = bpy.context.evaluated_depsgraph_get()
    times, build_times = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        exported = export.export_scene(depsgraph)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        core_scene = bridge.build_core_scene(core, exported)
        camera = bridge.build_core_camera(core, exported.camera)
        core.RenderSession(core_scene, camera, core.RenderSettings())
        build_times.append(time.perf_counter() - t0)
    import resource
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux
    result = {"blender": bpy.app.version_string, "triangles": exported.triangles, "peak_rss_mib": peak_mib,
              "meshes": len(exported.meshes), "instances": len(exported.instances),
              "export_seconds_median": statistics.median(times), "export_seconds": times,
              "core_build_seconds_median": statistics.median(build_times)}
    print(f"Blender {result['blender']}: {result['triangles']:,} triangles in {result['meshes']} meshes, "
          f"{result['instances']} instances")
    print(f"  export (depsgraph -> arrays): median {result['export_seconds_median']:.3f} s of "
          f"{', '.join(f'{t:.3f}' for t in times)}")
    print(f"  core scene + BVH:            median {result['core_build_seconds_median']:.3f} s")
    print(f"  peak memory of the process:  {peak_mib:.0f} MiB (Blender, the scene, {args.repeats} exports and BVHs)")
    if args.texture_size:
        result["texture"] = texture_export(export, args.texture_size)
        t = result["texture"]
        print(f"  {t['size']}x{t['size']} 8-bit texture: {t['seconds']:.2f} s, peak {t['peak_mib']:.0f} MiB above "
              f"the memory before reading it (the float copy Blender hands out is {t['float_copy_mib']:.0f} MiB)")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"bench_export_{bpy.app.version_string.split()[0]}.json").write_text(json.dumps(result, indent=1))
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
