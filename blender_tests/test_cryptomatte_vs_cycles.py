"""Cryptomatte against Cycles' in both Blenders, and the compositor's Cryptomatte node on our render in
Blender 3.4 (where its Render Layers source can be driven from a script): the Cornell box, 48 x 48,
64 samples, Cryptomatte Object and Material on.

- The same passes (CryptoObject00..02, CryptoMaterial00..02) and the same metadata conventions (layer
  keys, hash, conversion), and every name's hash in our manifest equals Cycles' for that name.
- Per pixel the top-ranked id is Cycles' (both hash the same names), except where a pixel's samples split
  between objects at random (edges): at least 95% of the pixels.
- Each object's coverage summed over the image within 3% of Cycles' (edge pixels are Bernoulli averages
  of 64 samples in ours; about 0.5% of an object's sum for these sizes).
- The node picking 'tall_block' by name gives a matte that is 1 where our passes say the block covers the
  pixel fully, 0 where it is absent, and its sum the block's coverage."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import BLENDERS
from test_passes_vs_cycles import read_passes

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "addon"))
import cryptomatte  # noqa: E402
import exr_file  # noqa: E402

KINDS = ("CryptoObject", "CryptoMaterial")


def coverage_of(passes, kind, name):
    """The coverage of one name per pixel, from the ranked (id, coverage) pairs."""
    target = np.float32(cryptomatte.name_hash(name)[1])
    total = 0.0
    for p in range(cryptomatte.PASSES):
        pairs = passes[f"{kind}{p:02d}"]
        for rank in range(2):
            total = total + np.where(pairs[..., 2 * rank] == target, pairs[..., 2 * rank + 1], 0.0)
    return total


def crypto_metadata(path):
    return {k: v for part in exr_file.read(path) for k, v in part.strings().items() if k.startswith("cryptomatte/")}


@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_cryptomatte_matches_cycles_and_the_node_picks_by_name(blender, tmp_path):
    run = BLENDERS[blender]
    cycles_run = run("cryptomatte_vs_cycles.py", "cycles", tmp_path / "cycles.exr", 64)
    node = ("tall_block", tmp_path / "matte.exr") if blender == "blender34" else ()
    ours_run = run("cryptomatte_vs_cycles.py", "adrrs", tmp_path / "adrrs.exr", 64, *node)
    cycles, ours = read_passes(cycles_run["output"]), read_passes(ours_run["output"])
    wanted = {"Combined", *(f"{k}{p:02d}" for k in KINDS for p in range(cryptomatte.PASSES))}
    assert set(ours) == wanted and wanted <= set(cycles)

    meta_cycles, meta_ours = crypto_metadata(cycles_run["output"]), crypto_metadata(ours_run["output"])
    for key, value in meta_ours.items():
        if not key.endswith("/manifest"):
            assert meta_cycles.get(key) == value, key
    for kind in KINDS:
        key = f"cryptomatte/{cryptomatte.layer_key(f'ViewLayer.{kind}')}/manifest"
        theirs, mine = json.loads(meta_cycles[key]), json.loads(meta_ours[key])
        shared = set(theirs) & set(mine)
        assert len(shared) >= 4 and all(theirs[n] == mine[n] for n in shared), kind

    for kind in KINDS:
        top_ours, top_cycles = ours[f"{kind}00"][..., 0], cycles[f"{kind}00"][..., 0]
        assert np.mean(top_ours == top_cycles) >= 0.95, kind
    for name in ("floor", "back", "left", "right", "short_block", "tall_block"):  # (the light: 14 px, mostly edge)
        a, b = coverage_of(ours, "CryptoObject", name).sum(), coverage_of(cycles, "CryptoObject", name).sum()
        assert b >= 20 and abs(a / b - 1) < 0.03, (name, a, b)

    if node:
        matte = exr_file.read(ours_run["matte"])[0].channels["R"]
        block = coverage_of(ours, "CryptoObject", "tall_block")
        assert (block >= 0.999).sum() > 50
        assert matte[block >= 0.999].min() > 0.99 and matte[block == 0.0].max() < 0.01
        assert abs(matte.sum() / block.sum() - 1) < 0.01


def test_hashes_are_the_specifications():
    # MurmurHash3_x86_32 with seed 0 (published test vectors), and the Cryptomatte specification's own
    # example: "bunny" -> 13851a76, as a float 3.36000126251e-27.
    assert cryptomatte.murmur3_32(b"") == 0
    assert cryptomatte.murmur3_32(b"hello") == 0x248BFA47
    assert cryptomatte.murmur3_32(b"The quick brown fox jumps over the lazy dog") == 0x2E4FF723
    h, f = cryptomatte.name_hash("bunny")
    assert h == 0x13851A76 and f == pytest.approx(3.36000126251e-27, rel=1e-9)
    # Every id is a normal float (no NaN, infinity or denormal), whatever the name.
    for name in (f"object{i}" for i in range(2000)):
        value = np.float32(cryptomatte.name_hash(name)[1])
        assert np.isfinite(value) and (value == 0 or abs(value) >= np.finfo(np.float32).tiny)
