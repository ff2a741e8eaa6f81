"""Cryptomatte (the open Psyop specification Blender and Cycles follow): per pixel, the objects and
materials its samples hit first, ranked by coverage, each named by a hash of its name so a compositor can
pick one by name (the Cryptomatte node, or any other Cryptomatte reader).

The core counts which instance and material each sample's camera ray hit (data_passes.h); here the
indices become the names' hashes and the passes Blender expects: `CryptoObject00..02` (and
`CryptoMaterial..`), each RGBA = (id, coverage) of two ranks, with the layer's manifest and conventions
in the frame's metadata. No bpy here.
"""
from __future__ import annotations

import json
import struct

import numpy as np

RANKS = 6  # the core's kCoverageRanks (Cycles' default depth): three RGBA passes of two ranks each
PASSES = RANKS // 2


def murmur3_32(data: bytes, seed: int = 0) -> int:
    """MurmurHash3's 32-bit x86 variant (what the specification names MurmurHash3_32)."""
    c1, c2, mask = 0xCC9E2D51, 0x1B873593, 0xFFFFFFFF

    def rotl(x, r):
        return ((x << r) | (x >> (32 - r))) & mask

    h = seed & mask
    body = len(data) // 4 * 4
    for i in range(0, body, 4):
        k = int.from_bytes(data[i:i + 4], "little")
        k = rotl((k * c1) & mask, 15) * c2 & mask
        h = (rotl(h ^ k, 13) * 5 + 0xE6546B64) & mask
    tail = data[body:]
    if tail:
        k = int.from_bytes(tail, "little")
        h ^= rotl((k * c1) & mask, 15) * c2 & mask
    h ^= len(data)
    h = ((h ^ (h >> 16)) * 0x85EBCA6B) & mask
    h = ((h ^ (h >> 13)) * 0xC2B2AE35) & mask
    return h ^ (h >> 16)


def name_hash(name: str) -> tuple:
    """(the name's 32-bit hash, the float id written into the passes). The specification keeps the id a
    normal float: an exponent of all zeros or all ones (denormals, infinities, NaN) gets one bit flipped."""
    h = murmur3_32(name.encode("utf-8"))
    exponent = (h >> 23) & 0xFF
    if exponent in (0, 255):
        h ^= 1 << 23
    return h, struct.unpack("<f", struct.pack("<I", h))[0]


def layer_key(layer: str) -> str:
    """The metadata key's middle part for a Cryptomatte layer: its name's hash, 7 hex digits."""
    return f"{murmur3_32(layer.encode('utf-8')):08x}"[:7]


def metadata(layer: str, names) -> dict:
    """The frame metadata a reader finds the layer by (cryptomatte/<key>/name, hash, conversion,
    manifest: {name: hash in hex})."""
    key = f"cryptomatte/{layer_key(layer)}/"
    manifest = {name: f"{name_hash(name)[0]:08x}" for name in dict.fromkeys(names)}
    return {key + "name": layer, key + "hash": "MurmurHash3_32", key + "conversion": "uint32_to_float32",
            key + "manifest": json.dumps(manifest, sort_keys=True)}


def blender_passes(ranked: np.ndarray, names) -> list:
    """The core's ranked (index, coverage) pairs, (H, W, 2 x RANKS), as Blender's passes: PASSES arrays
    (H, W, 4) of (id, coverage, id, coverage). Ranks without coverage get id 0."""
    ids = np.array([name_hash(n)[1] for n in names] or [0.0], np.float32)
    index = ranked[..., 0::2].astype(np.int64)
    coverage = ranked[..., 1::2]
    hashed = np.where(coverage > 0.0, ids[np.clip(index, 0, len(ids) - 1)], np.float32(0.0))
    pairs = np.empty(ranked.shape, np.float32)
    pairs[..., 0::2], pairs[..., 1::2] = hashed, coverage
    return [np.ascontiguousarray(pairs[..., 4 * p:4 * p + 4]) for p in range(PASSES)]
