"""ADRRS against classic roulette at equal wall time (training included), against a long reference.

For each scene: a reference (the mean of one long classic and one long adrrs render, independent
seeds; cached in out/), then `--seeds` renders per mode, each stopped by the same time limit. Reported
per mode: relMSE (epsilon 0.01), relMSE with the 0.1% worst pixels dropped, seconds, samples per pixel,
efficiency 1/(relMSE * seconds), as mean and standard deviation over seeds; and the ratio of classic's
relMSE to adrrs'. The reference's own error adds to every relMSE; its share is reported too.

    python3 build.py bench adrrs [--time 10 --seeds 3 --reference-time 120]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


import adrrs_core as core
from adrrs_core.image_io import write_png_preview
from adrrs_core.metrics import rel_mse
from bench_common import reference, render_core

# The two-rooms scene (lit through a gap) and the Cornell box of bench_error.py.
SCENE_NAMES = ("two_rooms", "cornell_box")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--time", type=float, default=10.0, help="seconds per render (training included)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--reference-time", type=float, default=120.0, help="seconds per reference half")
    parser.add_argument("--scenes", nargs="+", default=list(SCENE_NAMES), choices=list(SCENE_NAMES))
    parser.add_argument("--adrrs", nargs="*", default=[], metavar="SETTING=VALUE",
                        help="extra RenderSettings for the adrrs runs, e.g. window_width=3 max_split=4")
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--quick", action="store_true", help="2 s renders, 2 seeds, 2 x 15 s references")
    args = parser.parse_args(argv)
    if args.quick:
        args.time, args.seeds, args.reference_time = 2.0, 2, 15.0
    adrrs_extra = {}
    for item in args.adrrs:
        name, _, value = item.partition("=")
        if not hasattr(core.RenderSettings(), name) or not value:
            parser.error(f"--adrrs {item}: expected SETTING=VALUE with a RenderSettings field")
        adrrs_extra[name] = type(getattr(core.RenderSettings(), name))(value)
    args.out.mkdir(parents=True, exist_ok=True)

    results = {"benchmark": "adrrs", "time_per_render": args.time, "seeds": args.seeds, "adrrs_settings": adrrs_extra,
               "scenes": {}}
    for scene_name in args.scenes:
        ref, ref_error = reference(scene_name, args.reference_time, args.out)
        scene_result = {"reference_rel_mse_estimate": ref_error}
        for mode in ("classic", "adrrs"):
            runs = []
            for seed in range(args.seeds):
                extra = adrrs_extra if mode == "adrrs" else {}
                image, stats = render_core(scene_name, mode, args.time, seed, **extra)
                runs.append({"rel_mse": rel_mse(image, ref), "rel_mse_drop_0.1%": rel_mse(image, ref, drop_worst=0.001),
                             "seconds": stats["seconds"], "spp": stats["samples_per_pixel"],
                             "training_seconds": stats["adrrs"]["training_seconds"]})
                if seed == 0:
                    write_png_preview(args.out / f"bench_{scene_name}_{mode}.png", image)
                print(f"[{scene_name}] {mode} seed {seed}: relMSE {runs[-1]['rel_mse']:.5f}, "
                      f"{runs[-1]['spp']} spp in {runs[-1]['seconds']:.1f} s", file=sys.stderr)
            summary = {}
            for key in ("rel_mse", "rel_mse_drop_0.1%", "seconds", "spp"):
                values = [r[key] for r in runs]
                summary[key] = {"mean": statistics.mean(values),
                                "std": statistics.stdev(values) if len(values) > 1 else 0.0}
            eff = [1.0 / (r["rel_mse"] * r["seconds"]) for r in runs]
            summary["efficiency"] = {"mean": statistics.mean(eff),
                                     "std": statistics.stdev(eff) if len(eff) > 1 else 0.0}
            summary["runs"] = runs
            scene_result[mode] = summary
        scene_result["rel_mse_ratio_classic_over_adrrs"] = (scene_result["classic"]["rel_mse"]["mean"] /
                                                           scene_result["adrrs"]["rel_mse"]["mean"])
        scene_result["efficiency_ratio_adrrs_over_classic"] = (scene_result["adrrs"]["efficiency"]["mean"] /
                                                              scene_result["classic"]["efficiency"]["mean"])
        results["scenes"][scene_name] = scene_result
        print(f"[{scene_name}] relMSE classic/adrrs = {scene_result['rel_mse_ratio_classic_over_adrrs']:.2f}",
              file=sys.stderr)

    suffix = "".join(f"_{k}={v}" for k, v in adrrs_extra.items())
    (args.out / f"bench_adrrs{suffix}.json").write_text(json.dumps(results, indent=2))
    print(json.dumps({name: {"rel_mse_classic": r["classic"]["rel_mse"]["mean"],
                             "rel_mse_adrrs": r["adrrs"]["rel_mse"]["mean"],
                             "ratio": r["rel_mse_ratio_classic_over_adrrs"]} for name, r in results["scenes"].items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
