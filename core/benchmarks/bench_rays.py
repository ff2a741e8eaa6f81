"""Throughput of the full path tracer against raw Embree on the same scene and rays, in one run.

1. Render the Cornell box once with ray recording on, keeping the first N rays the tracer casts (camera,
   bounce and shadow rays, as they occur).
2. Time renders without recording: tracer rays per second (all rays, whole render: shading, sampling,
   film included).
3. Replay the recorded rays through rtcIntersect1 / rtcOccluded1 alone with the same thread count.
Repeats alternate the two measurements (the machine is shared and noisy) and report medians.

    python3 build.py bench [--width 256 --height 256 --samples 64 --repeats 3]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import adrrs_core as core
from scenes import cornell_box
from scenes.spec import to_core


def settings_for(args, record=0):
    s = core.RenderSettings()
    s.samples, s.seed, s.threads, s.record_rays = args.samples, 1, args.threads, record
    return s


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=256)
    parser.add_argument("--samples", type=int, default=64)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--record", type=int, default=2_000_000, help="rays replayed through raw Embree")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--quick", action="store_true", help="128 x 128, 16 spp, 500k rays, one repeat")
    args = parser.parse_args(argv)
    if args.quick:
        args.width = args.height = 128
        args.samples, args.record, args.repeats = 16, 500_000, 1

    scene, camera = to_core(cornell_box.build(), args.width, args.height)
    recording = core.RenderSession(scene, camera, settings_for(args, args.record))
    recording.start()
    recording.wait()
    threads = recording.stats()["threads"]

    tracer_rps, raw_rps, ratios = [], [], []
    for i in range(args.repeats):
        image, stats = core.render(scene, camera, settings_for(args))
        tracer_rps.append(stats["rays"] / stats["seconds"])
        replayed, seconds = 0, 0.0
        while seconds < 0.5 * stats["seconds"]:  # replay long enough to be timed as reliably as the render
            count, s = recording.time_recorded_rays(threads)
            replayed, seconds = replayed + count, seconds + s
        raw_rps.append(replayed / seconds)
        ratios.append(tracer_rps[-1] / raw_rps[-1])
        print(f"repeat {i + 1}/{args.repeats}: tracer {tracer_rps[-1] / 1e6:.2f} Mrays/s, "
              f"raw Embree {raw_rps[-1] / 1e6:.2f} Mrays/s, ratio {ratios[-1]:.2f}", file=sys.stderr)

    tracer, raw = statistics.median(tracer_rps), statistics.median(raw_rps)
    result = {
        "benchmark": "rays", "scene": "cornell_box", "width": args.width, "height": args.height,
        "samples": args.samples, "threads": threads, "recorded_rays": count,
        "tracer_rays_per_second": tracer, "raw_embree_rays_per_second": raw, "ratio": statistics.median(ratios),
        "ratios": ratios,
        "tracer_runs": tracer_rps, "raw_runs": raw_rps, "embree": core.EMBREE_DESCRIPTION,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_rays.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
