"""Writing and reading renders: scene-linear float EXR (OpenEXR) and an sRGB PNG preview."""
from __future__ import annotations

import sys

import numpy as np


def _import_openexr():
    """The OpenEXR wheel, refused inside a Blender binary: there Blender's own OpenEXR library (Debian's
    Blender 3.4 links libOpenEXR-3_1) takes the wheel's symbols and writing crashes the process. The bpy
    module is fine (its libOpenEXR is compatible: tested)."""
    bpy = sys.modules.get("bpy")
    if bpy is not None and getattr(getattr(bpy, "app", None), "binary_path", ""):
        raise RuntimeError("the OpenEXR package cannot be used inside a Blender binary (its OpenEXR library "
                           "clashes with Blender's); write EXRs with Blender or outside it")
    import OpenEXR
    return OpenEXR


def write_exr(path: str, rgba: np.ndarray, attributes: dict | None = None, layers: dict | None = None) -> None:
    """Write float32 (H, W, 4) scene-linear RGBA, rows top to bottom, ZIP-compressed; `attributes` are
    extra string header attributes (e.g. the settings and statistics as JSON); `layers` more images,
    name -> (channel letters, (H, W, channels)), as channels "name.<letter>" (Blender's "Depth.Z")."""
    OpenEXR = _import_openexr()

    rgba = np.ascontiguousarray(rgba, dtype=np.float32)
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"write_exr: expected an (H, W, 4) image, got shape {rgba.shape}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for name, value in (attributes or {}).items():
        header[name] = str(value)
    channels = {"RGBA": rgba}
    for name, (letters, values) in (layers or {}).items():
        values = np.asarray(values, dtype=np.float32)
        if values.ndim != 3 or values.shape[2] != len(letters):
            raise ValueError(f"write_exr: layer {name} has shape {values.shape} for channels {letters}")
        for i, letter in enumerate(letters):
            channels[f"{name}.{letter}"] = np.ascontiguousarray(values[..., i])
    with OpenEXR.File(header, channels) as exr:
        exr.write(str(path))


def read_exr_header(path: str) -> dict:
    OpenEXR = _import_openexr()

    with OpenEXR.File(str(path)) as exr:
        return dict(exr.header())


def read_exr(path: str) -> np.ndarray:
    OpenEXR = _import_openexr()

    with OpenEXR.File(str(path)) as exr:
        channels = exr.channels()
        if "RGBA" in channels:
            return np.asarray(channels["RGBA"].pixels, dtype=np.float32)
        rgb = np.asarray(channels["RGB"].pixels, dtype=np.float32)
        return np.concatenate([rgb, np.ones(rgb.shape[:2] + (1,), np.float32)], axis=2)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) on values clamped to [0, 1]."""
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def write_png_preview(path: str, rgba: np.ndarray, exposure: float = 0.0) -> None:
    """8-bit sRGB preview (Blender's 'Standard' view transform), alpha kept."""
    from matplotlib import image as mpimg

    rgb = linear_to_srgb(np.asarray(rgba[..., :3], dtype=np.float64) * (2.0 ** exposure))
    out = np.concatenate([rgb, np.clip(rgba[..., 3:4], 0.0, 1.0)], axis=2)
    mpimg.imsave(str(path), (out * 255.0 + 0.5).astype(np.uint8))
