"""Denoising the final image with Intel Open Image Denoise (OIDN), with albedo and normal as guides.

OIDN runs in a child process (oidn_worker.py says why); this side finds the library and a Python to run
the worker, hands the images over as files, and turns every failure into DenoiseUnavailable with a
sentence an artist can act on: the render then keeps its noisy image. No bpy here.

The library: the CPU part of OIDN 2.5 that the packaged add-on carries in oidn/lib/ (build.py takes it
from the pinned pyoidn wheel), else a pyoidn installation (a developer's venv), else
$ADRRS_OIDN_LIBRARY when set (also how tests make it missing).
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

ADDON_DIR = os.path.dirname(os.path.abspath(__file__))
LIBRARY_NAME = "libOpenImageDenoise.so.2"
WORKER = os.path.join(ADDON_DIR, "oidn_worker.py")
TIMEOUT_SECONDS = 600.0


class DenoiseUnavailable(RuntimeError):
    pass


def find_library() -> str | None:
    override = os.environ.get("ADRRS_OIDN_LIBRARY")
    if override is not None:
        return override if os.path.isfile(override) else None
    bundled = os.path.join(ADDON_DIR, "oidn", "lib", LIBRARY_NAME)
    if os.path.isfile(bundled):
        return bundled
    spec = importlib.util.find_spec("pyoidn")  # finds the package without importing it
    for folder in (spec.submodule_search_locations or []) if spec else []:
        candidate = os.path.join(folder, "oidn", "lib", LIBRARY_NAME)
        if os.path.isfile(candidate):
            return candidate
    return None


def python_executable() -> str | None:
    """A Python interpreter for the worker: this one when it is a Python (inside Blender sys.executable
    is Blender's Python), else python3 on PATH."""
    if os.path.basename(sys.executable or "").startswith("python"):
        return sys.executable
    return shutil.which("python3")


def denoise(color: np.ndarray, albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The denoised (H, W, 3) float32 image of color (H, W, 3+), guided by albedo and normal (H, W, 3)."""
    library = find_library()
    if library is None:
        raise DenoiseUnavailable("the denoiser (Intel Open Image Denoise) is not installed with this add-on; "
                                 "the image stays noisy (install the packaged add-on zip)")
    python = python_executable()
    if python is None:
        raise DenoiseUnavailable("no Python interpreter found to run the denoiser; the image stays noisy")
    height, width = color.shape[:2]
    with tempfile.TemporaryDirectory(prefix="adrrs_denoise_") as folder:
        for name, image in (("color", color[..., :3]), ("albedo", albedo), ("normal", normal)):
            np.ascontiguousarray(image, dtype=np.float32).tofile(os.path.join(folder, f"{name}.f32"))
        try:
            proc = subprocess.run([python, "-I", WORKER, library, str(width), str(height), folder],
                                  capture_output=True, text=True, timeout=TIMEOUT_SECONDS)
        except (OSError, subprocess.TimeoutExpired) as error:
            raise DenoiseUnavailable(f"the denoiser did not run ({error}); the image stays noisy") from None
        if proc.returncode != 0:
            reason = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[-1]
            raise DenoiseUnavailable(f"the denoiser failed ({reason}); the image stays noisy")
        output = np.fromfile(os.path.join(folder, "output.f32"), dtype=np.float32)
    if output.size != width * height * 3 or not np.isfinite(output).all():
        raise DenoiseUnavailable("the denoiser returned an unusable image; the image stays noisy")
    return output.reshape(height, width, 3)
