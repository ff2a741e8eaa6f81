"""Splitting one frame across render-farm workers: what each chunk's EXR header carries, and the merge.

Each worker renders the same frame with its own ``scene.adrrs.sample_offset`` (0, n, 2n, ...), so the
chunks draw disjoint random numbers and each trains its own cache: every chunk is an unbiased image of
the frame, and their mean weighted by samples is the image one machine would give on average (without
training, none/classic roulette, it is that image up to float rounding). The engine writes the fields
below into the render result's metadata, which Blender puts into every EXR header it writes;
``merge`` reads them back to weight the chunks and to refuse chunks of different frames.

No bpy here: ``python3 build.py merge`` runs it outside Blender, and inside Blender a script can call
``merge`` of the installed add-on's ``farm`` module.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

if __package__:
    from . import exr_file
else:  # loaded as a top-level module (build.py merge)
    import exr_file

PREFIX = "adrrs/"
SAMPLES = PREFIX + "samples"              # samples per pixel the image holds
SAMPLE_RANGES = PREFIX + "sample_ranges"  # JSON [[seed, first sample index, count], ...]
SAMPLE_OFFSET = PREFIX + "sample_offset"  # a chunk's first sample index and seed (for people reading the
SEED = PREFIX + "seed"                    # header; merged images have only the ranges)
SETTINGS = PREFIX + "settings"            # JSON of the settings that change the image's expected value
SCENE = PREFIX + "scene"                  # digest of the exported scene and camera
VERSION = PREFIX + "version"              # the add-on's version
MERGED_PARTS = PREFIX + "merged_parts"    # how many chunk files a merged image came from
# Settings that may differ between chunks of one frame: which samples, how many, how fast.
PER_CHUNK = ("samples", "sample_offset", "seed", "threads", "time_limit")


class MergeError(ValueError):
    pass


def _feed(h, value) -> None:
    """Hash a value of an exported scene by content, the same in every process."""
    if isinstance(value, np.ndarray):
        h.update(f"a{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        h.update(type(value).__name__.encode())
        for f in dataclasses.fields(value):
            h.update(f.name.encode())
            _feed(h, getattr(value, f.name))
    elif isinstance(value, dict):
        h.update(b"d")
        for key in sorted(value, key=str):
            _feed(h, key)
            _feed(h, value[key])
    elif isinstance(value, (list, tuple)):
        h.update(f"l{len(value)}".encode())
        for item in value:
            _feed(h, item)
    elif value is None or isinstance(value, (bool, int, float, str, bytes)):
        h.update(repr(value).encode())
    else:  # Blender data (a texture's bpy Image): its name; what the render reads of it is exported too
        h.update(f"{type(value).__name__}:{getattr(value, 'name', '')}".encode())


# What an ExportedScene holds that is not the scene (bookkeeping of this export).
_NOT_SCENE = ("warnings", "seconds", "reused_meshes", "skipped")


def scene_digest(exported) -> str:
    """A digest of everything the render is made from: geometry, placements, materials, textures,
    lamps, world and camera. Chunks of one frame on one Blender version share it."""
    h = hashlib.sha256()
    for f in dataclasses.fields(exported):
        if f.name not in _NOT_SCENE:
            h.update(f.name.encode())
            _feed(h, getattr(exported, f.name))
    return h.hexdigest()[:32]


def header_fields(values: dict, samples: int, digest: str, version: str) -> dict:
    """The metadata a finished render carries (str -> str): its samples and the settings that make it."""
    settings = {k: v for k, v in values.items() if k not in PER_CHUNK}
    ranges = [[int(values.get("seed", 0)), int(values.get("sample_offset", 0)), int(samples)]]
    return {SAMPLES: str(int(samples)), SAMPLE_RANGES: json.dumps(ranges), SAMPLE_OFFSET: str(ranges[0][1]),
            SEED: str(ranges[0][0]),
            SETTINGS: json.dumps(settings, sort_keys=True), SCENE: digest, VERSION: version}


def fields_of(parts: list) -> dict:
    """The ADRRS fields of a file's header (the first part that has them)."""
    for part in parts:
        found = {k: v for k, v in part.strings().items() if k.startswith(PREFIX)}
        if found:
            return found
    return {}


def _overlaps(ranges) -> tuple | None:
    """Two sample ranges of the same seed that share sample indices (the same random numbers twice)."""
    by_seed = {}
    for seed, first, count in ranges:
        by_seed.setdefault(seed, []).append((first, first + count))
    for seed, spans in by_seed.items():
        spans.sort()
        for (a0, a1), (b0, b1) in zip(spans, spans[1:]):
            if b0 < a1:
                return seed, (a0, a1), (b0, b1)
    return None


