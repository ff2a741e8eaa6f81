"""Run time against error: for each benchmark scene, renders at several equal wall-time budgets with
roulette none / classic / adrrs / ears, classic and adrrs with path guiding (training included in the time),
and with the two peers on the same scene - Cycles in the bpy module and Mitsuba 3 (llvm_ad_rgb, its
`path` integrator; mitsuba_peer.py) - each against a long reference render. A scene Mitsuba cannot
express exactly (the glossy box's Principled closure) gets no Mitsuba row, and results.json says why.

Reference: the mean of a long classic and a long adrrs render with independent seeds (their difference
also estimates the reference's own error), cached in bench/ under a key of the scene, its resolution and
the engine's source digest, so it is re-used while neither changes. Metrics per render: relMSE
(epsilon 0.01), relMSE with the 0.1% worst pixels dropped, mean absolute relative error, seconds,
samples per pixel, efficiency 1 / (relMSE x seconds); mean and standard deviation over seeds.

Writes bench/results.json, bench/results.csv and bench/<scene>_error_vs_time.png (log-log, one line per
method).

    python3 build.py bench error            # budgets 2, 5, 10, 20 s, 3 seeds, 2 x 120 s references
    python3 build.py bench error --quick    # budgets 1, 3 s, 2 seeds, 2 x 20 s references: < 5 minutes
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np
from tqdm import tqdm

import adrrs_core as core
from adrrs_core.metrics import rel_mse
from bench_common import (ROOT, SCENES, engine_digest, mitsuba_unsupported, mode_settings, reference, render_core,
                          render_cycles, render_mitsuba)

# Core modes as bench_common.mode_settings reads them; the guide-fed adjoint only on request (it is off by
# default in the core too).
MODES = ("none", "classic", "adrrs", "adrrs+sobol", "ears", "classic+guiding", "adrrs+guiding", "cycles", "mitsuba")
ON_REQUEST = ("adrrs+guiding+adjoint", "ears+guiding", "classic+sobol", "adrrs+guiding+sobol", "classic+depthfirst",
              "adrrs+sobol+depthfirst")
PEERS = ("cycles", "mitsuba")


def mean_abs_rel_error(image, reference, epsilon=0.01):
    x = np.asarray(image, np.float64)[..., :3]
    r = np.asarray(reference, np.float64)[..., :3]
    return float((np.abs(x - r) / (r + epsilon)).mean())


def summarize(values):
    return {"mean": statistics.mean(values), "std": statistics.stdev(values) if len(values) > 1 else 0.0}


def plot(results, out: Path):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    for scene_name, per_mode in results["scenes"].items():
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for mode, points in per_mode["methods"].items():
            xs = [p["seconds"]["mean"] for p in points]
            ys = [p["rel_mse"]["mean"] for p in points]
            es = [p["rel_mse"]["std"] for p in points]
            ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=mode)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per render (s)")
        ax.set_ylabel("relMSE (eps 0.01)")
        ax.set_title(f"{scene_name} ({results['machine']['cpus']} threads)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"{scene_name}_error_vs_time.png", dpi=110)
        plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small budgets, 2 seeds, short references (< 5 min)")
    parser.add_argument("--budgets", type=float, nargs="+", help="seconds per render")
    parser.add_argument("--seeds", type=int)
    parser.add_argument("--reference-time", type=float, help="seconds per reference half")
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=list(MODES + ON_REQUEST))
    parser.add_argument("--out", type=Path, default=ROOT / "bench")
    args = parser.parse_args(argv)
    budgets = args.budgets or ([1.0, 3.0] if args.quick else [2.0, 5.0, 10.0, 20.0])
    seeds = args.seeds or (2 if args.quick else 3)
    ref_time = args.reference_time or (20.0 if args.quick else 120.0)
    args.out.mkdir(parents=True, exist_ok=True)

    results = {"benchmark": "error_vs_time", "budgets": budgets, "seeds": seeds, "reference_seconds": ref_time,
               "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "python": platform.python_version(), "embree": core.EMBREE_DESCRIPTION},
               "engine": engine_digest(), "scenes": {}}
    rows = []
    total = len(args.scenes) * len(budgets) * seeds * len(args.modes)
    with tempfile.TemporaryDirectory() as tmp, tqdm(total=total, unit="render", desc="bench error") as bar:
        for scene_name in args.scenes:
            ref, ref_error = reference(scene_name, ref_time, args.out, log=tqdm.write)
            skipped = {}
            for mode in args.modes:
                if mode == "mitsuba" and (reason := mitsuba_unsupported(scene_name)):
                    skipped[mode] = reason
                    tqdm.write(f"[{scene_name}] no Mitsuba row: {reason}")
                    bar.update(len(budgets) * seeds)
            modes = [m for m in args.modes if m not in skipped]
            # Interleaved: each seed renders every mode before the next seed starts, so a shared machine's
            # speed drifting over the run (1.4x within half an hour, measured) shifts all modes alike
            # instead of whichever mode ran in the slow minutes.
            runs = {(mode, budget): [] for mode in modes for budget in budgets}
            for budget in budgets:
                for seed in range(seeds):
                    for mode in modes:
                        if mode == "cycles":
                            image, seconds = render_cycles(scene_name, budget, seed + 1, Path(tmp))
                            spp = None
                        elif mode == "mitsuba":
                            image, seconds, spp = render_mitsuba(scene_name, budget, seed + 1, Path(tmp))
                        else:
                            roulette, extra = mode_settings(mode)
                            image, stats = render_core(scene_name, roulette, budget, seed, **extra)
                            seconds, spp = stats["seconds"], stats["samples_per_pixel"]
                        run = {"rel_mse": rel_mse(image, ref),
                               "rel_mse_drop_0.1%": rel_mse(image, ref, drop_worst=0.001),
                               "mare": mean_abs_rel_error(image, ref), "seconds": seconds, "spp": spp}
                        run["efficiency"] = 1.0 / (run["rel_mse"] * seconds)
                        runs[mode, budget].append(run)
                        rows.append({"scene": scene_name, "method": mode, "budget": budget, "seed": seed, **run})
                        bar.update(1)
                        bar.set_postfix_str(f"{scene_name} {mode} {budget:g}s relMSE {run['rel_mse']:.4g}")
            methods = {}
            for mode in modes:
                points = []
                for budget in budgets:
                    point = {"budget": budget}
                    for key in ("rel_mse", "rel_mse_drop_0.1%", "mare", "seconds", "efficiency"):
                        point[key] = summarize([r[key] for r in runs[mode, budget]])
                    spps = [r["spp"] for r in runs[mode, budget] if r["spp"] is not None]
                    point["spp"] = summarize(spps) if spps else None
                    points.append(point)
                methods[mode] = points
            # Ratios at the largest budget (efficiency: higher is better).
            last = {m: p[-1]["efficiency"]["mean"] for m, p in methods.items()}
            ratios = {}
            peers = [p for p in PEERS if p in last]
            for best in ("adrrs", "ears", "adrrs+guiding", "ears+guiding", "adrrs+guiding+adjoint", "adrrs+sobol",
                         "adrrs+guiding+sobol"):
                for other in ("cycles", "mitsuba", "classic", "none", "adrrs", "classic+guiding", "adrrs+guiding"):
                    if best in last and other in last and other != best:
                        ratios[f"{best}_over_{other}"] = last[best] / last[other]
                if best in last and peers:
                    ratios[f"{best}_over_best_peer"] = last[best] / max(last[p] for p in peers)
            results["scenes"][scene_name] = {"reference_rel_mse_estimate": ref_error, "methods": methods,
                                             "skipped": skipped, "efficiency_ratios_at_largest_budget": ratios}
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    with open(args.out / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(results, args.out)
    print(json.dumps({s: r["efficiency_ratios_at_largest_budget"] for s, r in results["scenes"].items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
