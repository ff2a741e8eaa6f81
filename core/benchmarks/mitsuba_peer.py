"""Mitsuba 3 as a benchmark peer: the same SceneSpec the core gets (scenes/spec.py), rendered by Mitsuba's
`path` integrator in its vectorised CPU variant (llvm_ad_rgb), for a wall-time budget.

What is matched, so the comparison is like with like: the same triangles (instances baked into world
space), the same diffuse reflectances and emitted radiance, emission on both sides of a surface as in
the core and Cycles (Mitsuba's area lights emit on one side: each emitter becomes two copies facing
away from each other, 1e-5 of the scene's size apart), the same camera (perspective, field of view on
the larger side), a box pixel filter one pixel wide (the core's and the Cycles reference's), and the
same longest path (Mitsuba counts the camera segment: max_depth = scatterings + 1). Mitsuba keeps its
own Russian roulette (from depth 5, throughput-based), as an artist using it would. Closures it cannot
express exactly (Principled: Mitsuba's is another model) are refused with a clear error rather than
approximated.

Used by bench_error.py in a subprocess (the LLVM JIT keeps its own threads and memory):

    python mitsuba_peer.py SCENE OUT.exr SECONDS SEED [WIDTH HEIGHT MAX_DEPTH [RR_DEPTH]]

prints `ADRRS_RESULT {"seconds": ..., "spp": ...}`. Mitsuba's LLVM variant needs libLLVM >= 16
(Debian 12: `apt-get install libllvm19`); `llvm_library()` finds it with `ldconfig -p` and points
DRJIT_LIBLLVM_PATH at it before Mitsuba is imported.
"""
from __future__ import annotations

import importlib
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

MIN_LLVM = 16
VARIANT = "llvm_ad_rgb"


class Unsupported(ValueError):
    """A scene feature Mitsuba cannot render the way the core does."""


def llvm_library() -> str | None:
    """Path of the newest libLLVM >= 16 the dynamic linker knows (DRJIT_LIBLLVM_PATH if already set)."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    try:
        listing = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    best = None
    for line in listing.splitlines():
        m = re.match(r"\s*libLLVM(?:-(\d+)\.so[.\d]*|\.so\.(\d+)[.\d]*)\s.*=>\s*(\S+)", line)
        if not m:
            continue
        version = int(m.group(1) or m.group(2))
        if version >= MIN_LLVM and (best is None or version > best[0]):
            best = (version, m.group(3))
    return best[1] if best else None


def load_mitsuba():
    """The mitsuba module with the LLVM variant set; a clear error when it or libLLVM is missing."""
    lib = llvm_library()
    if lib is None:
        raise RuntimeError(f"Mitsuba's {VARIANT} needs libLLVM >= {MIN_LLVM} (Debian 12: apt-get install libllvm19)")
    os.environ["DRJIT_LIBLLVM_PATH"] = lib
    import mitsuba as mi
    mi.set_variant(VARIANT)
    return mi


def _rgb(value):
    return {"type": "rgb", "value": [float(v) for v in value]}


def _closure_bsdf(c):
    kind = c["type"]
    color = c.get("color", (0.8, 0.8, 0.8))
    if kind == "diffuse":
        return {"type": "diffuse", "reflectance": _rgb(color)}
    if kind == "glossy":  # Blender's Glossy: GGX with alpha = roughness^2, Fresnel-free, tinted
        r = float(c.get("roughness", 0.5))
        if c.get("energy_compensation"):
            raise Unsupported("multiscatter GGX has no Mitsuba equivalent")
        if r == 0.0:
            return {"type": "conductor", "material": "none", "specular_reflectance": _rgb(color)}
        return {"type": "roughconductor", "material": "none", "distribution": "ggx", "alpha": r * r,
                "specular_reflectance": _rgb(color)}
    if kind == "glass" and float(c.get("roughness", 0.0)) == 0.0:
        return {"type": "dielectric", "int_ior": float(c.get("ior", 1.5)), "ext_ior": 1.0,
                "specular_transmittance": _rgb(color), "specular_reflectance": _rgb(color)}
    raise Unsupported(f"closure {kind!r} (as the core renders it) has no exact Mitsuba equivalent")


def _material_bsdf(m):
    """The material's BSDF; opaque ones wrapped in `twosided` (Mitsuba's reflect on the front side only,
    Blender's on both, as seen from either side)."""
    bsdf = _front_bsdf(m)
    return bsdf if bsdf["type"] == "dielectric" else {"type": "twosided", "bsdf": bsdf}


