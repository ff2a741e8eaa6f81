"""Adaptive sampling: time against error with and without it (`python3 build.py bench adaptive`).

For each scene and roulette mode: one render with every pixel getting all its samples, then one per
noise threshold, all in one run with the same sample budget. Per render: seconds, relMSE against the
benchmark's cached reference (bench_common.reference), efficiency 1 / (relMSE x seconds), samples per
pixel taken on average, and the image mean over the reference's (the bias adaptive sampling brings,
with the render's own noise in it). "Time to the same relMSE": how long the render without adaptive
sampling would need to reach the adaptive render's relMSE (its measured efficiency: error falls as
1 / time), over the adaptive render's seconds. Writes <out>/adaptive.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import adrrs_core as core
from adrrs_core.metrics import rel_mse
from bench_common import MAX_DEPTH, ROOT, SCENES, reference
from scenes.spec import to_core


def render(scene_name, roulette, samples, threshold, seed):
    module, w, h = SCENES[scene_name]
    scene, camera = to_core(module.build(w, h))
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.roulette, settings.max_depth = samples, seed, roulette, MAX_DEPTH
    settings.adaptive_threshold = threshold
    start = time.perf_counter()
    image, stats = core.render(scene, camera, settings)
    return image, stats, time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    parser.add_argument("--scenes", nargs="+", default=["cornell_box", "two_rooms"], choices=sorted(SCENES))
    parser.add_argument("--modes", nargs="+", default=["classic", "adrrs"])
    parser.add_argument("--samples", type=int, default=1024)
    parser.add_argument("--thresholds", type=float, nargs="+", default=[0.1, 0.05, 0.02, 0.01])
    parser.add_argument("--reference-time", type=float, default=60.0)
    parser.add_argument("--quick", action="store_true", help="256 samples, thresholds 0.05 and 0.02, 20 s references")
    args = parser.parse_args(argv)
    if args.quick:
        args.samples, args.thresholds, args.reference_time = 256, [0.05, 0.02], 20.0
    rows = []
    for scene_name in args.scenes:
        ref, own = reference(scene_name, args.reference_time, ROOT / "bench")
        for mode in args.modes:
            base = None
            for threshold in [0.0, *args.thresholds]:
                image, stats, seconds = render(scene_name, mode, args.samples, threshold, 11)
                error = rel_mse(image, ref)
                row = {"scene": scene_name, "mode": mode, "threshold": threshold, "seconds": seconds,
                       "rel_mse": error, "efficiency": 1.0 / (error * seconds),
                       "mean_samples": stats["adaptive"]["mean_samples"] if threshold else float(args.samples),
                       "mean_ratio": float(image[..., :3].mean() / ref[..., :3].mean()),
                       "reference_own_rel_mse": own}
                if base is None:
                    base = row
                else:
                    # seconds the render without adaptive sampling needs for this relMSE, over these seconds
                    row["time_to_same_error_ratio"] = base["rel_mse"] * base["seconds"] / error / seconds
                rows.append(row)
                speed_up = row.get("time_to_same_error_ratio")
                print(f"{scene_name:12s} {mode:8s} threshold {threshold:<6g} {seconds:7.2f} s  relMSE {error:.5f}  "
                      f"efficiency {row['efficiency']:8.2f}  mean spp {row['mean_samples']:7.1f}  "
                      f"mean/ref {row['mean_ratio']:.4f}"
                      + (f"  speed-up at equal error {speed_up:.2f}x" if speed_up else ""), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "adaptive.json").write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
