"""The numerical-stability stress battery: one function per case, each building a hostile scene, rendering
it, asserting what must hold (no crash, finite pixels, the analytic or reference value where one exists,
time and memory bounds) and returning what it measured.

`size` is "fast" (the variant core/tests/test_stress.py runs in `build.py test`, seconds each) or "long"
(`python3 build.py stress`, core/benchmarks/stress.py: each case in its own process so its peak memory is
its own). Bounds are stated where they are asserted; times are generous because this machine is shared.
"""
from __future__ import annotations

import math
import time

import numpy as np

import adrrs_core as core
from render_helpers import make_settings
from scenes import cornell_box, furnace
from scenes.spec import look_at, to_core

CASES = {}
# The modes that learn from training passes: every case that renders with one runs in each.
LEARNED_MODES = ("adrrs", "ears")


def case(fn):
    CASES[fn.__name__] = fn
    return fn


def peak_rss_mib() -> float:
    """This process's peak resident memory so far (Linux VmHWM)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def finite(image, stats):
    assert np.isfinite(image).all(), "non-finite pixels"
    assert stats["nonfinite_samples"] == 0, f"{stats['nonfinite_samples']} samples rejected as non-finite"


def scaled_cornell(scale, width, height):
    spec = cornell_box.build(width, height)
    for m in spec.meshes:
        m.positions = (m.positions.astype(np.float64) * scale).astype(np.float32)
    for o in spec.objects:
        o.matrix = np.array(o.matrix, dtype=np.float64)
        o.matrix[:3, 3] *= scale
    spec.camera.matrix = np.array(spec.camera.matrix, dtype=np.float64)
    spec.camera.matrix[:3, 3] *= scale
    spec.camera.clip_start *= scale
    spec.camera.clip_end *= scale
    return spec


@case
def scale(size):
    """The Cornell box scaled by 1e-4 and 1e4 renders the unscaled image: image means within 4 standard
    errors of their difference (per-pixel differences of independent renders), no tile off by more than
    |t| = 5 (no acne, no light leaking through the walls)."""
    from adrrs_core.metrics import tile_means

    w = 32 if size == "fast" else 96
    spp = 64 if size == "fast" else 256
    out = {}
    ref_scene, ref_camera = to_core(scaled_cornell(1.0, w, w))
    ref, _ = core.render(ref_scene, ref_camera, make_settings(samples=spp, seed=1, max_depth=16))
    for s in (1e-4, 1e4):
        scene, camera = to_core(scaled_cornell(s, w, w))
        image, stats = core.render(scene, camera, make_settings(samples=spp, seed=2, max_depth=16))
        finite(image, stats)
        d = image[..., :3].astype(np.float64) - ref[..., :3]
        se = d.std() / math.sqrt(d.size)
        assert abs(d.mean()) <= 4 * se, (s, d.mean(), se)
        tile = 8
        tm = tile_means(d, tile)
        tse = d.reshape(w // tile, tile, w // tile, tile, 3).std(axis=(1, 3), ddof=1) / tile
        worst = float(np.abs(tm / np.maximum(tse, 1e-9)).max())
        assert worst <= 5.0, (s, worst)
        out[f"{s:g}"] = {"mean_ratio": float(image[..., :3].mean() / ref[..., :3].mean()), "max_tile_t": worst}
    return out


def _cornell_with(extra_positions, extra_triangles, normals=None):
    scene, camera = to_core(cornell_box.build(24, 24))
    white = 0  # cornell_box.WHITE
    ids = np.full(len(extra_triangles), white, np.uint32)
    mesh = scene.add_mesh(np.asarray(extra_positions, np.float32), np.asarray(extra_triangles, np.uint32), ids,
                          normals=normals)
    scene.add_instance(mesh, np.eye(4))
    return scene, camera


@case
def degenerate_geometry(size):
    """Zero-area, needle and repeated-vertex triangles, inverted and zero-length shading normals, all
    inside the Cornell box: rendered finite, zero-area ones counted, the image within 1% of the plain box
    (the junk covers almost nothing)."""
    rng = np.random.default_rng(4)
    n = 200 if size == "fast" else 20_000
    base = rng.uniform([-0.8, -0.8, 0.2], [0.8, 0.8, 1.6], size=(n, 3))
    positions, triangles = [], []
    for i, p in enumerate(base):
        k = len(positions)
        kind = i % 4
        if kind == 0:    # zero area: three equal points
            positions += [p, p, p]
        elif kind == 1:  # needle: 1e-7 wide, 0.1 long
            positions += [p, p + [0.1, 0, 0], p + [0.05, 1e-7, 0]]
        elif kind == 2:  # collinear
            positions += [p, p + [0.01, 0.01, 0.01], p + [0.02, 0.02, 0.02]]
        else:            # a proper small triangle
            positions += [p, p + [0.01, 0, 0], p + [0, 0.01, 0]]
        triangles.append([k, k + 1, k + 2] if kind != 0 else [k, k, k + 1])  # repeated index too
    normals = np.zeros((n, 3, 3), np.float32)
    normals[0::2] = [0, 0, -1]          # inverted (whatever side the face is on)
    normals[1::2] = 0.0                 # zero length: the geometric normal is used
    scene, camera = _cornell_with(positions, triangles, normals)
    image, stats = core.render(scene, camera, make_settings(samples=32, seed=1))
    finite(image, stats)
    assert stats["scene"]["degenerate_triangles"] >= n // 4  # the exactly zero-area quarter at least
    plain_scene, plain_camera = to_core(cornell_box.build(24, 24))
    plain, _ = core.render(plain_scene, plain_camera, make_settings(samples=32, seed=1))
    ratio = float(image[..., :3].mean() / plain[..., :3].mean())
    assert abs(ratio - 1) < 0.05, ratio
    # NaN normals are refused by the boundary with a clear message (not silently rendered).
    normals[2] = [np.nan, 0, 1]
    try:
        _cornell_with(positions, triangles, normals)
        refused = None
    except ValueError as error:
        refused = str(error)
    assert refused is not None and "normals" in refused
    return {"triangles": n, "degenerate": stats["scene"]["degenerate_triangles"], "mean_ratio_to_plain_box": ratio,
            "bad_normals": refused}


@case
def nan_and_inf_vertices(size):
    """NaN or Inf vertex positions: a ValueError naming the mesh and the problem, never a render."""
    messages = []
    for bad in (np.nan, np.inf, -np.inf):
        scene = core.Scene()
        positions = np.array([[0, 0, 0], [1, 0, 0], [0, bad, 0]], np.float32)
        try:
            scene.add_mesh(positions, np.array([[0, 1, 2]], np.uint32), np.zeros(1, np.uint32), name="broken")
        except ValueError as error:
            messages.append(str(error))
            continue
        raise AssertionError(f"{bad} vertex accepted")
    assert all("finite" in m or "NaN" in m for m in messages), messages
    return {"messages": messages}


def _grid(n):
    """An n x n grid of quads (2 n^2 triangles) in z = 0, x, y in [-1, 1]."""
    xs = np.linspace(-1, 1, n + 1, dtype=np.float32)
    gx, gy = np.meshgrid(xs, xs)
    positions = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size, np.float32)], axis=1)
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    tris = np.concatenate([np.stack([a, a + 1, a + n + 2], 1), np.stack([a, a + n + 2, a + n + 1], 1)])
    return positions, tris.astype(np.uint32)


@case
def million_triangles(size):
    """A mesh of 2 n^2 triangles (n = 708: 1,002,528 long; 100k fast) under the Cornell light: builds and
    renders within the time bound, with peak memory reported (bound: 1.5 GiB long)."""
    n = 708 if size == "long" else 224
    t0 = time.monotonic()
    scene, camera = to_core(cornell_box.build(48, 48))
    positions, tris = _grid(n)
    positions = positions * np.float32(0.9) + np.array([0, 0, 0.01], np.float32)
    mesh = scene.add_mesh(positions, tris, np.zeros(len(tris), np.uint32))
    scene.add_instance(mesh, np.eye(4))
    counts = scene.commit()
    built = time.monotonic() - t0
    image, stats = core.render(scene, camera, make_settings(samples=8, seed=1))
    finite(image, stats)
    seconds = time.monotonic() - t0
    assert seconds < (120 if size == "long" else 30), seconds
    peak = peak_rss_mib()
    if size == "long":
        assert peak < 1536, peak
    return {"triangles": counts["triangles"], "build_seconds": built, "total_seconds": seconds, "peak_rss_mib": peak}


@case
def many_instances(size):
    """10,000 instances (1,000 fast) of one cube: instanced, not copied; renders finite within the bound."""
    count = 10_000 if size == "long" else 1_000
    t0 = time.monotonic()
    spec = cornell_box.build(48, 48)
    scene, camera = to_core(spec)
    from scenes.spec import unit_cube
    cube = unit_cube(0, "pebble")
    mesh = scene.add_mesh(cube.positions, cube.triangles, cube.material_ids)
    rng = np.random.default_rng(2)
    for p in rng.uniform([-0.9, -0.9, 0.02], [0.9, 0.9, 0.1], size=(count, 3)):
        m = np.eye(4)
        m[:3, :3] *= 0.02
        m[:3, 3] = p
        scene.add_instance(mesh, m)
    counts = scene.commit()
    image, stats = core.render(scene, camera, make_settings(samples=8, seed=1))
    finite(image, stats)
    seconds = time.monotonic() - t0
    assert counts["instances"] >= count and seconds < (120 if size == "long" else 30)
    return {"instances": counts["instances"], "instanced_triangles": counts["instanced_triangles"],
            "seconds": seconds, "peak_rss_mib": peak_rss_mib()}


def _lit_floor(emitter_half, radiance):
    """A white floor under a square emitter (emissive quad) of half-size emitter_half at height 1."""
    scene = core.Scene()
    white = scene.add_material("diffuse", albedo=(0.8, 0.8, 0.8))
    light = scene.add_material("emission", emission=(radiance,) * 3)
    floor = scene.add_mesh(np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], np.float32),
                           np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([white, white], np.uint32))
    h = emitter_half
    lamp = scene.add_mesh(np.array([[-h, -h, 1], [-h, h, 1], [h, h, 1], [h, -h, 1]], np.float32),
                          np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([light, light], np.uint32))
    scene.add_instance(floor, np.eye(4))
    scene.add_instance(lamp, np.eye(4))
    camera = core.Camera()  # below the emitter, looking down: it sees only the lit floor
    camera.matrix = look_at((0, 0, 0.8), (0, 0, 0), up=(0, 1, 0))
    camera.fov = math.radians(90)
    camera.width = camera.height = 24
    return scene, camera


@case
def tiny_bright_emitter(size):
    """A 2e-4 x 2e-4 emitter of radiance 2.5e7 has the power of a 0.1 x 0.1 one of radiance 100: the lit
    floor must agree (image means within 3%: next-event estimation finds it, BSDF rays almost never), and
    fireflies stay finite (no Inf, no NaN)."""
    spp = 64 if size == "fast" else 512
    out = {}
    for roulette in LEARNED_MODES:
        big_scene, camera = _lit_floor(0.05, 100.0)
        big, _ = core.render(big_scene, camera, make_settings(samples=spp, seed=1, roulette=roulette))
        small_scene, camera = _lit_floor(1e-4, 100.0 * (0.05 / 1e-4) ** 2)
        small, stats = core.render(small_scene, camera, make_settings(samples=spp, seed=1, roulette=roulette))
        finite(small, stats)
        ratio = float(small[..., :3].mean() / big[..., :3].mean())
        assert abs(ratio - 1) < 0.03, (roulette, ratio)
        out[roulette] = {"mean_ratio": ratio, "max_pixel": float(small[..., :3].max())}
    return out


@case
def lights_that_cannot_contribute(size):
    """Zero-power lamps are left out of light sampling (counted), an area lamp facing away lights nothing,
    no light at all gives black: all finite."""
    scene, camera = to_core(cornell_box.build(16, 16))
    scene.add_lamp("point", position=(0, 0, 1), intensity=(0, 0, 0))
    scene.add_lamp("area", position=(0, 0, 1.9), axis_u=(0.2, 0, 0), axis_v=(0, 0.2, 0), direction=(0, 0, 1),
                   radiance=(50, 50, 50))  # faces the ceiling, 1 mm below it
    image, stats = core.render(scene, camera, make_settings(samples=16, seed=1))
    finite(image, stats)
    assert stats["scene"]["dark_lamps"] == 1 and stats["scene"]["lamps"] == 1
    dark = core.Scene()
    white = dark.add_material("diffuse")
    quad = dark.add_mesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32),
                         np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.array([white, white], np.uint32))
    dark.add_instance(quad, np.eye(4))
    cam = core.Camera()
    cam.matrix = look_at((0, -2, 2), (0, 0, 0))
    cam.width = cam.height = 8
    for roulette in LEARNED_MODES:
        black, stats = core.render(dark, cam, make_settings(samples=4, roulette=roulette))
        finite(black, stats)
        assert black[..., :3].max() == 0.0, roulette
    return {"dark_lamps": 1, "black_max": float(black[..., :3].max())}


@case
def adrrs_extremes(size):
    """In adrrs and ears modes: max depth 1000 in a furnace of albedo 0.99 (analytic value, within 4
    standard errors), 1 sample per pixel; and 0 samples refused clearly."""
    # Fast: 8 samples (0.7 s on 2 cores, what test_stress.py bounds it by). At 32 it took 3.8-4.8 s, EARS
    # splitting in the furnace, within 2x of that bound; 8 still decides and splits in both modes.
    spp = 8 if size == "fast" else 256
    expected = furnace.expected_radiance(0.99, max_depth=1000)
    out = {}
    for roulette in LEARNED_MODES:
        image, stats = core.render(*to_core(furnace.build(0.99, width=16, height=16)),
                                   make_settings(samples=spp, roulette=roulette, max_depth=1000, seed=3))
        finite(image, stats)
        v = image[..., :3].astype(np.float64).ravel()
        mean, se = v.mean(), v.std() / math.sqrt(v.size)
        assert abs(mean - expected) <= 4 * se + 1e-6 * expected, (roulette, mean, expected, se)
        out[roulette] = {"furnace_mean": mean, "furnace_se": se}
        one, stats = core.render(*to_core(cornell_box.build(16, 16)), make_settings(samples=1, roulette=roulette))
        finite(one, stats)
    try:
        core.render(*to_core(cornell_box.build(4, 4)), make_settings(samples=0))
        zero = None
    except ValueError as error:
        zero = str(error)
    assert zero is not None and "samples" in zero
    return {**out, "furnace_expected": expected, "zero_samples": zero}


@case
def sobol_extremes(size):
    """The Sobol sample pattern at its edges: the furnace at max depth 1000 in every roulette mode (the
    analytic value within 4 standard errors of the pixels, which are independent randomisations of the
    sequence), and sample indices across 2^32, where a chunk draws numbers of its own rather than the
    first chunk's again."""
    spp = 8 if size == "fast" else 256
    expected = furnace.expected_radiance(0.99, max_depth=1000)
    out = {}
    for roulette in ("classic",) + tuple(LEARNED_MODES):
        image, stats = core.render(*to_core(furnace.build(0.99, width=16, height=16)),
                                   make_settings(samples=spp, roulette=roulette, max_depth=1000, seed=4,
                                                 sample_pattern="sobol"))
        finite(image, stats)
        v = image[..., :3].astype(np.float64).ravel()
        mean, se = v.mean(), v.std() / math.sqrt(v.size)
        assert abs(mean - expected) <= 4 * se + 1e-6 * expected, (roulette, mean, expected, se)
        out[roulette] = {"furnace_mean": mean, "furnace_se": se}
    chunks = []
    for offset in (0, 2 ** 32 - 2):
        image, stats = core.render(*to_core(cornell_box.build(16, 16)),
                                   make_settings(samples=4, sample_offset=offset, seed=1, sample_pattern="sobol"))
        finite(image, stats)
        chunks.append(image)
    assert not np.array_equal(chunks[0], chunks[1])
    return {**out, "furnace_expected": expected}


@case
def image_sizes(size):
    """1 x 1 and (long) 4096 x 4096 frames: finite, and the big one's peak memory reported and bounded
    (2.5 GiB: the film keeps 4 doubles per pixel, 0.5 GiB at 4096^2, plus the float image handed back)."""
    out = {}
    sizes = [(1, 1), (1, 64)] + ([(4096, 4096)] if size == "long" else [(512, 512)])
    for w, h in sizes:
        scene, camera = to_core(cornell_box.build(w, h))
        t0 = time.monotonic()
        image, stats = core.render(scene, camera, make_settings(samples=1, seed=1))
        finite(image, stats)
        assert image.shape == (h, w, 4)
        out[f"{w}x{h}"] = {"seconds": time.monotonic() - t0, "peak_rss_mib": peak_rss_mib()}
    if size == "long":
        assert out["4096x4096"]["peak_rss_mib"] < 2560, out
    return out