def _front_bsdf(m):
    black = {"type": "diffuse", "reflectance": _rgb((0.0, 0.0, 0.0))}
    if m.kind == "emission":
        return black
    if m.kind == "diffuse":
        return {"type": "diffuse", "reflectance": _rgb(m.albedo)}
    closures = list(m.closures)
    if not closures:
        return black
    weights = [float(c.get("weight", (1.0, 1.0, 1.0))[0]) for c in closures]
    if any(c.get("weight") is not None and len(set(c["weight"])) > 1 for c in closures):
        raise Unsupported(f"material {m.name!r}: coloured closure weights")
    if abs(sum(weights) - 1.0) > 1e-6:
        raise Unsupported(f"material {m.name!r}: closure weights do not sum to 1")
    if len(closures) > 1 and any(c["type"] == "glass" for c in closures):
        raise Unsupported(f"material {m.name!r}: glass mixed with other closures")
    bsdf, total = _closure_bsdf(closures[0]), weights[0]
    for c, w in zip(closures[1:], weights[1:]):  # blendbsdf: (1 - weight) first + weight second
        bsdf = {"type": "blendbsdf", "weight": w / (total + w), "bsdf_0": bsdf, "bsdf_1": _closure_bsdf(c)}
        total += w
    return bsdf


def unsupported(spec) -> str | None:
    """Why Mitsuba cannot render `spec` as the core does, or None (no Mitsuba needed to tell)."""
    cam = spec.camera
    if (cam.projection != "perspective" or cam.shift_x or cam.shift_y or cam.sensor_fit != "auto"
            or cam.pixel_aspect != 1.0):
        return "only an unshifted perspective camera with automatic sensor fit and square pixels"
    try:
        for m in spec.materials:
            _material_bsdf(m)
            if any(float(v) < 0.0 for v in m.emission):
                raise Unsupported("negative emission")
    except Unsupported as e:
        return str(e)
    return None


def _transform(points, matrix):
    m = np.asarray(matrix, np.float64)
    return np.asarray(points, np.float64) @ m[:3, :3].T + m[:3, 3]


