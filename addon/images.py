"""Blender images as the core's texels: (H, W, 3) rows bottom to top, 8-bit images as sRGB-encoded or
linear bytes (filtered as encoded values, decoded by the core, as Cycles does) and float images as
scene-linear floats; read once per image and, with Persistent Data, kept between renders (reuse.py)."""
from __future__ import annotations

import numpy as np

MISSING_TEXTURE_COLOR = (1.0, 0.0, 1.0)  # what Cycles shows for an image it cannot load
LINEAR_COLOR_SPACES = ("Non-Color", "Raw", "Generic Data")


def remembered_texels(image, notes, memory, changes):
    """image_texels, or the texels read by an earlier render when the image has not changed since."""
    if memory is None:
        return image_texels(image, notes)
    name = image.name_full
    unchanged = changes is not None and not changes.everything and name not in changes.images
    if unchanged and name in memory.texels and not getattr(image, "is_dirty", False):
        return memory.texels[name]
    texels = image_texels(image, notes)
    if texels[0] is not None:
        memory.texels[name] = texels
    return texels


def image_texels(image, notes):
    """(H, W, 3) texels of a Blender image, rows bottom to top, and whether uint8 texels are sRGB; (None,
    None) with a note when the image has no pixels (missing file)."""
    if getattr(image, "source", "") == "TILED":
        notes.append(f"image '{image.name}' has UDIM tiles: only its first tile is read, for every tile")
    width, height = (int(v) for v in image.size)
    channels = int(image.channels)
    if width == 0 or height == 0 or channels == 0:
        notes.append(f"image '{image.name}' has no pixels (missing file?): rendered magenta, as Cycles does")
        return None, None
    # One float copy of the image is unavoidable (Blender hands pixels out as floats); everything after it
    # goes in bands of rows, so an 8K texture needs that copy plus a few megabytes, not four copies.
    buf = np.empty(width * height * channels, dtype=np.float32)
    image.pixels.foreach_get(buf)
    buf = buf.reshape(height, width, channels)
    to_bytes = not image.is_float  # Blender keeps float images in scene-linear already
    linear = True
    if to_bytes:
        space = image.colorspace_settings.name
        linear = space in LINEAR_COLOR_SPACES or space.startswith("Linear")
        if not linear and space != "sRGB":
            notes.append(f"image '{image.name}': colour space '{space}' is decoded as sRGB")
    texels = np.empty((height, width, 3), dtype=np.uint8 if to_bytes else np.float32)
    band = max(1, (1 << 20) // max(1, width))  # about a million texels at a time
    for y0 in range(0, height, band):
        rows = buf[y0:y0 + band]
        rgb = rows[..., :3] if channels >= 3 else np.repeat(rows[..., :1], 3, axis=2)
        if to_bytes:
            texels[y0:y0 + band] = np.clip(np.rint(rgb * 255.0), 0, 255)
        else:
            texels[y0:y0 + band] = rgb
    del buf
    return texels, to_bytes and not linear