def _layout(parts) -> list:
    return [(p.name, sorted((n, c.shape) for n, c in p.channels.items()), p.data_window) for p in parts]


def merge(out, paths) -> dict:
    """Write to `out` the sample-weighted mean of the EXR files `paths` (chunks of one frame rendered by
    ADRRS with different sample offsets or seeds): every channel of every part, and a header saying the
    merged sample count and ranges. Raises MergeError saying which file does not fit and why."""
    paths = [Path(p) for p in paths]
    if not paths:
        raise MergeError("merge: no chunk files given")
    chunks = []
    for path in paths:
        try:
            parts = exr_file.read(path)
        except OSError as error:
            raise MergeError(f"merge: cannot read {path}: {error.strerror or error}") from None
        except exr_file.ExrError as error:
            raise MergeError(f"merge: {path}: {error}") from None
        fields = fields_of(parts)
        missing = [k for k in (SAMPLES, SAMPLE_RANGES, SETTINGS, SCENE) if k not in fields]
        if missing:
            raise MergeError(f"merge: {path} has no ADRRS sample information in its header (missing "
                             f"{', '.join(missing)}): only frames rendered by the ADRRS engine can be merged")
        try:
            samples, ranges = int(fields[SAMPLES]), json.loads(fields[SAMPLE_RANGES])
        except ValueError:
            raise MergeError(f"merge: {path}: unreadable sample fields in its header") from None
        if samples <= 0:
            raise MergeError(f"merge: {path} holds no samples (a render cancelled before its first pass)")
        chunks.append((path, parts, fields, samples, ranges))

    first_path, first_parts, first_fields = chunks[0][:3]
    for path, parts, fields, _, _ in chunks[1:]:
        if fields[SCENE] != first_fields[SCENE]:
            raise MergeError(f"merge: {path} is a render of a different scene or camera than {first_path} "
                             f"(scene digest {fields[SCENE]} vs {first_fields[SCENE]})")
        if fields[SETTINGS] != first_fields[SETTINGS]:
            a, b = json.loads(first_fields[SETTINGS]), json.loads(fields[SETTINGS])
            differ = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            raise MergeError(f"merge: {path} was rendered with other settings than {first_path} "
                             f"({', '.join(differ)} differ; only {', '.join(PER_CHUNK)} may)")
        if _layout(parts) != _layout(first_parts):
            raise MergeError(f"merge: {path} has other passes, channels or resolution than {first_path}")
    crypto = sorted({n for p in first_parts for n in p.channels if ".Crypto" in n or n.startswith("Crypto")})
    if crypto:
        # Ranked (id, coverage) pairs cannot be averaged channel by channel.
        raise MergeError(f"merge: {first_path} has Cryptomatte passes ({crypto[0].rpartition('.')[0]}, ...), which "
                         "cannot be merged by averaging: render them in one chunk, or leave them off in the chunks")
    all_ranges = [r for chunk in chunks for r in chunk[4]]
    clash = _overlaps(all_ranges)
    if clash:
        seed, a, b = clash
        raise MergeError(f"merge: two chunks drew the same samples (seed {seed}, sample indices {a[0]}-{a[1] - 1} "
                         f"and {b[0]}-{b[1] - 1}): give each chunk its own sample offset")

    total = sum(chunk[3] for chunk in chunks)
    merged = []
    for index, template in enumerate(first_parts):
        channels = {}
        for name in template.channels:
            acc = np.zeros(template.channels[name].shape, np.float64)
            for _, parts, _, samples, _ in chunks:
                acc += parts[index].channels[name].astype(np.float64) * samples
            channels[name] = (acc / total).astype(np.float32)
        kept = {k: v for k, v in template.attributes.items() if k not in (SAMPLE_OFFSET, SEED)}
        part = exr_file.ExrPart(channels, kept, template.data_window)
        if any(k.startswith(PREFIX) for k in part.strings()) or index == 0:
            part.set_string(SAMPLES, str(total))
            part.set_string(SAMPLE_RANGES, json.dumps(sorted(all_ranges)))
            part.set_string(MERGED_PARTS, str(sum(int(c[2].get(MERGED_PARTS, 1)) for c in chunks)))
        merged.append(part)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    exr_file.write(out, merged)
    return {"output": str(out), "parts": len(chunks), "samples": total, "sample_ranges": sorted(all_ranges)}
