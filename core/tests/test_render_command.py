"""The README's render command end to end (small): `build.py render` renders through the add-on in the
bpy module and in a Blender binary, writes the EXR (settings and statistics in its header) and a PNG, and
prints one JSON line with the statistics."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from adrrs_core.image_io import read_exr, read_exr_header

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "blender_tests"))
from blender_helpers import blender_binary  # noqa: E402


def run_render(tmp_path, *extra):
    out = tmp_path / "two_rooms.exr"
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "render", "--samples", "4", "--width", "48",
                           "--height", "40", "--out", str(out), *extra], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def check_outputs(result, blender_version_prefix):
    exr = Path(result["output"])
    assert exr.exists() and Path(result["preview"]).exists()
    assert not exr.with_suffix(".npz").exists()
    image = read_exr(exr)
    assert image.shape == (40, 48, 4) and np.isfinite(image).all() and image[..., :3].mean() > 0.01
    assert result["samples_per_pixel"] == 4 and result["seconds"] > 0
    assert result["blender"].startswith(blender_version_prefix)
    stats = result["stats"]
    assert stats["nonfinite_samples"] == 0 and stats["rays"] > 0
    header = read_exr_header(exr)
    assert json.loads(header["adrrs_stats"])["rays"] == stats["rays"]
    assert json.loads(header["adrrs_settings"])["samples"] == 4
    return image


def test_render_in_the_bpy_module(tmp_path):
    result = run_render(tmp_path, "--rr", "adrrs", "--window-width", "3", "--cache-resolution", "8")
    check_outputs(result, "5.")
    settings = json.loads(read_exr_header(result["output"])["adrrs_settings"])
    assert settings["roulette"] == "adrrs" and settings["window_width"] == 3.0 and settings["cache_resolution"] == 8
    assert result["stats"]["adrrs"]["training_samples"] >= 1
    # Denoised by default (a newcomer's first picture), the noisy image beside it in the EXR and as a PNG.
    import OpenEXR
    channels = OpenEXR.File(result["output"], separate_channels=True).parts[0].channels
    noisy = np.stack([channels[f"Noisy Image.{c}"].pixels for c in "RGBA"], axis=-1)
    denoised = read_exr(result["output"])
    assert result["denoised"] and Path(result["output"]).with_name("two_rooms_noisy.png").exists()
    assert np.abs(np.diff(denoised[..., :3], axis=1)).mean() < 0.5 * np.abs(np.diff(noisy[..., :3], axis=1)).mean()


def test_render_with_ears_and_path_guiding(tmp_path):
    result = run_render(tmp_path, "--rr", "ears", "--guiding", "on", "--denoise", "off", "--pattern", "sobol",
                        "--passes", "adrrs_split_factor,adrrs_tree_size")
    check_outputs(result, "5.")
    # The ADRRS views asked for: EARS split somewhere, and no tree is smaller than its camera path.
    import OpenEXR
    channels = OpenEXR.File(result["output"], separate_channels=True).parts[0].channels
    assert channels["ADRRS Split Factor.X"].pixels.max() > 1.0
    assert channels["ADRRS Tree Size.X"].pixels.min() >= 1.0
    assert not result["denoised"] and not Path(result["output"]).with_name("two_rooms_noisy.png").exists()
    settings = json.loads(read_exr_header(result["output"])["adrrs_settings"])
    assert settings["guiding"] is True and settings["roulette"] == "ears" and settings["sample_pattern"] == "sobol"
    assert result["stats"]["guided_samples"] > 0 and result["stats"]["guiding"]["leaves"] >= 1
    assert result["stats"]["adrrs"]["decisions"] > 0 and result["stats"]["adrrs"]["ears_image_factor"] > 0
    # The add-on's Min Survival left at 0 (automatic): EARS's own floor, not ADRRS's 0.05.
    assert settings["min_survival"] == 0.0
    assert result["stats"]["adrrs"]["min_survival_probability"] >= 0.25 - 1e-6


def test_render_in_a_blender_binary_gives_the_same_image(tmp_path):
    exe = blender_binary()
    passes = ("--passes", "depth,normal,denoising_albedo")
    binary_result = run_render(tmp_path / "binary", "--blender", exe, "--seed", "3", *passes)
    module_result = run_render(tmp_path / "module", "--seed", "3", *passes)
    binary, module = check_outputs(binary_result, ""), check_outputs(module_result, "5.")
    # Same export, same core, same seed: bit-identical whichever Blender exported the scene.
    assert np.array_equal(binary, module)
    # The passes asked for, beside Combined, as Blender names their channels; the same in both.
    import OpenEXR
    channels = [OpenEXR.File(r["output"], separate_channels=True).parts[0].channels
                for r in (binary_result, module_result)]
    assert sorted(channels[0]) == ["A", "B", "Denoising Albedo.B", "Denoising Albedo.G", "Denoising Albedo.R",
                                   "Depth.Z", "G", "Noisy Image.A", "Noisy Image.B", "Noisy Image.G", "Noisy Image.R",
                                   "Normal.X", "Normal.Y", "Normal.Z", "R"]
    for name in channels[0]:
        assert np.array_equal(channels[0][name].pixels, channels[1][name].pixels), name
    depth = channels[1]["Depth.Z"].pixels
    assert np.isfinite(depth).all() and 0.1 < np.median(depth) < 100


def test_render_reports_a_bad_scene_name(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "render", "no_such_scene"], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode != 0
    assert "neither a .blend file nor a scene script" in proc.stdout + proc.stderr


def test_render_reports_a_corrupt_blend_file_in_one_line(tmp_path):
    corrupt = tmp_path / "shot.blend"
    corrupt.write_bytes(b"BLENDER-v304" + bytes(range(256)) * 8)  # a header, then garbage
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "render", str(corrupt)], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert f"render: cannot open {corrupt}" in out and "Traceback" not in out, out[-2000:]
