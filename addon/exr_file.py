"""Reading and writing OpenEXR scanline files with numpy and zlib only. No bpy here.

Why our own: the merge of farm chunks (farm.py) must also run inside Blender, and the OpenEXR wheel the
add-on ships for the render core's tools takes Debian's Blender 3.4 down when imported there (its own
OpenEXR library clashes, measured: "free(): invalid size" even with RTLD_DEEPBIND). Blender writes
scanline files, uncompressed or with RLE, ZIPS or ZIP unless the artist picks another codec; the rest
(PIZ, PXR24, B44, DWA, tiled and deep files) is refused with a message that says what to pick instead.

The layout follows the OpenEXR file-format document: magic and version, then one header (several with
the multi-part flag, ended by an empty one), an offset table per part, and chunks of scanlines, each
channel's samples of a line stored together, channels in the header's (alphabetical) order.
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

import numpy as np

MAGIC = 20000630
MULTI_PART = 0x1000
TILED, LONG_NAMES, DEEP = 0x200, 0x400, 0x800

COMPRESSIONS = {0: "NO", 1: "RLE", 2: "ZIPS", 3: "ZIP", 4: "PIZ", 5: "PXR24", 6: "B44", 7: "B44A",
                8: "DWAA", 9: "DWAB", 10: "HTJ2K256", 11: "HTJ2K32"}
LINES_PER_CHUNK = {0: 1, 1: 1, 2: 1, 3: 16}  # the codecs read and written here
PIXEL_TYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}  # UINT, HALF, FLOAT


class ExrError(ValueError):
    pass


@dataclass
class ExrPart:
    """One image of a file: channels (name -> (height, width) array, float32/float16/uint32) and the
    header's other attributes as (type name, raw value bytes), kept to be written back unchanged."""
    channels: dict
    attributes: dict = field(default_factory=dict)  # name -> (type, bytes), without the ones below
    data_window: tuple = (0, 0, 0, 0)  # xmin, ymin, xmax, ymax (inclusive, as in the file)

    def strings(self) -> dict:
        """The header's string attributes, decoded."""
        return {name: value.decode("utf-8", "replace") for name, (kind, value) in self.attributes.items()
                if kind == "string"}

    def set_string(self, name: str, value: str) -> None:
        self.attributes[name] = ("string", value.encode("utf-8"))

    @property
    def name(self) -> str | None:
        entry = self.attributes.get("name")
        return entry[1].decode("utf-8", "replace") if entry else None


# Attributes derived from the channels and the layout: parsed on reading, written afresh.
_DERIVED = ("channels", "compression", "dataWindow", "chunkCount", "type", "lineOrder")


def _c_string(data: bytes, at: int) -> tuple[str, int]:
    end = data.index(b"\0", at)
    return data[at:end].decode("utf-8", "replace"), end + 1


def _read_header(data: bytes, at: int) -> tuple[dict, int]:
    attributes = {}
    while data[at] != 0:
        name, at = _c_string(data, at)
        kind, at = _c_string(data, at)
        (size,) = struct.unpack_from("<i", data, at)
        at += 4
        if size < 0 or at + size > len(data):
            raise ExrError(f"attribute {name!r} runs past the end of the file")
        attributes[name] = (kind, data[at:at + size])
        at += size
    return attributes, at + 1


def _channel_list(value: bytes) -> list:
    channels, at = [], 0
    while value[at] != 0:
        name, at = _c_string(value, at)
        pixel_type, _linear, x_sampling, y_sampling = struct.unpack_from("<iB3xii", value, at)
        at += 16
        if pixel_type not in PIXEL_TYPES:
            raise ExrError(f"channel {name!r} has unknown pixel type {pixel_type}")
        if (x_sampling, y_sampling) != (1, 1):
            raise ExrError(f"channel {name!r} is subsampled ({x_sampling}x{y_sampling}); not supported")
        channels.append((name, PIXEL_TYPES[pixel_type]))
    return channels


def _undo_predictor(raw: bytes) -> bytes:
    """Undo what RLE and ZIP apply before compressing: bytes split into even- and odd-indexed halves,
    then each byte stored as its difference to the previous one plus 128 (mod 256)."""
    encoded = np.frombuffer(raw, dtype=np.uint8).astype(np.int64)
    if encoded.size == 0:
        return raw
    encoded[1:] -= 128
    split = (np.cumsum(encoded) % 256).astype(np.uint8)
    half = (split.size + 1) // 2
    out = np.empty_like(split)
    out[0::2], out[1::2] = split[:half], split[half:]
    return out.tobytes()


