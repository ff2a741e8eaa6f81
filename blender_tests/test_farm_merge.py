"""addon/farm.py's merge on files made here: the weights, multi-part files (Blender 5's multilayer EXR),
merges of merges, and every refusal with its message. The same function runs end to end on Blender's own
files in test_farm.py."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "addon"))  # its bpy-free modules, as `build.py merge` imports them
import exr_file  # noqa: E402
import farm  # noqa: E402

SETTINGS = {"roulette": "adrrs", "window_width": 5.0, "samples": 0, "seed": 0, "sample_offset": 0}


def chunk(path, value, samples, offset, seed=0, scene="s1", multi=False, size=(6, 5), **settings):
    """A chunk file whose every channel is `value` (and 2 x value in a second part when multi)."""
    fields = farm.header_fields({**SETTINGS, **settings, "seed": seed, "sample_offset": offset}, samples, scene,
                                "0.1.0")
    first = exr_file.ExrPart({c: np.full(size, value, np.float32) for c in "RGBA"},
                             {"name": ("string", b"ViewLayer.Combined")})
    for key, text in fields.items():
        first.set_string(key, text)
    parts = [first]
    if multi:
        parts.append(exr_file.ExrPart({"ViewLayer.Depth.Z": np.full(size, 2 * value, np.float32)},
                                      {"name": ("string", b"ViewLayer.Depth")}))
    exr_file.write(path, parts)
    return path


def test_weights_are_the_sample_counts(tmp_path):
    a = chunk(tmp_path / "a.exr", 1.0, 16, 0)
    b = chunk(tmp_path / "b.exr", 2.0, 48, 16)
    summary = farm.merge(tmp_path / "m.exr", [a, b])
    assert summary["samples"] == 64 and summary["sample_ranges"] == [[0, 0, 16], [0, 16, 48]]
    (part,) = exr_file.read(tmp_path / "m.exr")
    assert np.allclose(part.channels["R"], (16 * 1.0 + 48 * 2.0) / 64)
    fields = part.strings()
    assert fields[farm.SAMPLES] == "64" and fields[farm.MERGED_PARTS] == "2"
    assert farm.SAMPLE_OFFSET not in fields and json.loads(fields[farm.SETTINGS])["window_width"] == 5.0


def test_multi_part_files_and_merges_of_merges(tmp_path):
    a = chunk(tmp_path / "a.exr", 1.0, 10, 0, multi=True)
    b = chunk(tmp_path / "b.exr", 3.0, 30, 10, multi=True)
    c = chunk(tmp_path / "c.exr", 5.0, 20, 0, seed=7, multi=True)  # another seed may reuse offsets
    farm.merge(tmp_path / "ab.exr", [a, b])
    farm.merge(tmp_path / "abc.exr", [tmp_path / "ab.exr", c])
    parts = exr_file.read(tmp_path / "abc.exr")
    assert [p.name for p in parts] == ["ViewLayer.Combined", "ViewLayer.Depth"]
    expected = (10 * 1.0 + 30 * 3.0 + 20 * 5.0) / 60
    assert np.allclose(parts[0].channels["G"], expected)
    assert np.allclose(parts[1].channels["ViewLayer.Depth.Z"], 2 * expected)
    fields = parts[0].strings()
    assert fields[farm.MERGED_PARTS] == "3" and fields[farm.SAMPLES] == "60"
    assert json.loads(fields[farm.SAMPLE_RANGES]) == [[0, 0, 10], [0, 10, 30], [7, 0, 20]]
    # ... and merging the merge with one of its own chunks again is refused.
    with pytest.raises(farm.MergeError, match=r"same samples \(seed 0, sample indices 0-9 and 0-9\)"):
        farm.merge(tmp_path / "x.exr", [tmp_path / "ab.exr", a])


def test_refusals_say_what_does_not_fit(tmp_path):
    a = chunk(tmp_path / "a.exr", 1.0, 16, 0)
    cases = {
        "scene": (chunk(tmp_path / "s.exr", 1.0, 16, 16, scene="s2"), "a different scene or camera"),
        "settings": (chunk(tmp_path / "w.exr", 1.0, 16, 16, window_width=9.0),
                     "other settings than .* \\(window_width differ; only samples, sample_offset"),
        "size": (chunk(tmp_path / "r.exr", 1.0, 16, 16, size=(6, 6)), "other passes, channels or resolution"),
        "passes": (chunk(tmp_path / "p.exr", 1.0, 16, 16, multi=True), "other passes, channels or resolution"),
        "empty": (chunk(tmp_path / "e.exr", 1.0, 0, 16), "holds no samples"),
    }
    for name, (other, message) in cases.items():
        with pytest.raises(farm.MergeError, match=message):
            farm.merge(tmp_path / f"{name}.out.exr", [a, other])
        assert not (tmp_path / f"{name}.out.exr").exists()
    plain = tmp_path / "plain.exr"
    exr_file.write(plain, [exr_file.ExrPart({"R": np.ones((6, 5), np.float32)})])
    with pytest.raises(farm.MergeError, match="no ADRRS sample information .* only frames rendered by the ADRRS"):
        farm.merge(tmp_path / "o.exr", [a, plain])
    with pytest.raises(farm.MergeError, match="cannot read .*missing.exr"):
        farm.merge(tmp_path / "o.exr", [a, tmp_path / "missing.exr"])
    with pytest.raises(farm.MergeError, match="no chunk files"):
        farm.merge(tmp_path / "o.exr", [])


def test_cryptomatte_chunks_are_refused(tmp_path):
    # Ranked (id, coverage) pairs: an average of two ids is a third object's id.
    def with_crypto(path, offset):
        chunk(path, 1.0, 16, offset)
        parts = exr_file.read(path)
        parts.append(exr_file.ExrPart({f"ViewLayer.CryptoObject00.{c}": np.full((6, 5), 0.5, np.float32)
                                       for c in "rgba"}, {"name": ("string", b"ViewLayer.CryptoObject00")}))
        exr_file.write(path, parts)
        return path
    a, b = with_crypto(tmp_path / "a.exr", 0), with_crypto(tmp_path / "b.exr", 16)
    with pytest.raises(farm.MergeError, match="Cryptomatte passes .*ViewLayer.CryptoObject00.* render them in one"):
        farm.merge(tmp_path / "m.exr", [a, b])
    assert not (tmp_path / "m.exr").exists()


def test_scene_digest_is_content_not_identity():
    from dataclasses import dataclass, field

    class BlenderImage:  # stands for a bpy datablock: no __dict__ to walk, a name
        __slots__ = ("name",)

        def __init__(self, name):
            self.name = name

    @dataclass
    class Scene:
        positions: np.ndarray
        materials: dict = field(default_factory=dict)
        image: object = None
        warnings: list = field(default_factory=list)

    def scene(x=0.0, image="wood.png", warning="w"):
        return Scene(np.array([[x, 1.0, 2.0]], np.float32), {"red": (0.8, 0.1, 0.1)}, BlenderImage(image), [warning])

    assert farm.scene_digest(scene()) == farm.scene_digest(scene(warning="other"))  # bookkeeping is not scene
    assert farm.scene_digest(scene()) != farm.scene_digest(scene(x=1e-6))
    assert farm.scene_digest(scene()) != farm.scene_digest(scene(image="stone.png"))
