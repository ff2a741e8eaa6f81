"""Instructions per camera sample: a measure of the tracer's cost that this machine's noise does not reach.

Timings here vary by 10-25% from run to run (a shared 2-core VM), and `perf stat` has no hardware
counters in it, so a change of a few per cent in the tracer's own work cannot be timed. Valgrind's
callgrind counts the instructions every shared object executes, exactly and repeatably. Per scene and
mode, two renders of a fixed sample count (one thread, one seed, N and 2N samples per pixel) run under
callgrind; the difference of their counts over the difference of their camera samples is what one more
camera sample costs. Start-up, the scene's build and Python cancel out; training, a fixed share of the
samples, is included as its share. The count is split by object: the core module, Embree, and the rest
(libm's sincos, libc, ...).

Instructions are not time: a cache miss or a mispredicted branch costs many cycles and counts as one,
and under valgrind Embree runs its AVX2 kernels (valgrind has no AVX-512), not what a native run on an
AVX-512 machine picks. The counts rank changes to the tracer's arithmetic and control flow; `bench rays`
times them.

    python3 build.py bench instructions [--scenes cornell_box two_rooms] [--modes classic adrrs+sobol]
        [--samples 20] [--scale 0.5]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

from bench_common import MAX_DEPTH, ROOT, SCENES, mode_settings

MODES = ("classic", "adrrs", "adrrs+sobol", "adrrs+guiding+sobol")
PARTS = ("core", "embree", "other")


def part_of(object_path: str) -> str:
    name = Path(object_path).name
    if name.startswith("_core.") and "adrrs_core" in object_path:
        return "core"
    return "embree" if name.startswith("libembree") else "other"


def instructions_by_object(callgrind_out: str) -> Counter:
    """Self instructions (event Ir) per part, read from a callgrind output file.

    Cost lines count for the current `ob=` object; the line after a `calls=` line is the inclusive
    cost of that call (already counted where the callee ran), so it is skipped. Object names are
    compressed: "(id) name" defines an id, "(id)" alone refers to it, and a name may be defined first
    in a `cob=` line (the object a call goes to).
    """
    names, totals = {}, Counter()
    current, after_call = "", False

    def resolve(ref: str) -> str:
        if not ref.startswith("("):
            return ref
        ident, _, name = ref.partition(")")
        if name.strip():
            names[ident] = name.strip()
        return names.get(ident, "")

    for line in callgrind_out.splitlines():
        if line.startswith("ob="):
            current = resolve(line[3:].strip())
        elif line.startswith("cob="):
            resolve(line[4:].strip())
        elif line.startswith("calls="):
            after_call = True
        elif line[:1].isdigit() or line[:1] in "+-*":
            if after_call:
                after_call = False
                continue
            fields = line.split()
            if len(fields) >= 2:
                totals[part_of(current)] += int(fields[1])
    return totals


def render_child(scene_name: str, mode: str, spp: int, scale: float) -> None:
    """In the child process (under callgrind): one fixed-sample render; prints its statistics."""
    import adrrs_core as core
    from scenes.spec import to_core

    module, w, h = SCENES[scene_name]
    w, h = max(8, round(w * scale)), max(8, round(h * scale))
    scene, camera = to_core(module.build(w, h))
    roulette, extra = mode_settings(mode)
    s = core.RenderSettings()
    s.samples, s.seed, s.threads, s.max_depth, s.roulette = spp, 1, 1, MAX_DEPTH, roulette
    for name, value in extra.items():
        setattr(s, name, value)
    _, stats = core.render(scene, camera, s)
    print("ADRRS_RESULT " + json.dumps({"pixels": w * h, "spp": stats["samples_per_pixel"], "rays": stats["rays"],
                                        "paths": stats["paths"]}))


def counted_render(scene_name: str, mode: str, spp: int, scale: float, tmp: Path) -> tuple[Counter, dict]:
    out = tmp / f"callgrind.{scene_name}.{mode}.{spp}"
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, __file__,
           "--child", scene_name, mode, str(spp), str(scale)]
    path = os.pathsep.join(x for x in (str(ROOT), os.environ.get("PYTHONPATH", "")) if x)  # the `scenes` package
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=path))
    lines = [x for x in proc.stdout.splitlines() if x.startswith("ADRRS_RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"the counted render failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")
    return instructions_by_object(out.read_text()), json.loads(lines[-1][len("ADRRS_RESULT "):])


def measure(scene_name: str, mode: str, samples: int, scale: float, tmp: Path) -> dict:
    (low, low_stats), (high, high_stats) = (counted_render(scene_name, mode, n, scale, tmp)
                                            for n in (samples, 2 * samples))
    camera_samples = (high_stats["spp"] - low_stats["spp"]) * high_stats["pixels"]
    if camera_samples <= 0:
        raise RuntimeError(f"{scene_name} {mode}: the two renders drew the same number of samples")
    per_sample = {p: (high[p] - low[p]) / camera_samples for p in PARTS}
    rays = (high_stats["rays"] - low_stats["rays"]) / camera_samples
    paths = (high_stats["paths"] - low_stats["paths"]) / camera_samples
    total = sum(per_sample.values())
    return {"scene": scene_name, "mode": mode, "pixels": high_stats["pixels"], "samples": [samples, 2 * samples],
            "instructions_per_sample": total, **{f"{p}_per_sample": per_sample[p] for p in PARTS},
            "rays_per_sample": rays, "paths_per_sample": paths,
            "instructions_per_ray": total / rays if rays > 0 else None}


def table(results) -> str:
    rows = ["| scene | mode | instructions / sample | core | Embree | other | rays / sample | instructions / ray |",
            "|---|---|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| {r['scene']} | {r['mode']} | {r['instructions_per_sample']:,.0f} | "
                    f"{r['core_per_sample']:,.0f} | {r['embree_per_sample']:,.0f} | {r['other_per_sample']:,.0f} | "
                    f"{r['rays_per_sample']:.2f} | {r['instructions_per_ray']:,.0f} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        scene_name, mode, spp, scale = argv[1:5]
        render_child(scene_name, mode, int(spp), float(scale))
        return 0
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", nargs="+", default=["cornell_box", "two_rooms", "glossy_cornell"],
                        choices=list(SCENES))
    parser.add_argument("--modes", nargs="+", default=list(MODES))
    parser.add_argument("--samples", type=int, default=20,
                        help="samples per pixel of the smaller render (the other has twice as many); a multiple "
                             "of 20 keeps the training share (15%%) and guiding's learning share (50%%) whole")
    parser.add_argument("--scale", type=float, default=0.5, help="image size as a share of the bench scene's")
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--quick", action="store_true", help="the Cornell box, classic, 2 and 4 spp at 32 x 32")
    args = parser.parse_args(argv)
    if args.quick:
        args.scenes, args.modes, args.samples, args.scale = ["cornell_box"], ["classic"], 2, 0.25
    for mode in args.modes:
        mode_settings(mode)  # an unknown mode fails here, before any render
    if not shutil.which("valgrind"):
        print("bench instructions needs valgrind (Debian: apt-get install valgrind)", file=sys.stderr)
        return 2
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene_name in args.scenes:
            for mode in args.modes:
                results.append(measure(scene_name, mode, args.samples, args.scale, Path(tmp)))
                r = results[-1]
                print(f"[{scene_name}] {mode}: {r['instructions_per_sample']:,.0f} instructions per camera sample "
                      f"(core {r['core_per_sample']:,.0f}, Embree {r['embree_per_sample']:,.0f})", file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_instructions.json").write_text(json.dumps(
        {"benchmark": "instructions", "max_depth": MAX_DEPTH, "threads": 1, "results": results}, indent=2))
    print(table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