def _apply_predictor(raw: bytes) -> bytes:
    """The inverse of _undo_predictor."""
    b = np.frombuffer(raw, dtype=np.uint8)
    split = np.concatenate([b[0::2], b[1::2]]).astype(np.int64)
    out = split.copy()
    out[1:] = (split[1:] - split[:-1] + 128) % 256
    return out.astype(np.uint8).tobytes()


def _rle_decode(data: bytes, expected: int) -> bytes:
    out, at = bytearray(), 0
    while at < len(data) and len(out) < expected:
        count = struct.unpack_from("b", data, at)[0]
        at += 1
        if count < 0:
            out += data[at:at - count]
            at -= count
        else:
            out += data[at:at + 1] * (count + 1)
            at += 1
    return bytes(out)


def _decode_chunk(compression: int, data: bytes, expected: int) -> bytes:
    if len(data) == expected or compression == 0:  # stored raw when compressing did not shrink it
        return data
    if compression == 1:
        raw = _rle_decode(data, expected)
    else:
        try:
            raw = zlib.decompress(data)
        except zlib.error as error:
            raise ExrError(f"a ZIP chunk does not decompress: {error}") from None
    if len(raw) != expected:
        raise ExrError(f"a chunk holds {len(raw)} bytes, expected {expected}")
    return _undo_predictor(raw)


def read(path) -> list:
    """The parts of an EXR file (one for single-part files), as ExrPart."""
    with open(path, "rb") as f:
        data = f.read()
    try:
        return _parse(data, path)
    except ExrError:
        raise
    except (ValueError, IndexError, struct.error) as error:  # offsets or sizes past the end of the data
        raise ExrError(f"{path}: truncated or damaged EXR file ({error})") from None


def _parse(data: bytes, path) -> list:
    if len(data) < 8 or struct.unpack_from("<i", data, 0)[0] != MAGIC:
        raise ExrError(f"{path}: not an OpenEXR file")
    (version,) = struct.unpack_from("<i", data, 4)
    if version & (TILED | DEEP):
        raise ExrError(f"{path}: tiled or deep EXR files are not supported (write scanline images)")
    at, headers = 8, []
    while True:
        header, at = _read_header(data, at)
        headers.append(header)
        if not version & MULTI_PART or data[at] == 0:
            break
    if version & MULTI_PART:
        at += 1
    layouts = []
    for header in headers:
        if "channels" not in header or "dataWindow" not in header or "compression" not in header:
            raise ExrError(f"{path}: a part lacks channels, dataWindow or compression")
        kind = header.get("type", ("string", b"scanlineimage"))[1].rstrip(b"\0")
        if kind != b"scanlineimage":
            raise ExrError(f"{path}: part type {kind.decode()!r} is not supported (write scanline images)")
        compression = header["compression"][1][0]
        if compression not in LINES_PER_CHUNK:
            raise ExrError(f"{path}: {COMPRESSIONS.get(compression, compression)} compression is not supported: "
                           "write EXR files with ZIP, ZIPS, RLE or no compression")
        window = struct.unpack("<4i", header["dataWindow"][1])
        lines = LINES_PER_CHUNK[compression]
        chunks = (window[3] - window[1] + lines) // lines
        layouts.append((header, _channel_list(header["channels"][1]), compression, window, lines, chunks))
    tables = []
    for *_, chunks in layouts:
        tables.append(struct.unpack_from(f"<{chunks}Q", data, at))
        at += 8 * chunks
    parts = []
    for index, ((header, channel_types, compression, window, lines, _), offsets) in enumerate(zip(layouts, tables)):
        width, height = window[2] - window[0] + 1, window[3] - window[1] + 1
        channels = {name: np.zeros((height, width), dtype) for name, dtype in channel_types}
        for offset in offsets:
            at = offset
            if version & MULTI_PART:
                (part,) = struct.unpack_from("<i", data, at)
                if part != index:
                    raise ExrError(f"{path}: a chunk of part {part} in the table of part {index}")
                at += 4
            y, size = struct.unpack_from("<ii", data, at)
            at += 8
            first = y - window[1]
            count = min(lines, height - first)
            if first < 0 or count <= 0:
                raise ExrError(f"{path}: a chunk at line {y} is outside the data window")
            row_bytes = sum(width * dtype.itemsize for _, dtype in channel_types)
            raw = _decode_chunk(compression, data[at:at + size], row_bytes * count)
            pos = 0
            for row in range(first, first + count):
                for name, dtype in channel_types:
                    n = width * dtype.itemsize
                    channels[name][row] = np.frombuffer(raw, dtype, width, pos)
                    pos += n
        kept = {k: v for k, v in header.items() if k not in _DERIVED}
        parts.append(ExrPart(channels, kept, window))
    return parts