def _mesh(mi, name, positions, triangles, bsdf: dict, emission=None):
    """A Mitsuba mesh from numpy buffers, with its BSDF (and an area emitter of radiance `emission`)."""
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    if emission is not None:
        props["emitter"] = mi.load_dict({"type": "area", "radiance": _rgb(emission)})
    mesh = mi.Mesh(name, len(positions), len(triangles), props, has_vertex_normals=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = np.ascontiguousarray(positions, np.float32).ravel()
    params["faces"] = np.ascontiguousarray(triangles, np.uint32).ravel()
    params.update()
    return mesh


def scene_dict(mi, spec, max_depth: int, rr_depth: int | None = None) -> dict:
    """Mitsuba's scene dict for a SceneSpec; `max_depth` in the core's scatterings per path; `rr_depth`
    the first vertex (1 = the primary hit) roulette may end a path at, as the core's rr_min_depth
    (None: Mitsuba's own default, 5)."""
    reason = unsupported(spec)
    if reason:
        raise Unsupported(reason)
    cam = spec.camera
    bsdfs = [_material_bsdf(m) for m in spec.materials]
    placed = []  # (name, material id, world positions, triangles)
    for o in spec.objects:
        mesh = spec.mesh(o.mesh)
        positions = _transform(mesh.positions, o.matrix)
        triangles = np.asarray(mesh.triangles, np.uint32)
        if np.linalg.det(np.asarray(o.matrix, np.float64)[:3, :3]) < 0:
            triangles = triangles[:, ::-1]  # a mirroring transform turns the winding over
        for mid in np.unique(mesh.material_ids):
            placed.append((f"{o.name}_{mid}", int(mid), positions, triangles[np.asarray(mesh.material_ids) == mid]))
    everything = np.concatenate([p for _, _, p, _ in placed])
    gap = 1e-5 * float(np.max(everything.max(axis=0) - everything.min(axis=0)))
    d = {"type": "scene",
         "integrator": {"type": "path", "max_depth": int(max_depth) + 1,
                        **({} if rr_depth is None else {"rr_depth": int(rr_depth)})},
         "sensor": {"type": "perspective", "fov": math.degrees(cam.fov), "fov_axis": "larger",
                    "near_clip": float(cam.clip_start), "far_clip": float(cam.clip_end),
                    "to_world": _camera_to_world(mi, cam.matrix),
                    "film": {"type": "hdrfilm", "width": int(cam.width), "height": int(cam.height),
                             "pixel_format": "rgb", "rfilter": {"type": "box"}},
                    "sampler": {"type": "independent"}}}
    for name, mid, positions, triangles in placed:
        emission = spec.materials[mid].emission
        if not any(float(v) != 0.0 for v in emission):
            d[name] = _mesh(mi, name, positions, triangles, bsdfs[mid])
            continue
        # Two-sided emission: one copy per side, each pushed off the surface along the normal it emits
        # on; every triangle gets its own corners so each offset is exact.
        v0, v1, v2 = (positions[triangles[:, k]] for k in range(3))
        normals = np.cross(v1 - v0, v2 - v0)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        for side, sign in (("front", 1.0), ("back", -1.0)):
            corners = (np.stack([v0, v1, v2], axis=1) + sign * gap * normals[:, None, :]).reshape(-1, 3)
            faces = np.arange(len(corners), dtype=np.uint32).reshape(-1, 3)
            if sign < 0:
                faces = faces[:, ::-1]
            d[f"{name}_{side}"] = _mesh(mi, f"{name}_{side}", corners, faces, bsdfs[mid], emission)
    if any(float(v) != 0.0 for v in spec.background):
        d["background"] = {"type": "constant", "radiance": _rgb(spec.background)}
    return d


def _camera_to_world(mi, matrix):
    m = np.asarray(matrix, np.float64)
    eye, up, back = m[:3, 3], m[:3, 1], m[:3, 2]
    return mi.ScalarTransform4f().look_at(origin=eye.tolist(), target=(eye - back).tolist(), up=up.tolist())


def render(spec, seed: int, max_depth: int, seconds: float | None = None, samples: int | None = None,
           rr_depth: int | None = None):
    """(linear RGB image (H, W, 3) float32, seconds rendering took, samples per pixel) of Mitsuba rendering
    `spec` for about `seconds`, or for exactly `samples` per pixel. One untimed 1-spp render first
    compiles the kernels (the core's and Cycles' timings leave out their scene setup too); then passes of
    doubling size (at most 64 spp, each with its own seed) until the budget is spent; the image is their
    spp-weighted mean."""
    if (seconds is None) == (samples is None):
        raise ValueError("give seconds or samples")
    mi = load_mitsuba()
    scene = mi.load_dict(scene_dict(mi, spec, max_depth, rr_depth))
    np.asarray(mi.render(scene, spp=1, seed=2**31 - 1 - seed))
    total, spp_done, spp, pass_index = None, 0, 1, 0
    t0 = time.perf_counter()
    while True:
        t_pass = time.perf_counter()
        image = np.asarray(mi.render(scene, spp=spp, seed=seed * 4099 + pass_index), np.float64)
        per_spp = (time.perf_counter() - t_pass) / spp
        total = image * spp if total is None else total + image * spp
        spp_done += spp
        pass_index += 1
        if samples is not None:
            spp = min(64, 2 * spp, samples - spp_done)
        else:
            spp = int(min(64, 2 * spp, (seconds - (time.perf_counter() - t0)) / per_spp))
        if spp < 1:
            break
    return (total / spp_done).astype(np.float32), time.perf_counter() - t0, spp_done


def main(argv) -> int:
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    from adrrs_core.image_io import write_exr

    name, out, seconds, seed = argv[0], argv[1], float(argv[2]), int(argv[3])
    module = importlib.import_module(f"scenes.{name}")
    spec = module.build(int(argv[4]), int(argv[5])) if len(argv) > 5 else module.build()
    max_depth = int(argv[6]) if len(argv) > 6 else 64
    rr_depth = int(argv[7]) if len(argv) > 7 else None
    image, took, spp = render(spec, seed, max_depth, seconds=seconds, rr_depth=rr_depth)
    rgba = np.concatenate([image, np.ones(image.shape[:2] + (1,), np.float32)], axis=2)
    write_exr(out, rgba)
    print("ADRRS_RESULT " + json.dumps({"seconds": took, "spp": spp}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
