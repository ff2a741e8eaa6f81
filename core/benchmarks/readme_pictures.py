"""The README's rendered pictures (`python3 build.py pictures`), made by the core from the bench scenes:

- docs/adrrs_views.png: the ADRRS views (data_passes.h) of the two rooms, each with its scale;
- docs/equal_time.png: classic roulette beside ADRRS on the two rooms for the same wall time (training
  included), each with its samples per pixel and relMSE against the benchmark's cached reference
  (bench_common.reference, 2 x 60 s unless --reference-time says otherwise).

Prints the numbers it writes into the pictures.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from PIL import Image, ImageDraw

import adrrs_core as core
from adrrs_core.metrics import rel_mse
from bench_common import ROOT, SCENES, reference, render_core
from scenes.spec import to_core

SCENE = "two_rooms"
# (core pass, label, how its values map to [0, 1] for the colour map)
VIEWS = (
    ("adrrs_adjoint", "Adjoint L_r at the first hit", "log"),
    ("adrrs_pixel_estimate", "Pixel estimate I", "log"),
    ("adrrs_split_factor", "Mean split factor", "linear"),
    ("adrrs_survival", "Mean survival probability", "linear"),
    ("adrrs_tree_size", "Paths per camera sample", "linear"),
    ("adrrs_fallbacks", "Share of fallback decisions", "unit"),
)


def display(image):
    """Linear RGB -> sRGB 8-bit (clipped)."""
    rgb = np.clip(np.asarray(image, np.float64)[..., :3], 0.0, 1.0)
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * rgb ** (1 / 2.4) - 0.055)
    return (srgb * 255 + 0.5).astype(np.uint8)


def coloured(values, scale):
    """A one-channel view through the viridis colour map; (8-bit RGB, its value range's label)."""
    v = np.asarray(values, np.float64)
    if scale == "log":
        v = np.log10(np.maximum(v, 1e-6))
        lo, hi = np.percentile(v, 1), np.percentile(v, 99)
        label = f"{10 ** lo:.3g} .. {10 ** hi:.3g} (log)"
    elif scale == "unit":
        lo, hi = 0.0, 1.0
        label = "0 .. 1"
    else:
        lo, hi = float(v.min()), float(np.percentile(v, 99.5))
        label = f"{lo:.3g} .. {hi:.3g}"
    t = np.clip((v - lo) / max(hi - lo, 1e-12), 0.0, 1.0)
    return (colormaps["viridis"](t)[..., :3] * 255 + 0.5).astype(np.uint8), label


def labelled(pixels, lines, zoom):
    """The picture enlarged `zoom` times with text lines above it."""
    image = Image.fromarray(pixels).resize((pixels.shape[1] * zoom, pixels.shape[0] * zoom), Image.NEAREST)
    out = Image.new("RGB", (image.width, image.height + 14 * len(lines) + 6), "white")
    out.paste(image, (0, out.height - image.height))
    draw = ImageDraw.Draw(out)
    for i, line in enumerate(lines):
        draw.text((4, 3 + 14 * i), line, fill="black")
    return out


def grid(pictures, columns):
    w, h = max(p.width for p in pictures), max(p.height for p in pictures)
    rows = (len(pictures) + columns - 1) // columns
    out = Image.new("RGB", (w * columns, h * rows), "white")
    for i, p in enumerate(pictures):
        out.paste(p, ((i % columns) * w, (i // columns) * h))
    return out


def views_picture(target: Path, samples: int):
    module, w, h = SCENES[SCENE]
    scene, camera = to_core(module.build(w, h))
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.roulette = samples, 1, "adrrs"
    settings.data_passes = [name for name, _, _ in VIEWS]
    session = core.RenderSession(scene, camera, settings)
    session.start()
    session.wait()
    pictures = [labelled(display(session.image()), [f"Image, ADRRS, {samples} spp", ""], 2)]
    for name, title, scale in VIEWS:
        values = session.data_pass(name)
        pixels, label = coloured(values.mean(axis=2), scale)
        pictures.append(labelled(pixels, [title, label], 2))
        print(f"{name}: {label}, mean {values.mean():.4g}")
    grid(pictures, 4).save(target, optimize=True)
    print(f"wrote {target}")


def equal_time_picture(target: Path, seconds: float, reference_time: float):
    ref, own = reference(SCENE, reference_time, ROOT / "bench")
    pictures = []
    for mode in ("classic", "adrrs"):
        image, stats = render_core(SCENE, mode, seconds, 7)
        error = rel_mse(image, ref)
        print(f"{mode}: {seconds:g} s, {stats['samples_per_pixel']} spp, relMSE {error:.4f} "
              f"(reference's own {own:.4f})")
        pictures.append(labelled(display(image), [f"{mode} roulette, {seconds:g} s (training included)",
                                                  f"{stats['samples_per_pixel']} spp, relMSE {error:.3f}"], 2))
    grid(pictures, 2).save(target, optimize=True)
    print(f"wrote {target}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="where the pictures go (docs/)")
    parser.add_argument("--seconds", type=float, default=10.0, help="the equal-time budget of each render")
    parser.add_argument("--reference-time", type=float, default=60.0, help="seconds of each reference half")
    parser.add_argument("--view-samples", type=int, default=256, help="samples per pixel of the views' render")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    views_picture(args.out / "adrrs_views.png", args.view_samples)
    equal_time_picture(args.out / "equal_time.png", args.seconds, args.reference_time)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