def _attribute(name: str, kind: str, value: bytes) -> bytes:
    return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value


def write(path, parts: list) -> None:
    """Write parts (ExrPart; their own attributes and channels) as one ZIP-compressed scanline file,
    multi-part when there is more than one part (each then needs a distinct `name`)."""
    if not parts:
        raise ExrError("nothing to write")
    multi = len(parts) > 1
    if multi and len({p.name for p in parts}) != len(parts):
        raise ExrError("the parts of a multi-part file need distinct names")
    lines = LINES_PER_CHUNK[3]
    headers, chunk_data = [], []
    for index, part in enumerate(parts):
        names = sorted(part.channels)
        if not names:
            raise ExrError("a part without channels")
        shapes = {part.channels[n].shape for n in names}
        if len(shapes) != 1 or len(next(iter(shapes))) != 2:
            raise ExrError("a part's channels must be 2-D arrays of one shape")
        height, width = next(iter(shapes))
        x0, y0 = part.data_window[:2]
        # HALF and UINT channels stay what they are; anything else is written as FLOAT.
        kinds = {np.dtype("<f2"): 1, np.dtype("<u4"): 0}
        types = {n: kinds.get(np.asarray(part.channels[n]).dtype.newbyteorder("<"), 2) for n in names}
        chlist = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", types[n], 0, 1, 1) for n in names) + b"\0"
        chunks = (height + lines - 1) // lines
        header = _attribute("channels", "chlist", chlist)
        header += _attribute("compression", "compression", bytes([3]))
        header += _attribute("dataWindow", "box2i", struct.pack("<4i", x0, y0, x0 + width - 1, y0 + height - 1))
        header += _attribute("lineOrder", "lineOrder", bytes([0]))
        if "displayWindow" not in part.attributes:
            header += _attribute("displayWindow", "box2i", struct.pack("<4i", x0, y0, x0 + width - 1, y0 + height - 1))
        defaults = {"pixelAspectRatio": ("float", struct.pack("<f", 1.0)),
                    "screenWindowCenter": ("v2f", struct.pack("<2f", 0.0, 0.0)),
                    "screenWindowWidth": ("float", struct.pack("<f", 1.0))}
        for name, (kind, value) in {**defaults, **part.attributes}.items():
            if name in _DERIVED:
                continue
            header += _attribute(name, kind, value)
        header += _attribute("type", "string", b"scanlineimage")
        if multi:
            header += _attribute("chunkCount", "int", struct.pack("<i", chunks))
        headers.append(header + b"\0")
        arrays = [np.ascontiguousarray(part.channels[n], PIXEL_TYPES[types[n]]) for n in names]
        blocks = []
        for first in range(0, height, lines):
            rows = range(first, min(height, first + lines))
            raw = b"".join(a[row].tobytes() for row in rows for a in arrays)
            packed = zlib.compress(_apply_predictor(raw), 6)
            payload = packed if len(packed) < len(raw) else raw
            prefix = struct.pack("<i", index) if multi else b""
            blocks.append(prefix + struct.pack("<ii", y0 + first, len(payload)) + payload)
        chunk_data.append(blocks)
    version = 2 | (MULTI_PART if multi else 0) | (LONG_NAMES if any(
        len(k) > 31 for p in parts for k in [*p.channels, *p.attributes]) else 0)
    head = struct.pack("<ii", MAGIC, version) + b"".join(headers) + (b"\0" if multi else b"")
    position = len(head) + 8 * sum(len(blocks) for blocks in chunk_data)
    tables = []
    for blocks in chunk_data:
        offsets = []
        for block in blocks:
            offsets.append(position)
            position += len(block)
        tables.append(struct.pack(f"<{len(offsets)}Q", *offsets))
    with open(path, "wb") as f:
        f.write(head)
        f.write(b"".join(tables))
        for blocks in chunk_data:
            f.write(b"".join(blocks))
