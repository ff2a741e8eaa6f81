"""addon/exr_file.py against the OpenEXR library: files either one writes, the other reads, bit for bit.

The add-on's own EXR codec serves the farm merge inside Blender (where the OpenEXR wheel cannot load);
here it must agree with the reference implementation on every layout Blender writes: single- and
multi-part, HALF/FLOAT/UINT channels, no compression, RLE, ZIPS and ZIP, odd sizes (a last ZIP chunk of
fewer than 16 lines), data that compresses and data that does not (stored raw)."""
import sys
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "addon"))  # its bpy-free modules, as `build.py merge` imports them
import exr_file  # noqa: E402

CODECS = {"NO": OpenEXR.NO_COMPRESSION, "RLE": OpenEXR.RLE_COMPRESSION, "ZIPS": OpenEXR.ZIPS_COMPRESSION,
          "ZIP": OpenEXR.ZIP_COMPRESSION}


def channels(height, width, seed=0):
    rng = np.random.default_rng(seed)
    noisy = rng.normal(size=(height, width)).astype(np.float32)       # does not compress: stored raw
    smooth = np.tile(np.linspace(0, 1, width, dtype=np.float32), (height, 1))
    flat = np.zeros((height, width), np.float32)                        # RLE runs
    return {"R": noisy, "G": smooth, "B": flat, "A": smooth.astype(np.float16),
            "id": rng.integers(0, 2**32, size=(height, width), dtype=np.uint32)}


@pytest.mark.parametrize("codec", sorted(CODECS))
@pytest.mark.parametrize("size", [(1, 1), (17, 5), (40, 33)])
def test_reads_what_openexr_writes(tmp_path, codec, size):
    data = channels(*size)
    path = tmp_path / "a.exr"
    header = {"compression": CODECS[codec], "type": OpenEXR.scanlineimage, "adrrs/note": "héllo"}
    OpenEXR.File(header, {n: v.copy() for n, v in data.items()}).write(str(path))
    (part,) = exr_file.read(path)
    assert sorted(part.channels) == sorted(data)
    for name, values in data.items():
        assert part.channels[name].dtype == values.dtype
        assert np.array_equal(part.channels[name], values), name
    assert part.strings()["adrrs/note"] == "héllo"


def test_reads_multi_part_files(tmp_path):
    path = tmp_path / "m.exr"
    a, b = channels(20, 9, 1), channels(20, 9, 2)
    OpenEXR.File([OpenEXR.Part({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                               {"L.Combined.R": a["R"]}, "L.Combined"),
                  OpenEXR.Part({"compression": OpenEXR.RLE_COMPRESSION, "type": OpenEXR.scanlineimage},
                               {"L.Depth.Z": b["G"]}, "L.Depth")]).write(str(path))
    parts = exr_file.read(path)
    assert [p.name for p in parts] == ["L.Combined", "L.Depth"]
    assert np.array_equal(parts[0].channels["L.Combined.R"], a["R"])
    assert np.array_equal(parts[1].channels["L.Depth.Z"], b["G"])


@pytest.mark.parametrize("multi", [False, True])
def test_openexr_reads_what_it_writes(tmp_path, multi):
    data = channels(37, 21, 3)
    parts = [exr_file.ExrPart(dict(data), {"name": ("string", b"one")})]
    parts[0].set_string("adrrs/samples", "64")
    if multi:
        parts.append(exr_file.ExrPart({"Z": data["G"] * 2}, {"name": ("string", b"two")}))
    path = tmp_path / "w.exr"
    exr_file.write(path, parts)
    read = OpenEXR.File(str(path), separate_channels=True)
    assert len(read.parts) == len(parts)
    for name, values in data.items():
        assert np.array_equal(read.parts[0].channels[name].pixels, values), name
    assert read.parts[0].header["adrrs/samples"] == "64"
    if multi:
        assert read.parts[1].name() == "two"
        assert np.array_equal(read.parts[1].channels["Z"].pixels, data["G"] * 2)
    again = exr_file.read(path)  # and itself
    assert np.array_equal(again[0].channels["R"], data["R"])


def test_refuses_what_it_cannot_read_with_a_reason(tmp_path):
    path = tmp_path / "piz.exr"
    OpenEXR.File({"compression": OpenEXR.PIZ_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"R": np.ones((4, 4), np.float32)}).write(str(path))
    with pytest.raises(exr_file.ExrError, match="PIZ compression is not supported: write EXR files with ZIP"):
        exr_file.read(path)
    not_exr = tmp_path / "x.exr"
    not_exr.write_bytes(b"hello")
    with pytest.raises(exr_file.ExrError, match="not an OpenEXR file"):
        exr_file.read(not_exr)
    truncated = tmp_path / "t.exr"
    good = tmp_path / "g.exr"
    exr_file.write(good, [exr_file.ExrPart({"R": np.ones((30, 30), np.float32)})])
    truncated.write_bytes(good.read_bytes()[:60])
    with pytest.raises(exr_file.ExrError):
        exr_file.read(truncated)
