"""The packaged add-on: dist/adrrs-<version>.zip installs offline into a fresh user profile and renders.

- Blender 3.4 (`blender -b`, legacy add-on): `build.py install --blender` into an empty profile, then the
  render-farm commands `blender -b file.blend -E ADRRS -o //out_#### -F OPEN_EXR -f 1` and `-a`, with no
  repository path anywhere: the core comes from the wheels in the zip.
- Blender 5.0 (bpy module, extension): installed with the same script, Blender installs the wheels."""
import ast
import json
import os
import subprocess
import sys
import tomllib
import zipfile

import numpy as np
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import ROOT, blender_binary, blender_env, run_blender_binary


def build_py(*args, env=None, timeout=900):
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), *args], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.fixture(scope="module")
def archive():
    build_py("package")
    version = ".".join(map(str, ast.literal_eval(
        next(n.value for n in ast.parse((ROOT / "addon" / "__init__.py").read_text()).body
             if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "bl_info"))["version"]))
    path = ROOT / "dist" / f"adrrs-{version}.zip"
    assert path.exists()
    return path, version


def test_zip_holds_the_addon_manifest_and_wheels(archive):
    path, version = archive
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        manifest = tomllib.loads(z.read("adrrs/blender_manifest.toml").decode())
    assert {"adrrs/__init__.py", "adrrs/engine.py", "adrrs/export.py", "adrrs/LICENSE"} <= names
    assert all(n.startswith("adrrs/") for n in names)  # one top folder: legacy install and extension alike
    assert manifest["id"] == "adrrs" and manifest["version"] == version
    assert manifest["blender_version_min"] == "4.2.0" and manifest["type"] == "add-on"
    wheels = manifest["wheels"]
    assert {w.split("/")[-1].split("-")[0].lower() for w in wheels} == {"adrrs_core", "embreex", "openexr"}
    assert all(f"adrrs/{w[2:]}" in names and "cp311" in w for w in wheels)
    assert not any("__pycache__" in n or "/_vendor/" in n for n in names)
    # The denoiser's CPU libraries, where their $ORIGIN/../lib run path finds each other.
    assert {"adrrs/oidn/lib/libOpenImageDenoise.so.2", "adrrs/oidn/lib/libOpenImageDenoise_device_cpu.so.2.5.1",
            "adrrs/oidn/lib/libtbb.so.12", "adrrs/oidn_worker.py"} <= names


def profile_env(tmp_path):
    env = blender_env(os.environ)
    env.pop("ADRRS_SITE_PACKAGES", None)
    env["BLENDER_USER_CONFIG"] = str(tmp_path / "config")
    env["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    return env


def test_legacy_install_and_render_farm_commands_in_blender_34(archive, tmp_path):
    exe = blender_binary()
    env = profile_env(tmp_path / "profile")
    out = build_py("install", "--blender", exe, env=env)
    installed = json.loads(next(line for line in out.splitlines() if line.startswith("ADRRS_INSTALLED "))[16:])
    assert installed["module"] == "adrrs" and installed["blender"].startswith("3.4")
    assert installed["core"].startswith(str(tmp_path / "profile" / "scripts" / "addons" / "adrrs" / "_vendor"))

    blend = tmp_path / "shot" / "cornell.blend"
    blend.parent.mkdir()
    run_blender_binary("save_scene.py", "cornell_box", blend, 48, 48, 2)

    def farm(*args, out="//out_####"):
        proc = subprocess.run([exe, "-b", str(blend), "-E", "ADRRS", "-o", out, "-F", "OPEN_EXR", *args],
                              capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        assert "engine not found" not in proc.stdout + proc.stderr  # Blender would fall back to EEVEE
        assert "ADRRS | Done | Sample 128/128" in proc.stdout
        return proc

    farm("-f", "1")
    image = read_exr(blend.parent / "out_0001.exr")
    assert image.shape == (48, 48, 4) and np.isfinite(image).all() and image[..., :3].mean() > 0.05
    # Denoise on: the installed zip's Open Image Denoise runs (in its own process), no warning.
    proc = farm("--python-expr", "import bpy; bpy.context.scene.adrrs.use_denoising = True", "-f", "1",
                out="//denoised_####")
    assert "ADRRS warning" not in proc.stdout, proc.stdout[-2000:]
    denoised = read_exr(blend.parent / "denoised_0001.exr")
    assert np.abs(denoised - image).max() > 0.01 and abs(denoised[..., :3].mean() / image[..., :3].mean() - 1) < 0.03
    (blend.parent / "out_0001.exr").unlink()
    farm("-a")
    frames = [read_exr(blend.parent / f"out_{i:04d}.exr") for i in (1, 2)]
    assert all(f.shape == (48, 48, 4) and f[..., :3].mean() > 0.05 for f in frames)


def test_extension_install_in_blender_5(archive, tmp_path):
    path, _ = archive
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "resources"), PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "install_in_blender.py"), str(path)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    installed = json.loads(next(line for line in proc.stdout.splitlines() if line.startswith("ADRRS_INSTALLED "))[16:])
    assert installed["module"] == "bl_ext.user_default.adrrs" and installed["blender"].startswith("5.")
    site = list((tmp_path / "resources" / "extensions" / ".local").glob("lib/python3.11/site-packages"))
    assert site and (site[0] / "adrrs_core").is_dir() and (site[0] / "embreex.libs").is_dir()

    proc = subprocess.run([sys.executable, str(ROOT / "blender_tests" / "scripts" / "render_installed.py")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    r = json.loads(next(line for line in proc.stdout.splitlines() if line.startswith("ADRRS_RESULT "))[13:])
    assert r["module"] == "bl_ext.user_default.adrrs" and r["engine"] == "ADRRS"
    assert r["spp"] == 16 and r["mean"] > 0.05
