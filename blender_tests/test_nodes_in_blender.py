"""Blender's Noise, Voronoi, Gradient, Wave, White Noise, Brick and Magic Textures, Math, Mix, Vector Math,
RGB Curves and Float Curve nodes, through the add-on's graph compiler and the core, against Blender's own
evaluation of the same nodes (both Blenders; scripts/nodes_in_blender.py).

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
# Curves: Cycles (and the core) resample Blender's own 256-step curve table at 256 points over the curve's
# x range; on a misaligned grid linear interpolation of a piecewise-linear table errs by up to a quarter
# of the slope change between two of Blender's steps (largest seen: 4.9e-4, the [0.2, 0.8] curve's peak).
# Applying the combined curve after the channels' instead of before moves values by ~0.05.
CURVE_TOLERANCE = 2e-3
# Voronoi: no offset points and no octave products, so closer (largest seen: 5.4e-7 at a distance near 1);
# a wrong hash lane, loop order or search start moves values by ~0.01 to 1.
VORONOI_TOLERANCE = 1e-5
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


VORONOI_FEATURES = ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE", "N_SPHERE_RADIUS")
VORONOI_BASE = {"Scale": 2.0, "Randomness": 0.85, "Smoothness": 0.6, "Exponent": 0.8}


def voronoi_outputs(feature, dims):
    """The outputs a Voronoi node shows for its feature and dimensions."""
    if feature == "DISTANCE_TO_EDGE":
        return ["distance"]
    if feature == "N_SPHERE_RADIUS":
        return ["radius"]
    return ["distance", "color"] + (["position"] if dims != "1D" else []) + (["w"] if dims in ("1D", "4D") else [])


def voronoi_cases(blender):
    def case(dims, feature, metric="EUCLIDEAN", **inputs):
        return {"node": "voronoi", "settings": {"voronoi_dimensions": dims, "feature": feature, "distance": metric},
                "inputs": {**VORONOI_BASE, **inputs}, "outputs": voronoi_outputs(feature, dims)}
    cases = [case(dims, feature) for dims in ("1D", "2D", "3D", "4D") for feature in VORONOI_FEATURES]
    cases += [case("3D", feature, metric) for metric in ("MANHATTAN", "CHEBYCHEV", "MINKOWSKI")
              for feature in ("F1", "SMOOTH_F1")]
    cases += [case("2D", "F2", "MANHATTAN", Randomness=1.0), case("4D", "F2", "MINKOWSKI", Exponent=1.7)]
    if blender == "bpy5":  # Blender 3's geometry nodes compute 4D F1 Minkowski as Euclidean; Cycles does not
        cases.append(case("4D", "F1", "MINKOWSKI", Exponent=1.7))
    # Distances beyond 8 at a third of the points: Blender 3 finds no point that far (its searches start at 8).
    cases.append(case("3D", "F1", "MINKOWSKI", Exponent=0.3))
    if blender == "bpy5":  # 4.0+: octaves, normalised or not
        octaves = {"Detail": 2.5, "Roughness": 0.6, "Lacunarity": 2.2}
        for feature in ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE"):
            cases.append(case("3D", feature, **octaves))
            cases[-1]["settings"]["normalize"] = True
        cases += [case("2D", "F1", "CHEBYCHEV", Detail=1.0, Roughness=0.8, Lacunarity=3.0),
                  case("1D", "DISTANCE_TO_EDGE", **octaves), case("4D", "SMOOTH_F1", **octaves)]
        cases[-1]["settings"]["normalize"] = True
    return cases


def gradient_cases(blender):
    kinds = ("LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "SPHERICAL", "QUADRATIC_SPHERE", "RADIAL")
    return [{"node": "gradient", "settings": {"gradient_type": kind}, "inputs": {}, "outputs": ["fac", "color"]}
            for kind in kinds]


def wave_cases(blender):
    base = {"Scale": 0.7, "Distortion": 0.0, "Detail": 2.0, "Detail Scale": 1.0, "Detail Roughness": 0.5,
            "Phase Offset": 0.3}
    cases = []
    for kind, key, directions in (("BANDS", "bands_direction", ("X", "Y", "Z", "DIAGONAL")),
                                  ("RINGS", "rings_direction", ("X", "Y", "Z", "SPHERICAL"))):
        for direction, profile in zip(directions, ("SIN", "SAW", "TRI", "SIN")):
            cases.append({"settings": {"wave_type": kind, key: direction, "wave_profile": profile}, "inputs": base})
    # Distorted by the fBM noise (3.x clamps its roughness: 1.3 reads as 1 there), fractional detail.
    cases.append({"settings": {"wave_type": "BANDS", "bands_direction": "X", "wave_profile": "SIN"},
                  "inputs": {**base, "Distortion": 4.0, "Detail": 2.5, "Detail Scale": 1.5, "Detail Roughness": 1.3}})
    cases.append({"settings": {"wave_type": "RINGS", "rings_direction": "SPHERICAL", "wave_profile": "TRI"},
                  "inputs": {**base, "Distortion": 2.0, "Detail": 1.0}})
    return [{"node": "wave", "outputs": ["fac", "color"], **c} for c in cases]


MATH_OPS = ["ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "POWER", "LOGARITHM", "SQRT", "INVERSE_SQRT",
            "ABSOLUTE", "EXPONENT", "MINIMUM", "MAXIMUM", "LESS_THAN", "GREATER_THAN", "SIGN", "COMPARE",
            "SMOOTH_MIN", "SMOOTH_MAX", "ROUND", "FLOOR", "CEIL", "TRUNC", "FRACT", "MODULO", "WRAP", "SNAP",
            "PINGPONG", "SINE", "COSINE", "TANGENT", "ARCSINE", "ARCCOSINE", "ARCTANGENT", "ARCTAN2", "SINH", "COSH",
            "TANH", "RADIANS", "DEGREES"]


def math_cases(blender):
    """Every Math operation of W and two constants (4.0+: Floored Modulo)."""
    ops = MATH_OPS + (["FLOORED_MODULO"] if blender == "bpy5" else [])
    return [{"node": "math", "settings": {"operation": op}, "inputs": {"Value_001": 0.7, "Value_002": -0.4},
             "outputs": ["value"]} for op in ops]


MIX_BLENDS = ["MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD", "OVERLAY", "SOFT_LIGHT",
              "LINEAR_LIGHT", "DIFFERENCE", "SUBTRACT", "DIVIDE", "HUE", "SATURATION", "COLOR", "VALUE"]


def mix_cases(blender):
    """Every colour blend of the Mix node: A the points mapped into [0.05, 0.95], B a colour."""
    # 3.4 has no Exclusion, and its geometry nodes' Lighten is Blender Internal's (fac x B where above A),
    # not its Cycles' (A mixed with max(A, B)), which the core follows.
    blends = MIX_BLENDS + ["EXCLUSION"] if blender == "bpy5" else [b for b in MIX_BLENDS if b != "LIGHTEN"]
    return [{"node": "mix", "settings": {"data_type": "RGBA", "blend_type": blend},
             "inputs": {"Factor_Float": 0.7, "B_Color": (0.2, 0.7, 0.4, 1.0)}, "outputs": ["result"]}
            for blend in blends]


def white_noise_cases(blender):
    return [{"node": "white_noise", "settings": {"noise_dimensions": dims}, "inputs": {},
             "outputs": ["value", "color"]} for dims in ("1D", "2D", "3D", "4D")]


def brick_cases(blender):
    base = {"Color1": (0.8, 0.2, 0.1, 1.0), "Color2": (0.3, 0.6, 0.9, 1.0), "Mortar": (0.1, 0.1, 0.1, 1.0),
            "Scale": 1.3, "Mortar Size": 0.05, "Mortar Smooth": 0.0, "Bias": 0.1, "Brick Width": 0.6,
            "Row Height": 0.3}
    # A Mortar Smooth below 1 only in 5.0: 3.4's geometry nodes clamp the mortar's smoothstep, its Cycles
    # does not (core/tests/test_shader_graph.py checks that overshoot).
    smooth = 0.4 if blender == "bpy5" else 1.0
    return [{"node": "brick", "settings": settings, "inputs": {**base, **change}, "outputs": ["color", "fac"]}
            for settings, change in (({}, {}),
                                     ({"offset": 0.3, "offset_frequency": 3, "squash": 0.6, "squash_frequency": 2},
                                      {"Mortar Smooth": smooth, "Bias": -0.3}),
                                     ({"offset_frequency": 1, "squash": 1.5, "squash_frequency": 1},
                                      {"Mortar Size": 0.1, "Mortar Smooth": 1.0}))]


def magic_cases(blender):
    # (Not a deep fold at a strong distortion: at depth 10 and 2.5 each fold multiplies a float32 rounding
    # difference by up to 2.5, 1e4 in all, and Blender's values then differ from any float32 evaluation's.)
    return [{"node": "magic", "settings": {"turbulence_depth": depth}, "inputs": {"Scale": 1.5, "Distortion": d},
             "outputs": ["color", "fac"]} for depth, d in ((0, 1.0), (2, 1.7), (5, 2.0), (10, 1.0), (0, 0.0))]


VECTOR_OPS = ["ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT", "PROJECT", "REFLECT",
              "REFRACT", "FACEFORWARD", "DOT_PRODUCT", "DISTANCE", "LENGTH", "SCALE", "NORMALIZE", "ABSOLUTE",
              "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP", "SNAP", "SINE", "COSINE",
              "TANGENT"]


def vector_math_cases(blender):
    ops = VECTOR_OPS + (["POWER", "SIGN"] if blender == "bpy5" else [])  # 3.4 has neither
    inputs = {"Vector_001": (0.3, -1.2, 0.7), "Vector_002": (1.5, 2.0, -0.5), "Scale": 0.8}
    return [{"node": "vector_math", "settings": {"operation": op}, "inputs": inputs,
             "outputs": ["value" if op in ("DOT_PRODUCT", "DISTANCE", "LENGTH") else "vector"]} for op in ops]


CURVE_SCALE, CURVE_OFFSET = 0.15, 0.5  # the curve nodes read 0.15 * p + 0.5: inside their x range


def curve_cases(blender):
    s_curve = [[0.0, 0.0], [0.4, 0.6], [1.0, 1.0]]
    rgb = [[[0.0, 0.1], [0.5, 0.3], [1.0, 0.9]], [[0.0, 0.0], [1.0, 0.7]], [[0.0, 0.2], [0.3, 0.8], [1.0, 1.0]],
           s_curve]  # R, G, B, then the combined curve applied first
    return [
        {"node": "rgb_curves", "curves": rgb, "inputs": {"Fac": 0.8}, "outputs": ["color"]},
        # Vector Curves: per axis over [-1, 1], no combined curve.
        {"node": "vector_curves", "curves": [[[-1.0, -0.5], [0.0, 0.3], [1.0, 0.8]], [[-1.0, 1.0], [1.0, -1.0]],
                                             [[-1.0, 0.0], [0.5, 0.9], [1.0, 0.2]]],
         "inputs": {"Fac": 0.9}, "outputs": ["vector"], "domain": [-1.0, 1.0]},
        {"node": "float_curve", "curves": [[[0.0, 0.0], [0.25, 0.7], [0.6, 0.2], [1.0, 0.9]]],
         "inputs": {"Factor": 1.0}, "outputs": ["value"]},
        # Points inside [0.2, 0.8] only: the table spans that range, clamped beyond it.
        {"node": "float_curve", "curves": [[[0.2, 0.1], [0.5, 0.8], [0.8, 0.4]]], "extend": "HORIZONTAL",
         "inputs": {"Factor": 0.7}, "outputs": ["value"], "domain": [0.2, 0.8]},
    ]


def blackbody_cases(blender):
    """Blackbody from below 800 K to beyond 12000 K (3.4's geometry nodes have no Blackbody; its Cycles
    has the same fit as 5.0's, and test_lamps_vs_cycles.py renders it there)."""
    return [{"node": "blackbody", "outputs": ["color"]}] if blender == "bpy5" else []


def compared_points(case, points):
    """Where Blender's value is the one Cycles renders. Everywhere but near a curve's ends: beyond an
    extrapolated curve's range Blender extends it by its end handles, Cycles by its table's last two
    entries; and Cycles bakes its table from CurveMapping.evaluate, itself Blender's 256-step table over
    [0, 1], so a curve whose points end inside [0, 1] starts from the value interpolated across its end
    point (measured: Cycles renders 0.1347 below x = 0.2 for the [0.2, 0.8] curve, the core 0.1340,
    geometry nodes the end point's 0.1). There the core follows Cycles (core/tests/test_shader_graph.py)."""
    if case["node"] == "math":  # W of the far points overflows exp, sinh and cosh (in Blender too)
        return np.abs(points[:, 3]) < 20.0
    if case["node"] == "wave":  # far out the phase is ~3000 turns: one float32 step of it moves a triangle 5e-4
        return np.abs(points[:, :3]).max(axis=1) < 100.0
    if case["node"] == "magic":
        # Beyond 2 pi Cycles folds each coordinate with fmodf (the core does too); Blender's geometry nodes
        # fold them otherwise (flipping signs at the far points): compared where no fold happens.
        return np.abs(points[:, :3]).max(axis=1) < 2 * np.pi
    if case["node"] == "mix":  # its A the points mapped as for the curves: those within [0, 1]
        return (np.abs(CURVE_SCALE * points[:, :3] + CURVE_OFFSET - 0.5) <= 0.5).all(axis=1)
    if "curves" not in case:
        return np.ones(len(points), bool)
    mapped = CURVE_SCALE * (points[:, 3:] if case["node"] == "float_curve" else points[:, :3]) + CURVE_OFFSET
    lo, hi = case.get("domain", (0.0, 1.0))
    step = 2.0 / 256 if "domain" in case else 0.0  # Blender's table steps beside the ends
    return ((mapped >= lo + step) & (mapped <= hi - step)).all(axis=1)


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
def test_texture_and_colour_nodes_give_blenders_values(blender, points, tmp_path):
    cases = (noise_cases(blender) + voronoi_cases(blender) + gradient_cases(blender) + wave_cases(blender)
             + math_cases(blender) + mix_cases(blender) + white_noise_cases(blender) + brick_cases(blender)
             + magic_cases(blender) + vector_math_cases(blender) + curve_cases(blender) + blackbody_cases(blender))
    spec = tmp_path / "cases.json"
    spec.write_text(json.dumps({"points": points.tolist(), "cases": cases,
                                "curve_mapping": [CURVE_SCALE, CURVE_OFFSET]}))
    out = tmp_path / "blender.npz"
    result = BLENDERS[blender]("nodes_in_blender.py", spec, out)
    blender_values = np.load(out)
    assert len(result["graphs"]) == sum(len(c["outputs"]) for c in cases)
    failures = []
    for name, nodes in sorted(result["graphs"].items()):
        assert result["notes"][name] == [], (name, result["notes"][name])
        k = int(name.rsplit("_", 1)[1])
        want = blender_values[name]
        got = core_values(nodes, points)
        got = got[:, 0] if want.ndim == 1 else got
        inside = compared_points(cases[k], points)
        got, want = got[inside], want[inside]
        assert np.isfinite(want).all() and inside.sum() > 100, name
        if cases[k]["node"] == "gradient":
            # Blender 3.4's geometry nodes leave the gradient unclamped; its Cycles clamps it to [0, 1]
            # (svm_node_tex_gradient), as 5.0's geometry nodes do too.
            want = np.clip(want, 0.0, 1.0)
        excess = np.abs(got - want) / (1.0 + np.abs(want))
        worst = float(np.abs(got - want).max())
        bound = (CURVE_TOLERANCE if "curves" in cases[k] else VORONOI_TOLERANCE if cases[k]["node"] == "voronoi"
                 else TOLERANCE)
        if excess.max() > bound:
            failures.append(f"{name} {cases[k].get('settings')} {cases[k]['inputs']}: max |diff| {worst:.2e}")
        if cases[k]["node"] not in ("vector_math", "math"):  # not a constant: the points sample the pattern
            assert np.ptp(want) > 0.05, name
    assert not failures, "\n".join(failures)
