"""Throughput: the path tracer's rays and camera samples per second against the limits raw Embree sets on
the same rays, and against Mitsuba 3's samples per second on the same scene, in one run.

Per scene (the Cornell box, the two rooms, the Cornell box with a 1.3 M-triangle sphere):
1. Render once with ray recording on, keeping the first N rays the tracer casts (camera, bounce and
   shadow rays, as they occur).
2. Time renders without recording (classic roulette, the error benchmark's max depth): tracer rays/s
   (all rays, the whole render: shading, sampling, film) and camera samples/s.
3. Replay the recorded rays through Embree alone on the same thread count, one call per ray
   (rtcIntersect1 / rtcOccluded1) and in packets of 8 in recorded order (rtcIntersect8 / rtcOccluded8):
   the two limits a tracer issuing these rays can reach.
4. Mitsuba 3 (llvm_ad_rgb, core/benchmarks/mitsuba_peer.py) renders the same scene for a time budget with
   the same max depth and roulette from the same vertex on (its rr_depth = the core's rr_min_depth; its
   survival probability is capped at 0.95, the core's at 1): its camera samples/s.
The machine is shared and noisy: each repeat alternates the measurements, and medians are reported.

    python3 build.py bench rays [--scenes cornell_box dense_box] [--samples 32 --repeats 3] [--no-mitsuba]
"""
from __future__ import annotations

import argparse
import importlib
import json
import statistics
import sys
import tempfile
from pathlib import Path

import adrrs_core as core
from bench_common import MAX_DEPTH, MITSUBA_SCRIPT, _run_peer
from scenes.spec import to_core

SIZES = {"cornell_box": (128, 128), "two_rooms": (128, 96), "dense_box": (128, 128)}


def settings_for(args, record=0):
    s = core.RenderSettings()
    s.samples, s.seed, s.threads, s.record_rays = args.samples, 1, args.threads, record
    s.roulette, s.max_depth = "classic", MAX_DEPTH
    return s


def replay_rate(recording, threads: int, packets: bool, at_least: float) -> float:
    """Rays/s of the recorded rays through Embree alone, replayed for at least `at_least` seconds."""
    replayed, seconds = 0, 0.0
    while seconds < at_least:
        count, s = recording.time_recorded_rays(threads, packets=packets)
        replayed, seconds = replayed + count, seconds + s
    return replayed / seconds


def mitsuba_rate(scene_name: str, w: int, h: int, seconds: float, rr_depth: int) -> float:
    """Mitsuba's camera samples per second over a `seconds` budget (its kernel compilation untimed)."""
    with tempfile.TemporaryDirectory() as tmp:
        r = _run_peer("Mitsuba", [MITSUBA_SCRIPT, scene_name, Path(tmp) / "m.exr", seconds, 1, w, h, MAX_DEPTH,
                                  rr_depth])
    return r["spp"] * w * h / r["seconds"]


def measure_scene(name: str, args) -> dict:
    w, h = (args.size, args.size) if args.size else SIZES[name]
    scene, camera = to_core(importlib.import_module(f"scenes.{name}").build(w, h))
    recording = core.RenderSession(scene, camera, settings_for(args, args.record))
    recording.start()
    recording.wait()
    threads = recording.stats()["threads"]
    runs = {k: [] for k in ("tracer_rays", "tracer_samples", "raw_single", "raw_packets", "mitsuba_samples")}
    for i in range(args.repeats):
        _, stats = core.render(scene, camera, settings_for(args))
        runs["tracer_rays"].append(stats["rays"] / stats["seconds"])
        runs["tracer_samples"].append(stats["samples_per_pixel"] * w * h / stats["seconds"])
        at_least = 0.5 * stats["seconds"]  # replay long enough to be timed as reliably as the render
        runs["raw_single"].append(replay_rate(recording, threads, False, at_least))
        runs["raw_packets"].append(replay_rate(recording, threads, True, at_least))
        if args.mitsuba:
            rr_depth = settings_for(args).rr_min_depth
            runs["mitsuba_samples"].append(mitsuba_rate(name, w, h, args.mitsuba_seconds, rr_depth))
        print(f"[{name}] repeat {i + 1}/{args.repeats}: tracer {runs['tracer_rays'][-1] / 1e6:.2f} Mrays/s "
              f"{runs['tracer_samples'][-1] / 1e6:.3f} Msamples/s; "
              f"raw rtcIntersect1 {runs['raw_single'][-1] / 1e6:.2f}, "
              f"packets of 8 {runs['raw_packets'][-1] / 1e6:.2f} Mrays/s"
              + (f"; Mitsuba {runs['mitsuba_samples'][-1] / 1e6:.3f} Msamples/s" if args.mitsuba else ""),
              file=sys.stderr)
    med = {k: statistics.median(v) if v else None for k, v in runs.items()}
    result = {
        "scene": name, "width": w, "height": h, "samples": args.samples, "threads": threads,
        "triangles": scene.commit()["triangles"], "recorded_rays": recording.stats()["rays"],
        "tracer_rays_per_second": med["tracer_rays"], "tracer_samples_per_second": med["tracer_samples"],
        "raw_single_rays_per_second": med["raw_single"], "raw_packet_rays_per_second": med["raw_packets"],
        "mitsuba_samples_per_second": med["mitsuba_samples"],
        "tracer_over_raw_single": med["tracer_rays"] / med["raw_single"],
        "tracer_over_raw_packets": med["tracer_rays"] / med["raw_packets"],
        "packets_over_single": med["raw_packets"] / med["raw_single"],
        "samples_over_mitsuba": med["tracer_samples"] / med["mitsuba_samples"] if args.mitsuba else None,
        "runs": runs,
    }
    return result


def table(results) -> str:
    rows = ["| scene | triangles | tracer Mrays/s | raw 1-ray | raw packets | tracer ÷ packets | "
            "our Msamples/s | Mitsuba Msamples/s | ours ÷ Mitsuba |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        m = r["mitsuba_samples_per_second"]
        rows.append(f"| {r['scene']} | {r['triangles']:,} | {r['tracer_rays_per_second'] / 1e6:.2f} | "
                    f"{r['raw_single_rays_per_second'] / 1e6:.2f} | {r['raw_packet_rays_per_second'] / 1e6:.2f} | "
                    f"{r['tracer_over_raw_packets']:.2f} | {r['tracer_samples_per_second'] / 1e6:.3f} | "
                    + (f"{m / 1e6:.3f} | {r['samples_over_mitsuba']:.2f} |" if m else "– | – |"))
    return "\n".join(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", nargs="+", default=list(SIZES), choices=list(SIZES))
    parser.add_argument("--size", type=int, default=0, help="square image of this size (default: per scene)")
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--record", type=int, default=2_000_000, help="rays replayed through raw Embree")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--mitsuba-seconds", type=float, default=5.0)
    parser.add_argument("--no-mitsuba", dest="mitsuba", action="store_false")
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--quick", action="store_true",
                        help="the Cornell box only, 16 spp, 500k rays, one repeat, Mitsuba for 2 s")
    args = parser.parse_args(argv)
    if args.quick:
        args.scenes, args.samples, args.record = ["cornell_box"], 16, 500_000
        args.repeats, args.mitsuba_seconds = 1, 2.0

    results = [measure_scene(name, args) for name in args.scenes]
    summary = {"benchmark": "rays", "max_depth": MAX_DEPTH, "roulette": "classic", "embree": core.EMBREE_DESCRIPTION,
               "scenes": results}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_rays.json").write_text(json.dumps(summary, indent=2))
    print(table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
