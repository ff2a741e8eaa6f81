"""Blender's Noise Texture and Vector Math nodes, through the add-on's graph compiler and the core, against
Blender's own evaluation of the same nodes (both Blenders; scripts/noise_in_blender.py).

A procedural material is tuned by eye to one exact pattern, so "noise-like" is not enough: at 300
random points the core must give Blender's values. These are deterministic functions, so the tolerance
is float32 rounding, not a standard error. At the points themselves the Fac outputs agree to 1e-6; the
colour channels and the distortion read the noise at points offset by 100..200, where one float32 step
is 1.5e-5 (Blender's compiler fuses the offset's multiply-add, so the offset points differ by a step),
times the noise's slope, growing with each octave's lacunarity and, in the multifractal types, with the
product's magnitude: the largest difference seen is 3.9e-4 at a value of 1.7, 1.5e-4 for fBM. Bound:
3e-4 * (1 + |value|). A wrong gradient, hash constant, octave rule or seed offset moves values by ~0.1."""
import json

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core
from blender_helpers import BLENDERS

TOLERANCE = 3e-4  # times 1 + |value|
BASE = {"Scale": 2.0, "Detail": 0.0, "Roughness": 0.5, "Distortion": 0.0}


def noise_cases(blender):
    cases = []
    for dims in ("1D", "2D", "3D", "4D"):
        for change in ({}, {"Detail": 3.5, "Roughness": 0.6}, {"Distortion": 1.5, "Detail": 1.0}):
            cases.append({"settings": {"noise_dimensions": dims}, "inputs": {**BASE, **change}})
    # Roughness above 1: Blender 5.0 keeps it, 3.x clamps it to 1.
    cases.append({"settings": {"noise_dimensions": "3D"}, "inputs": {**BASE, "Detail": 2.0, "Roughness": 1.4}})
    if blender == "bpy5":  # 4.1+: the fractal types, Lacunarity, Offset, Gain and Normalize
        fractal = {**BASE, "Detail": 2.5, "Roughness": 0.6, "Lacunarity": 2.3, "Offset": 0.4, "Gain": 1.3}
        for kind in ("MULTIFRACTAL", "RIDGED_MULTIFRACTAL", "HYBRID_MULTIFRACTAL", "HETERO_TERRAIN"):
            cases.append({"settings": {"noise_dimensions": "3D", "noise_type": kind}, "inputs": fractal})
        cases.append({"settings": {"noise_dimensions": "4D", "noise_type": "HYBRID_MULTIFRACTAL"},
                      "inputs": {**fractal, "Offset": 0.8, "Distortion": 0.5}})
        cases.append({"settings": {"noise_dimensions": "2D", "noise_type": "FBM", "normalize": False},
                      "inputs": {**BASE, "Detail": 3.0, "Lacunarity": 2.7}})
    return [{"node": "noise", "outputs": ["fac", "color"], **c} for c in cases]


VECTOR_OPS = ["ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT", "PROJECT", "REFLECT",
              "REFRACT", "FACEFORWARD", "DOT_PRODUCT", "DISTANCE", "LENGTH", "SCALE", "NORMALIZE", "ABSOLUTE",
              "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP", "SNAP", "SINE", "COSINE",
              "TANGENT"]


def vector_math_cases(blender):
    ops = VECTOR_OPS + (["POWER", "SIGN"] if blender == "bpy5" else [])  # 3.4 has neither
    inputs = {"Vector_001": (0.3, -1.2, 0.7), "Vector_002": (1.5, 2.0, -0.5), "Scale": 0.8}
    return [{"node": "vector_math", "settings": {"operation": op}, "inputs": inputs,
             "outputs": ["value" if op in ("DOT_PRODUCT", "DISTANCE", "LENGTH") else "vector"]} for op in ops]


def core_values(nodes, points):
    """The compiled graph at the points: the material reads Object coordinates, and W from the UV's u."""
    scene = core.Scene()
    graph = scene.add_graph(nodes)
    scene.add_material("diffuse")
    at = np.zeros((len(points), 8), np.float32)
    at[:, 0] = points[:, 3]
    at[:, 2:5] = points[:, :3]
    return _core.testing.eval_graph(scene, graph, at)


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(7)
    p = rng.uniform(-3.0, 3.0, size=(300, 4)).astype(np.float32)
    p[:20] *= 300.0  # far from the origin (float32 spacing there 1e-4 before the scale)
    return p


@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_noise_and_vector_math_give_blenders_values(blender, points, tmp_path):
    cases = noise_cases(blender) + vector_math_cases(blender)
    spec = tmp_path / "cases.json"
    spec.write_text(json.dumps({"points": points.tolist(), "cases": cases}))
    out = tmp_path / "blender.npz"
    result = BLENDERS[blender]("noise_in_blender.py", spec, out)
    blender_values = np.load(out)
    assert len(result["graphs"]) == sum(len(c["outputs"]) for c in cases)
    failures = []
    for name, nodes in sorted(result["graphs"].items()):
        assert result["notes"][name] == [], (name, result["notes"][name])
        k = int(name.rsplit("_", 1)[1])
        want = blender_values[name]
        got = core_values(nodes, points)
        got = got[:, 0] if want.ndim == 1 else got
        assert np.isfinite(want).all(), name
        excess = np.abs(got - want) / (1.0 + np.abs(want))
        worst = float(np.abs(got - want).max())
        if excess.max() > TOLERANCE:
            failures.append(f"{name} {cases[k]['settings']} {cases[k]['inputs']}: max |diff| {worst:.2e}")
        if cases[k]["node"] == "noise":  # not a constant: the points do sample the pattern
            assert np.ptp(want) > 0.05, name
    assert not failures, "\n".join(failures)
