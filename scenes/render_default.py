"""Render the default scene (the Cornell box) through the core; used by `python3 build.py render`.

Writes <out>/cornell_box.exr (scene-linear) and <out>/cornell_box.png (sRGB preview) and ends with one
JSON line: output paths, seconds, samples per pixel and the core's statistics.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import adrrs_core as core
from adrrs_core.image_io import write_exr, write_png_preview

from . import cornell_box
from .spec import to_core


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=128)
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--height", type=int, default=512)
    parser.add_argument("--roulette", default="classic", choices=["none", "classic", "adrrs"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out"))
    args = parser.parse_args(argv)

    t0 = time.monotonic()
    scene, camera = to_core(cornell_box.build(), args.width, args.height)
    settings = core.RenderSettings()
    settings.samples = args.samples
    settings.roulette = args.roulette
    settings.seed = args.seed
    settings.threads = args.threads
    print(f"Rendering the Cornell box at {args.width}x{args.height}, {args.samples} spp ({core.EMBREE_DESCRIPTION})",
          file=sys.stderr)
    session = core.RenderSession(scene, camera, settings)
    image, stats = core.render(scene, camera, settings, progress=True, session=session)

    args.out.mkdir(parents=True, exist_ok=True)
    exr, png = args.out / "cornell_box.exr", args.out / "cornell_box.png"
    write_exr(exr, image)
    write_png_preview(png, image)
    print(f"Wrote {exr.resolve()} and {png.resolve()}", file=sys.stderr)
    extra = {}
    if args.roulette == "adrrs":  # what the radiance cache learned, at each pixel's primary hit
        cache_png = args.out / "cornell_box_cache.png"
        write_png_preview(cache_png, session.cache_image())
        extra["cache_view"] = str(cache_png.resolve())
        print(f"Wrote the radiance cache view {cache_png.resolve()}", file=sys.stderr)
    print(json.dumps({"output": str(exr.resolve()), "preview": str(png.resolve()), **extra,
                      "seconds": round(time.monotonic() - t0, 3), "samples_per_pixel": stats["samples_per_pixel"],
                      "stats": stats}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
