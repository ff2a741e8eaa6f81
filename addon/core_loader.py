"""Finding the render core (``adrrs_core``) from inside Blender.

Three ways it can be there, tried in order:
1. already importable: a developer's venv on ``sys.path``, or an extension install (Blender 4.2+ installs
   the wheels listed in ``blender_manifest.toml`` into its own site-packages);
2. the wheels bundled in this add-on's ``wheels/`` folder (legacy add-on install on Blender 3.4-4.1):
   unpacked once into ``_vendor/`` beside them and appended to ``sys.path`` *after* Blender's paths, so
   Blender keeps its own numpy;
3. neither: ``CoreUnavailable`` with a message an artist can act on.
"""
from __future__ import annotations

import glob
import importlib
import os
import shutil
import sys
import zipfile

ADDON_DIR = os.path.dirname(os.path.abspath(__file__))
WHEELS_DIR = os.path.join(ADDON_DIR, "wheels")
VENDOR_DIR = os.path.join(ADDON_DIR, "_vendor")

_core = None


class CoreUnavailable(RuntimeError):
    pass


def bundled_wheels():
    return sorted(glob.glob(os.path.join(WHEELS_DIR, "*.whl")))


def _unpack_wheels(wheels) -> None:
    """Unpack wheels into VENDOR_DIR unless the same wheels are already unpacked there."""
    stamp_path = os.path.join(VENDOR_DIR, ".wheels")
    wanted = "\n".join(f"{os.path.basename(w)} {os.path.getsize(w)}" for w in wheels)
    if os.path.exists(stamp_path):
        with open(stamp_path) as f:
            if f.read() == wanted:
                return
    staging = VENDOR_DIR + ".partial"
    shutil.rmtree(staging, ignore_errors=True)
    for wheel in wheels:
        with zipfile.ZipFile(wheel) as z:
            for info in z.infolist():
                path = z.extract(info, staging)
                mode = (info.external_attr >> 16) & 0o777
                if mode:
                    os.chmod(path, mode)
    with open(os.path.join(staging, ".wheels"), "w") as f:
        f.write(wanted)
    shutil.rmtree(VENDOR_DIR, ignore_errors=True)
    os.replace(staging, VENDOR_DIR)


def core():
    """The imported ``adrrs_core`` module; raises CoreUnavailable saying what is missing."""
    global _core
    if _core is not None:
        return _core
    if sys.version_info[:2] != (3, 11):
        raise CoreUnavailable(f"ADRRS needs a Blender with Python 3.11 (Blender 3.4 to 5.0); this Blender runs "
                              f"Python {sys.version.split()[0]}")
    try:
        import numpy  # noqa: F401
    except ImportError as error:
        raise CoreUnavailable("ADRRS needs numpy, which this Blender's Python lacks "
                              f"({error}); on Debian: apt-get install python3-numpy") from error
    try:
        _core = importlib.import_module("adrrs_core")
        return _core
    except ImportError as first_error:
        wheels = bundled_wheels()
        if not wheels:
            raise CoreUnavailable(
                f"the ADRRS render core is not installed ({first_error}); install the packaged add-on zip "
                "(dist/adrrs-<version>.zip from `python3 build.py package`)") from first_error
    try:
        _unpack_wheels(wheels)
    except OSError as error:
        raise CoreUnavailable(f"cannot unpack the bundled ADRRS wheels into {VENDOR_DIR}: {error}") from error
    if VENDOR_DIR not in sys.path:
        sys.path.append(VENDOR_DIR)
    importlib.invalidate_caches()
    try:
        _core = importlib.import_module("adrrs_core")
    except ImportError as error:
        raise CoreUnavailable(f"the bundled ADRRS render core does not load: {error}") from error
    return _core
