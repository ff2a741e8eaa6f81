"""Denoising (addon/denoise.py, Intel Open Image Denoise in a child process): what it does to error and to
the mean, and how it fails.

Quality: the two rooms at 16 samples (ADRRS), denoised with its albedo and normal passes, against a
512-sample render of the same view. The reference's own noise is in the measured error (about 1/32 of
the 16-sample image's), so the ratio measured is a lower bound of the denoiser's; the aim (issue 19) is
5x lower relMSE (measured: 55x on three seeds, `python blender_tests/test_denoise.py`-style runs). OIDN
reconstructs, it does not add light: the denoised mean stays within 1% of the noisy image's (measured
within 0.12%). The reference is not the yardstick for the mean: a 16-sample image's mean itself differs
from it by up to 3% between seeds (the two rooms' rare bright paths), which denoising does not change.
At 64 x 48 pixels OIDN removed more of those bright paths (2.4% darker): the test image is 96 x 64."""
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import adrrs_core as core
from scenes import two_rooms
from scenes.spec import to_core

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "addon"))
import denoise  # noqa: E402


def render(samples, seed, width=96, height=64):
    scene, camera = to_core(two_rooms.build(), width, height)
    settings = core.RenderSettings()
    settings.samples, settings.seed, settings.roulette = samples, seed, "adrrs"
    settings.data_passes = ["denoising_albedo", "denoising_normal"]
    session = core.RenderSession(scene, camera, settings)
    session.start()
    session.wait()
    return session


def relative_mse(image, reference):
    return float(np.mean((image - reference) ** 2 / (reference ** 2 + 0.01)))


def test_denoising_lowers_the_error_and_keeps_the_mean():
    reference = render(512, 1).image()[..., :3]
    session = render(16, 2)
    noisy = session.image()[..., :3]
    denoised = denoise.denoise(noisy, session.data_pass("denoising_albedo"), session.data_pass("denoising_normal"))
    assert denoised.shape == noisy.shape and np.isfinite(denoised).all()
    noisy_error, denoised_error = relative_mse(noisy, reference), relative_mse(denoised, reference)
    print(f"relMSE noisy {noisy_error:.4f} denoised {denoised_error:.4f} ({noisy_error / denoised_error:.1f}x)")
    assert noisy_error >= 5 * denoised_error
    assert abs(denoised.mean() / noisy.mean() - 1) < 0.01


def test_a_missing_or_broken_library_is_a_clear_error(tmp_path, monkeypatch):
    image = np.ones((4, 5, 3), np.float32)
    monkeypatch.setenv("ADRRS_OIDN_LIBRARY", str(tmp_path / "missing.so"))
    with pytest.raises(denoise.DenoiseUnavailable, match="not installed with this add-on; the image stays noisy"):
        denoise.denoise(image, image, image)
    broken = tmp_path / "libOpenImageDenoise.so.2"
    broken.write_bytes(b"not a library")
    monkeypatch.setenv("ADRRS_OIDN_LIBRARY", str(broken))
    with pytest.raises(denoise.DenoiseUnavailable, match="the denoiser failed \\(cannot load Open Image Denoise"):
        denoise.denoise(image, image, image)


def test_the_worker_runs_in_a_plain_python_without_numpy(tmp_path):
    """The child process needs only the standard library (Blender's Python may lack what the venv has)."""
    import subprocess
    library = denoise.find_library()
    assert library, "pyoidn (requirements.txt) provides the library in the development environment"
    color = np.random.default_rng(0).uniform(0.2, 0.8, (8, 9, 3)).astype(np.float32)
    for name, image in (("color", color), ("albedo", np.full_like(color, 0.5)), ("normal", np.zeros_like(color))):
        image.tofile(tmp_path / f"{name}.f32")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-I", "-S", denoise.WORKER, library, "9", "8", str(tmp_path)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = np.fromfile(tmp_path / "output.f32", np.float32).reshape(8, 9, 3)
    assert np.isfinite(out).all() and out.std() < color.std()


def test_the_compositors_denoise_node_takes_our_passes(tmp_path):
    """Blender 5.0's compositor: Render Layers (our Denoising Normal and Albedo sockets) -> Denoise. Debian's
    Blender 3.4 is built without Open Image Denoise ('Build without OpenImageDenoiser'), so its Denoise node
    cannot run there. At 8 samples the node's image must be much smoother than the render it took (mean
    absolute difference of neighbouring pixels below 60%) and keep its mean within 5% (OIDN at 8 samples
    trims some bright noise)."""
    from blender_helpers import run_bpy_module
    import exr_file
    r = run_bpy_module("denoise_node.py", tmp_path, 8)
    assert {"Denoising Normal", "Denoising Albedo"} <= set(r["sockets"])
    noisy, denoised = (np.stack([exr_file.read(r[k])[0].channels[c] for c in "RGB"], axis=-1)
                       for k in ("noisy", "denoised"))
    roughness = [np.abs(np.diff(image, axis=1)).mean() for image in (noisy, denoised)]
    assert roughness[1] < 0.6 * roughness[0], roughness
    assert abs(denoised.mean() / noisy.mean() - 1) < 0.05
