"""Data passes against Cycles' same passes, in both Blenders: the Cornell box, plain and with image textures
on its floor and back wall (scripts/_textured.py), with Z, Mist, Normal, Position, Denoising Data and Diffuse
Color on, rendered by Cycles and by the ADRRS add-on into multilayer EXR files Blender writes.

Depth and Position are the pixel centre's hit in both, so they agree to float rounding per pixel.
Cycles' first sample is the centre in every seed (its 1-sample renders are identical across seeds), so
its N-sample mean of any pass leans towards the centre's value by 1/N: at 16
samples its Diffuse Color image mean was 0.5903 (6 seeds) against 0.5890 at 1024 samples, and ours 0.5890
at both. The averaged passes are therefore compared with Cycles' N - 1 random samples, (N x its N-sample
image - its 1-sample image) / (N - 1), which estimate the pixel's integral as ours do (without it a
Sobol render of ours, whose noise is lower, fails the mean test by 6 standard errors).
Normal and the denoising passes are means over 16 samples, equal inside
surfaces and noisy at edges (a pixel's samples split between faces at random): at least 3/4 of the
pixels must agree to 1e-4, and over the image the mean difference per channel must be within 5 standard
errors of zero (the pixels' differences as the noise). The light's Denoising Albedo is its emission in
both."""
import sys
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import BLENDERS

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "addon"))
import exr_file  # noqa: E402

CHANNEL_ORDER = "XYZRGBA"


def read_passes(path) -> dict:
    """{pass name: (H, W, channels)} of a multilayer EXR (one part or one per pass)."""
    found = {}
    for part in exr_file.read(path):
        for channel, values in part.channels.items():
            _layer, _, rest = channel.partition(".")
            name, _, letter = rest.rpartition(".")
            found.setdefault(name, {})[letter] = values
    def order(channels):  # XYZ, then RGBA (Cryptomatte's are lower case); a lone Z (Depth) as it is
        return sorted(channels, key=lambda k: (k == "Z" and len(channels) == 1, CHANNEL_ORDER.index(k.upper())))
    return {name: np.stack([c[k] for k in order(c)], axis=-1) for name, c in found.items()}


@pytest.mark.parametrize("variant", ["plain", "textured"])
@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_data_passes_match_cycles(blender, variant, tmp_path):
    run = BLENDERS[blender]
    cycles = read_passes(run("passes_vs_cycles.py", "cycles", tmp_path / "cycles.exr", 16, variant, tmp_path)["output"])
    centre = read_passes(run("passes_vs_cycles.py", "cycles", tmp_path / "centre.exr", 1, variant, tmp_path)["output"])
    averaged = {name: (16 * cycles[name].astype(np.float64) - centre[name]) / 15
                for name in ("Normal", "Denoising Normal", "Denoising Albedo", "Mist", "DiffCol", "Diffuse Color")
                if name in cycles}
    report = run("passes_vs_cycles.py", "adrrs", tmp_path / "adrrs.exr", 16, variant, tmp_path)
    ours = read_passes(report["output"])
    colour = "DiffCol" if blender == "blender34" else "Diffuse Color"
    wanted = {"Combined", "Depth", "Mist", "Normal", "Position", "Denoising Albedo", "Denoising Normal", colour}
    assert set(ours) == wanted and wanted <= set(cycles)
    if blender == "blender34":
        assert wanted - {"Combined"} <= set(report["sockets"])

    depth = np.abs(ours["Depth"] - cycles["Depth"])
    assert np.median(depth) < 1e-3 and np.percentile(depth, 99) < 1e-2, (np.median(depth), depth.max())
    position = np.abs(ours["Position"] - cycles["Position"])
    assert np.median(position) < 1e-3 and np.percentile(position, 99) < 1e-2
    for name in ("Normal", "Denoising Normal", "Denoising Albedo", colour):
        diff = (ours[name] - averaged[name]).reshape(-1, 3)
        # Textured: a pixel's 16 samples average a texture that changes within the pixel (the floor's
        # texels span 1.5 pixels), so half the pixels must agree to 1e-4, the rest within noise (below).
        share = 0.75 if variant == "plain" or name.endswith("Normal") else 0.5
        assert np.mean(np.abs(diff).max(axis=1) < 1e-4) >= share, name
        standard_error = diff.std(axis=0) / np.sqrt(len(diff))
        assert np.all(np.abs(diff.mean(axis=0)) <= 5 * standard_error + 1e-6), (name, diff.mean(axis=0), standard_error)
    # Mist: a mean over 16 samples of a factor that changes across each pixel (0.4 per unit of distance;
    # a floor pixel near the camera spans up to 0.2 units, a factor spread of 0.08: a 16-sample mean's
    # standard error 0.08 / sqrt(12 x 16) ~ 6e-3, 8e-3 for the difference of two), so pixels differ by
    # sampling noise: 90% within 0.03 (about 4 of those errors), the median within 4e-3, and over the
    # image the mean difference within 5 standard errors of zero (the pixels' differences as the noise).
    mist = (ours["Mist"] - averaged["Mist"]).ravel()
    assert np.median(np.abs(mist)) < 4e-3 and np.percentile(np.abs(mist), 90) < 0.03, \
        np.percentile(np.abs(mist), [50, 75, 90])
    assert abs(mist.mean()) <= 5 * mist.std() / np.sqrt(mist.size) + 1e-6, (mist.mean(), mist.std())
    assert 0.05 < cycles["Mist"].mean() < 0.95  # the test sees a gradient, not a flat 0 or 1
    # The light's inside (every sample on it): its emission in both.
    brightness = cycles["Denoising Albedo"].max(axis=2)
    light = brightness >= 0.999 * brightness.max()
    assert light.sum() >= 4 and brightness.max() > 1.0
    np.testing.assert_allclose(ours["Denoising Albedo"][light], cycles["Denoising Albedo"][light], rtol=1e-4)
