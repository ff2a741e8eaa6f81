"""Blender images as the core's texels: (H, W, 3) rows bottom to top, 8-bit images as sRGB-encoded or
linear bytes (filtered as encoded values, decoded by the core, as Cycles does) and float images as
scene-linear floats, or an image's alpha alone as (H, W, 1) (linear); read once per image and, with
Persistent Data, kept between renders (reuse.py).
A UDIM (tiled) image is read tile by tile: Blender hands out only its first tile's pixels, so each
tile's file is loaded as a temporary image."""
from __future__ import annotations

import os

import numpy as np

MISSING_TEXTURE_COLOR = (1.0, 0.0, 1.0)  # what Cycles shows for an image it cannot load
LINEAR_COLOR_SPACES = ("Non-Color", "Raw", "Generic Data")


def is_tiled(image) -> bool:
    return getattr(image, "source", "") == "TILED"


def remembered_texels(image, notes, memory, changes, read=None):
    """read(image, notes) (image_texels unless given), or what it gave an earlier render when the image
    has not changed since."""
    read = read or image_texels
    if memory is None:
        return read(image, notes)
    name = image.name_full
    unchanged = changes is not None and not changes.everything and name not in changes.images
    key = (name, read.__name__)
    if unchanged and key in memory.texels and not getattr(image, "is_dirty", False):
        return memory.texels[key]
    texels = read(image, notes)
    if texels and texels[0] is not None:
        memory.texels[key] = texels
    return texels


def udim_tiles(image, notes):
    """[(UDIM number, texels, srgb), ...] of a tiled image, one per tile that has pixels; [] when none
    has. A tile whose file cannot be read (painted and not saved, or packed) uses the first tile's
    pixels, which is what Blender hands out, with a note."""
    return _udim(image, notes, image_texels)


def udim_alpha_tiles(image, notes):
    """udim_tiles for the image's alpha (image_alpha)."""
    return _udim(image, notes, image_alpha)


def _udim(image, notes, read):
    template = image.filepath_raw or image.filepath
    path_of = None
    if template and ("<UDIM>" in template or "<UVTILE>" in template):
        import bpy
        absolute = bpy.path.abspath(template, library=image.library)

        def path_of(number):
            tu, tv = (number - 1001) % 10, (number - 1001) // 10
            return absolute.replace("<UDIM>", str(number)).replace("<UVTILE>", f"u{tu + 1}_v{tv + 1}")
    first = None
    tiles = []
    for tile in image.tiles:
        number = int(tile.number)
        path = path_of(number) if path_of else None
        if path and os.path.isfile(path) and not image.packed_files:
            texels, srgb = _tile_file_texels(image, path, notes, read)
        else:
            if first is None:
                first = read(image, notes)
            texels, srgb = first
            if texels is not None and number != int(image.tiles[0].number):
                notes.append(f"image '{image.name}': UDIM tile {number} has no file to read: rendered with the "
                             f"first tile's pixels")
        if texels is None:
            notes.append(f"image '{image.name}': UDIM tile {number} has no pixels: rendered magenta, as Cycles does")
        else:
            tiles.append((number, texels, srgb))
    return tiles


def _tile_file_texels(image, path, notes, read):
    """One UDIM tile's texels (`read`'s), read through a temporary Blender image (Blender decodes the
    file format)."""
    import bpy
    tile = bpy.data.images.load(path, check_existing=False)
    try:
        tile.colorspace_settings.name = image.colorspace_settings.name
        tile.alpha_mode = image.alpha_mode
        return read(tile, notes, name=image.name)
    finally:
        bpy.data.images.remove(tile)


def _pixels_shape(image, notes, name=None):
    """(width, height, channels) of an image with pixels; None with a note when it has none (a missing
    file). name: the image the note names."""
    width, height = (int(v) for v in image.size)
    channels = int(image.channels)
    if width == 0 or height == 0 or channels == 0:
        notes.append(f"image '{name or image.name}' has no pixels (missing file?): rendered magenta, as Cycles does")
        return None
    return width, height, channels


def image_texels(image, notes, name=None):
    """(H, W, 3) texels of a Blender image, rows bottom to top, and whether uint8 texels are sRGB; (None,
    None) with a note when the image has no pixels (missing file). name: the image the notes name."""
    shape = _pixels_shape(image, notes, name)
    if shape is None:
        return None, None
    width, height, channels = shape
    name = name or image.name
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
            notes.append(f"image '{name}': colour space '{space}' is decoded as sRGB")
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


def image_alpha(image, notes, name=None):
    """(H, W, 1) alpha of a Blender image, rows bottom to top (uint8 for 8-bit images, float32 else; never
    sRGB), and False; 1 where the image has no alpha channel or its Alpha mode is None, as Cycles reads
    it. (None, None) with a note when the image has no pixels."""
    shape = _pixels_shape(image, notes, name)
    if shape is None:
        return None, None
    width, height, channels = shape
    to_bytes = not image.is_float
    if channels < 4 or getattr(image, "alpha_mode", "STRAIGHT") == "NONE":
        return np.full((height, width, 1), 255 if to_bytes else 1.0, np.uint8 if to_bytes else np.float32), False
    buf = np.empty(width * height * channels, dtype=np.float32)
    image.pixels.foreach_get(buf)
    alpha = buf.reshape(height, width, channels)[..., 3:4]
    if to_bytes:
        return np.clip(np.rint(alpha * 255.0), 0, 255).astype(np.uint8), False
    return np.ascontiguousarray(alpha), False
