"""Shader graphs (core/src/shader_graph.h): the texture and colour nodes between images and BSDF inputs.

Each op is checked against an independent statement of Blender's definition (Python's colorsys for HSV,
numpy rotation matrices for Mapping, np.interp for Color Ramp tables, the formulas of Blender's manual
for the rest) at random points, then the plumbing: a closure's colour and roughness graphs reach the
render, Generated and Object coordinates come from the mesh, and bad graphs are refused with the node
named."""
import colorsys
import math

import numpy as np
import pytest

import adrrs_core as core
from adrrs_core import _core


def graph_values(nodes, points=None, textures=()):
    """The graph's value at points (N, 8: u, v, object xyz, generated xyz), as (N, 3)."""
    scene = core.Scene()
    for t in textures:
        scene.add_texture(t, srgb=False)
    graph = scene.add_graph(nodes)
    scene.add_material("diffuse")
    if points is None:
        points = np.zeros((1, 8), np.float32)
    return _core.testing.eval_graph(scene, graph, np.asarray(points, np.float32))


def const(value):
    return {"op": "constant", "value": value}


@pytest.fixture
def colours(rng):
    return rng.uniform(0.0, 1.2, size=(60, 3))


def test_hsv_round_trip_and_hue_saturation_match_colorsys(colours):
    for c in colours[:, :3].clip(0, 1):
        h, s, v = colorsys.rgb_to_hsv(*c)
        got = graph_values([const(tuple(c)), {"op": "separate", "mode": "h", "inputs": [0]}])[0, 0]
        assert got == pytest.approx(h, abs=1e-5)
        # Hue +0.1, saturation x0.7, value x1.3, factor 0.8 over the colour (Blender's Hue/Saturation node).
        nodes = [const(0.6), const(0.7), const(1.3), const(0.8), const(tuple(c)),
                 {"op": "hue_saturation", "inputs": [0, 1, 2, 3, 4]}]
        expected = np.array(colorsys.hsv_to_rgb((h + 0.1) % 1.0, min(s * 0.7, 1.0), v * 1.3))
        expected = np.maximum(0.8 * expected + 0.2 * c, 0.0)
        np.testing.assert_allclose(graph_values(nodes)[0], expected, atol=2e-5)
        back = graph_values([const(h), const(s), const(v), {"op": "combine", "mode": "hsv", "inputs": [0, 1, 2]}])
        np.testing.assert_allclose(back[0], c, atol=2e-5)


def test_hsl_separates_and_combines_as_colorsys_hls(colours):
    # Python's colorsys.rgb_to_hls is the same definition (its tuple in the order h, l, s).
    for c in colours[:, :3].clip(0, 1):
        h, lightness, s = colorsys.rgb_to_hls(*c)
        for mode, want in (("hsl_h", h), ("hsl_s", s), ("hsl_l", lightness)):
            got = graph_values([const(tuple(c)), {"op": "separate", "mode": mode, "inputs": [0]}])[0, 0]
            assert got == pytest.approx(want, abs=2e-5), (mode, c)
        back = graph_values([const(h), const(s), const(lightness),
                             {"op": "combine", "mode": "hsl", "inputs": [0, 1, 2]}])
        np.testing.assert_allclose(back[0], c, atol=2e-5)
    # Past white the lightness stops at 1 (Blender's), and a grey has no hue or saturation.
    assert graph_values([const((1.5, 1.2, 0.9)), {"op": "separate", "mode": "hsl_l", "inputs": [0]}])[0, 0] == 1.0
    grey = graph_values([const((0.4, 0.4, 0.4)), {"op": "separate", "mode": "hsl_s", "inputs": [0]}])[0, 0]
    assert grey == 0.0


BLENDS = {
    "mix": lambda t, a, b: (1 - t) * a + t * b,
    "add": lambda t, a, b: a + t * b,
    "multiply": lambda t, a, b: a * (1 - t + t * b),
    "subtract": lambda t, a, b: a - t * b,
    "screen": lambda t, a, b: 1 - (1 - t + t * (1 - b)) * (1 - a),
    "divide": lambda t, a, b: np.where(b != 0, (1 - t) * a + t * a / np.where(b != 0, b, 1), a),
    "difference": lambda t, a, b: (1 - t) * a + t * np.abs(a - b),
    "darken": lambda t, a, b: (1 - t) * a + t * np.minimum(a, b),
    "lighten": lambda t, a, b: (1 - t) * a + t * np.maximum(a, b),
    "overlay": lambda t, a, b: np.where(a < 0.5, a * (1 - t + 2 * t * b), 1 - (1 - t + 2 * t * (1 - b)) * (1 - a)),
    "exclusion": lambda t, a, b: np.maximum((1 - t) * a + t * (a + b - 2 * a * b), 0),
    "dodge": lambda t, a, b: np.array([x if x == 0 else 1.0 if 1 - t * y <= 0 else min(x / (1 - t * y), 1.0)
                                       for x, y in zip(a, b)]),
    "burn": lambda t, a, b: np.array([0.0 if 1 - t + t * y <= 0 else min(max(1 - (1 - x) / (1 - t + t * y), 0.0), 1.0)
                                      for x, y in zip(a, b)]),
    "hue": lambda t, a, b: hsv_blend(t, a, b, hue=True),
    "color": lambda t, a, b: hsv_blend(t, a, b, hue=True, saturation=True),
    "saturation": lambda t, a, b: a if colorsys.rgb_to_hsv(*a)[1] == 0 else np.array(colorsys.hsv_to_rgb(
        colorsys.rgb_to_hsv(*a)[0], (1 - t) * colorsys.rgb_to_hsv(*a)[1] + t * colorsys.rgb_to_hsv(*b)[1],
        colorsys.rgb_to_hsv(*a)[2])),
    "value": lambda t, a, b: np.array(colorsys.hsv_to_rgb(*colorsys.rgb_to_hsv(*a)[:2],
                                                          (1 - t) * max(a) + t * max(b))),
    "soft_light": lambda t, a, b: (1 - t) * a + t * ((1 - a) * b * a + a * (1 - (1 - b) * (1 - a))),
    "linear_light": lambda t, a, b: a + t * (2 * b - 1),
}


def hsv_blend(t, a, b, hue=False, saturation=False):
    """Blender's Hue and Color blends: a with b's hue (and saturation) where b has a hue, mixed by t."""
    hb, sb, _ = colorsys.rgb_to_hsv(*b)
    if sb == 0:
        return a
    h, s, v = colorsys.rgb_to_hsv(*a)
    target = np.array(colorsys.hsv_to_rgb(hb if hue else h, sb if saturation else s, v))
    return (1 - t) * a + t * target


@pytest.mark.parametrize("blend", sorted(BLENDS))
def test_mix_blend_modes(rng, blend):
    for _ in range(10):
        a, b = rng.uniform(0, 1.5, 3), rng.uniform(0, 1.5, 3)
        t = rng.uniform(-0.3, 1.3)
        for clamp_factor, clamp in ((False, False), (True, True)):
            node = {"op": "mix", "mode": blend, "inputs": [0, 1, 2], "clamp": clamp, "clamp_factor": clamp_factor}
            got = graph_values([const(t), const(tuple(a)), const(tuple(b)), node])[0]
            tt = min(max(t, 0.0), 1.0) if clamp_factor else t
            expected = BLENDS[blend](tt, a, b)
            if clamp:
                expected = np.clip(expected, 0, 1)
            np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5, err_msg=f"{blend} t={t}")


MATHS = {
    "add": lambda a, b, c: a + b, "subtract": lambda a, b, c: a - b, "multiply": lambda a, b, c: a * b,
    "divide": lambda a, b, c: a / b if b != 0 else 0.0, "multiply_add": lambda a, b, c: a * b + c,
    "power": lambda a, b, c: 0.0 if a < 0 and b != int(b) else a ** b,
    "logarithm": lambda a, b, c: math.log(a) / math.log(b) if a > 0 and b > 0 and b != 1 else 0.0,
    "sqrt": lambda a, b, c: math.sqrt(max(a, 0.0)), "absolute": lambda a, b, c: abs(a),
    "minimum": lambda a, b, c: min(a, b), "maximum": lambda a, b, c: max(a, b),
    "less_than": lambda a, b, c: float(a < b), "greater_than": lambda a, b, c: float(a > b),
    "sign": lambda a, b, c: float(np.sign(a)), "round": lambda a, b, c: math.floor(a + 0.5),
    "floor": lambda a, b, c: math.floor(a), "ceil": lambda a, b, c: math.ceil(a),
    "fraction": lambda a, b, c: a - math.floor(a), "modulo": lambda a, b, c: math.fmod(a, b) if b != 0 else 0.0,
    "sine": lambda a, b, c: math.sin(a), "cosine": lambda a, b, c: math.cos(a),
    "snap": lambda a, b, c: math.floor(a / b) * b if b != 0 else 0.0,
    "inverse_sqrt": lambda a, b, c: 1.0 / math.sqrt(a) if a > 0 else 0.0,
    "radians": lambda a, b, c: math.radians(a), "degrees": lambda a, b, c: math.degrees(a),
    "floored_modulo": lambda a, b, c: a - math.floor(a / b) * b if b != 0 else 0.0,
    "trunc": lambda a, b, c: float(math.trunc(a)),
    "wrap": lambda a, b, c: a - (b - c) * math.floor((a - c) / (b - c)) if b != c else c,
    "pingpong": lambda a, b, c: abs(((a - b) / (2 * b)) % 1.0 * 2 * b - b) if b != 0 else 0.0,
    "tangent": lambda a, b, c: math.tan(a), "sinh": lambda a, b, c: math.sinh(a),
    "cosh": lambda a, b, c: math.cosh(a), "tanh": lambda a, b, c: math.tanh(a),
    "arcsine": lambda a, b, c: math.asin(min(max(a, -1.0), 1.0)),
    "arccosine": lambda a, b, c: math.acos(min(max(a, -1.0), 1.0)),
    "arctangent": lambda a, b, c: math.atan(a),
    "arctan2": lambda a, b, c: math.atan2(a, b) if (a, b) != (0.0, 0.0) else 0.0,
    "exponent": lambda a, b, c: math.exp(a),
    "compare": lambda a, b, c: float(abs(a - b) <= max(c, 1.1920929e-07)),
    "smooth_min": lambda a, b, c: min(a, b) - (max(c - abs(a - b), 0) / c) ** 3 * c / 6 if c != 0 else min(a, b),
    "smooth_max": lambda a, b, c: max(a, b) + (max(c - abs(a - b), 0) / c) ** 3 * c / 6 if c != 0 else max(a, b),
}


@pytest.mark.parametrize("op", sorted(MATHS))
def test_math_operations(rng, op):
    cases = [(-2.5, 2.0, 0.5), (3.0, -1.5, 1.0), (0.7, 0.0, -2.0), (-1.0, 0.5, 0.0), (2.0, 3.0, 4.0)]
    cases += [tuple(rng.uniform(-3, 3, 3)) for _ in range(10)]
    for a, b, c in cases:
        for clamp in (False, True):
            node = {"op": "math", "mode": op, "inputs": [0, 1, 2], "clamp": clamp}
            got = graph_values([const(a), const(b), const(c), node])[0]
            expected = MATHS[op](a, b, c)
            if clamp:
                expected = min(max(expected, 0.0), 1.0)
            np.testing.assert_allclose(got, [expected] * 3, rtol=1e-5, atol=1e-5, err_msg=f"{op}{(a, b, c)}")


def test_invert_gamma_bright_contrast_luminance(colours):
    for c in colours:
        got = graph_values([const(0.7), const(tuple(c)), {"op": "invert", "inputs": [0, 1]}])[0]
        np.testing.assert_allclose(got, 0.3 * c + 0.7 * (1 - c), atol=1e-6)
        got = graph_values([const(tuple(c)), const(2.2), {"op": "gamma", "inputs": [0, 1]}])[0]
        np.testing.assert_allclose(got, np.where(c > 0, c ** 2.2, c), rtol=1e-5)
        got = graph_values([const(tuple(c)), const(0.1), const(0.4), {"op": "bright_contrast", "inputs": [0, 1, 2]}])
        np.testing.assert_allclose(got[0], np.maximum(1.4 * c + 0.1 - 0.2, 0.0), atol=1e-6)
        got = graph_values([const(tuple(c)), {"op": "luminance", "inputs": [0]}])[0]
        np.testing.assert_allclose(got, [0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]] * 3, rtol=1e-5)
        got = graph_values([const(tuple(c)), {"op": "average", "inputs": [0]}])[0]
        np.testing.assert_allclose(got, [c.mean()] * 3, rtol=1e-5)


@pytest.mark.parametrize("mode", ["linear", "stepped", "smoothstep", "smootherstep"])
def test_map_range(mode):
    def smooth(x):
        return x * x * (3 - 2 * x)

    def smoother(x):
        return x * x * x * (x * (x * 6 - 15) + 10)

    for value in np.linspace(-0.5, 1.5, 21) + 0.013:  # off the steps' edges (float32 vs double)
        for fmin, fmax, tmin, tmax in ((0.0, 1.0, 2.0, 5.0), (1.0, 0.2, -1.0, 1.0), (0.5, 0.5, 0.0, 1.0)):
            for clamp in (False, True):
                node = {"op": "map_range", "mode": mode, "inputs": [0, 1, 2, 3, 4, 5], "clamp": clamp}
                got = graph_values([const(value), const(fmin), const(fmax), const(tmin), const(tmax), const(4.0),
                                    node])[0, 0]
                if fmax == fmin:
                    expected = 0.0
                else:
                    f = (value - fmin) / (fmax - fmin)
                    lo, hi = min(fmin, fmax), max(fmin, fmax)
                    x = min(max((value - lo) / (hi - lo), 0.0), 1.0)
                    if mode == "stepped":
                        f = math.floor(f * 5.0) / 4.0
                    elif mode in ("smoothstep", "smootherstep"):
                        s = smooth(x) if mode == "smoothstep" else smoother(x)
                        f = 1 - s if fmin > fmax else s
                    expected = tmin + f * (tmax - tmin)
                if clamp:
                    expected = min(max(expected, min(tmin, tmax)), max(tmin, tmax))
                assert got == pytest.approx(expected, abs=2e-5), (mode, value, fmin, fmax, clamp)


def test_color_ramp_table(rng):
    table = rng.uniform(0, 1, size=(256, 3))
    for f in list(np.linspace(-0.2, 1.2, 57)) + list(rng.uniform(0, 1, 20)):
        x = np.float32(np.clip(f, 0, 1)) * np.float32(255)  # as the core computes it (an integer edge may round)
        linear = graph_values([const(f), {"op": "ramp", "mode": "linear", "inputs": [0],
                                          "table": table.ravel().tolist()}])[0]
        np.testing.assert_allclose(linear, [np.interp(x, np.arange(256), table[:, k]) for k in range(3)], atol=1e-5)
        constant = graph_values([const(f), {"op": "ramp", "mode": "constant", "inputs": [0],
                                            "table": table.ravel().tolist()}])[0]
        np.testing.assert_allclose(constant, table[int(x)], atol=1e-6)


def rotation(euler):
    x, y, z = euler
    rx = np.array([[1, 0, 0], [0, math.cos(x), -math.sin(x)], [0, math.sin(x), math.cos(x)]])
    ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    rz = np.array([[math.cos(z), -math.sin(z), 0], [math.sin(z), math.cos(z), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_mapping_types(rng):
    for _ in range(20):
        v, loc, rot, scale = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3), rng.uniform(0.3, 2, 3)
        r = rotation(rot)
        expected = {"point": r @ (v * scale) + loc, "texture": (r.T @ (v - loc)) / scale, "vector": r @ (v * scale)}
        n = r @ (v / scale)
        expected["normal"] = n / np.linalg.norm(n)
        for kind, want in expected.items():
            nodes = [const(tuple(v)), const(tuple(loc)), const(tuple(rot)), const(tuple(scale)),
                     {"op": "mapping", "mode": kind, "inputs": [0, 1, 2, 3]}]
            np.testing.assert_allclose(graph_values(nodes)[0], want, atol=2e-5, err_msg=kind)


def test_checker_and_coordinates():
    points = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.25, 0.75, 0.1],
                       [0.7, 0.6, -0.3, 1.4, 2.5, 0.6, 0.2, 0.9]], np.float32)
    for mode, cols in (("uv", [0, 1]), ("object", [2, 3, 4]), ("generated", [5, 6, 7])):
        got = graph_values([{"op": "coordinates", "mode": mode}], points)
        np.testing.assert_allclose(got[:, :len(cols)], points[:, cols], atol=1e-7)
        if mode == "uv":
            assert (got[:, 2] == 0).all()
    # Checker of Generated at scale 4: cells of 1/4; colour 1 where the cell indices' parities agree
    # as Blender's ((x even == y even) == z odd).
    rng = np.random.default_rng(3)
    pts = np.zeros((400, 8), np.float32)
    pts[:, 5:8] = rng.uniform(0, 1, (400, 3))
    nodes = [{"op": "coordinates", "mode": "generated"}, const((1.0, 0.0, 0.0)), const((0.0, 0.0, 1.0)), const(4.0),
             {"op": "checker", "mode": "fac", "inputs": [0, 1, 2, 3]}]
    fac = graph_values(nodes, pts)[:, 0]
    cells = np.floor((pts[:, 5:8].astype(np.float64) * 4 + 1e-6) * 0.999999).astype(int) % 2
    expected = ((cells[:, 0] == cells[:, 1]) == (cells[:, 2] == 1)).astype(float)
    np.testing.assert_array_equal(fac, expected)
    nodes[-1] = {"op": "checker", "mode": "color", "inputs": [0, 1, 2, 3]}
    colour = graph_values(nodes, pts)
    np.testing.assert_array_equal(colour[:, 0], expected)
    np.testing.assert_array_equal(colour[:, 2], 1 - expected)


def test_image_read_at_mapped_coordinates():
    # A 2x1 float texture: left texel red, right texel green; Closest; read at u mirrored by a mapping.
    texels = np.array([[[1, 0, 0], [0, 1, 0]]], np.float32)
    scene = core.Scene()
    tex = scene.add_texture(texels, srgb=False, filter="closest")
    graph = scene.add_graph([{"op": "coordinates", "mode": "uv"}, const((1.0, 0.0, 0.0)), const((0.0, 0.0, 0.0)),
                             const((-1.0, 1.0, 1.0)), {"op": "mapping", "mode": "point", "inputs": [0, 1, 2, 3]},
                             {"op": "image", "texture": tex, "inputs": [4]}])
    scene.add_material("diffuse")
    pts = np.zeros((2, 8), np.float32)
    pts[:, 0] = (0.2, 0.8)  # mirrored to 0.8 and 0.2
    np.testing.assert_array_equal(_core.testing.eval_graph(scene, graph, pts), [[0, 1, 0], [1, 0, 0]])


def test_bad_graphs_are_refused_with_the_node_named():
    scene = core.Scene()
    with pytest.raises(ValueError, match="node 1: input 0 must be an earlier node"):
        scene.add_graph([const(1.0), {"op": "invert", "inputs": [1, 0]}])
    with pytest.raises(ValueError, match="node 1: texture 0 but the scene has 0"):
        scene.add_graph([const(0.5), {"op": "image", "texture": 0, "inputs": [0]}])
    with pytest.raises(ValueError, match="node 1: its table has 3 values, 768 expected"):
        scene.add_graph([const(0.5), {"op": "ramp", "inputs": [0], "table": [0.0, 0.0, 0.0]}])
    with pytest.raises(ValueError, match="unknown value 'overlayy'"):
        scene.add_graph([const(0.5), const(0.5), const(0.5), {"op": "mix", "mode": "overlayy", "inputs": [0, 1, 2]}])
    with pytest.raises(ValueError, match="unknown node parameter"):
        scene.add_graph([{"op": "constant", "value": 1.0, "colour": 2}])
    with pytest.raises(ValueError, match="at least one node"):
        scene.add_graph([])
    nine = [const(1.0)] * 9
    with pytest.raises(ValueError, match="node 9: a texture of 1 to 4 dimensions, got 5"):
        scene.add_graph(nine + [{"op": "noise", "mode": "fbm", "dimensions": 5, "inputs": list(range(9))}])
    with pytest.raises(ValueError, match="node 9: input 8 must be an earlier node, got -1"):
        scene.add_graph(nine + [{"op": "noise", "mode": "fbm", "inputs": list(range(8))}])
    with pytest.raises(ValueError, match="at most 10 inputs"):
        scene.add_graph(nine + [{"op": "noise", "mode": "fbm", "inputs": list(range(11))}])
    with pytest.raises(ValueError, match="this op has one output"):
        scene.add_graph([const(1.0), {"op": "invert", "inputs": [0, 0], "output": "value"}])
    with pytest.raises(ValueError, match="unknown value 'voronoi'"):
        scene.add_graph(nine + [{"op": "noise", "mode": "voronoi", "inputs": list(range(9))}])
    with pytest.raises(ValueError, match="node 9: a texture of 1 to 4 dimensions, got 0"):
        scene.add_graph(nine + [{"op": "voronoi", "mode": "f1", "dimensions": 0, "inputs": list(range(9))}])
    with pytest.raises(ValueError, match="unknown value 'euclidian'"):
        scene.add_graph(nine + [{"op": "voronoi", "mode": "f1", "metric": "euclidian", "inputs": list(range(9))}])
    with pytest.raises(ValueError, match="unknown value 'blender6'"):
        scene.add_graph(nine + [{"op": "voronoi", "mode": "f1", "generation": "blender6", "inputs": list(range(9))}])
    with pytest.raises(ValueError, match="unknown value 'fac'"):
        scene.add_graph(nine + [{"op": "voronoi", "mode": "f2", "output": "fac", "inputs": list(range(9))}])
    scene.add_material("surface", closures=[{"type": "diffuse", "color_graph": 3}])
    with pytest.raises(ValueError, match="shader graph 3 but the scene has 0 graphs"):
        scene.commit()


def noise_graph(dims, inputs, mode="fbm", output="fac", **extra):
    """A Noise node of the Object coordinates and W = u, its other inputs constants (Blender's names)."""
    values = {"Scale": 5.0, "Detail": 2.0, "Roughness": 0.5, "Lacunarity": 2.0, "Offset": 0.0, "Gain": 1.0,
              "Distortion": 0.0, **inputs}
    nodes = [{"op": "coordinates", "mode": "object"}, {"op": "coordinates", "mode": "uv"},
             {"op": "separate", "mode": "r", "inputs": [1]}]
    nodes += [const(float(values[k])) for k in ("Scale", "Detail", "Roughness", "Lacunarity", "Offset", "Gain",
                                                "Distortion")]
    return nodes + [{"op": "noise", "mode": mode, "dimensions": dims, "output": output,
                     "inputs": [0, 2, 3, 4, 5, 6, 7, 8, 9], **extra}]


@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_noise_is_a_smooth_pattern_in_zero_one(dims, rng):
    """fBM with Normalize stays in [0, 1] around 0.5, moves continuously (no cell seams: a step of 1e-3
    changes it by at most the gradient bound x step), and depends on exactly its dimensions' coordinates.
    Its exact values are Blender's: blender_tests/test_nodes_in_blender.py."""
    pts = np.zeros((4000, 8), np.float32)
    pts[:, 0] = rng.uniform(-4, 4, 4000)  # W
    pts[:, 2:5] = rng.uniform(-4, 4, (4000, 3))
    nodes = noise_graph(dims, {"Scale": 1.0, "Detail": 3.0, "Distortion": 0.0})
    value = graph_values(nodes, pts)[:, 0]
    assert 0.0 <= value.min() and value.max() <= 1.0 and abs(value.mean() - 0.5) < 0.05 and value.std() > 0.03
    nudged = pts.copy()
    nudged[:, [0, 2, 3, 4]] += 1e-3
    assert np.abs(graph_values(nodes, nudged)[:, 0] - value).max() < 0.05
    used = {1: [0], 2: [2, 3], 3: [2, 3, 4], 4: [2, 3, 4, 0]}[dims]
    for column in (0, 2, 3, 4):
        moved = pts.copy()
        moved[:, column] += 0.37
        changed = np.abs(graph_values(nodes, moved)[:, 0] - value).max() > 1e-3
        assert changed == (column in used), (dims, column)


def test_noise_colour_channels_differ_and_its_first_is_the_factor(rng):
    pts = np.zeros((500, 8), np.float32)
    pts[:, 2:5] = rng.uniform(-2, 2, (500, 3))
    fac = graph_values(noise_graph(3, {}), pts)[:, 0]
    colour = graph_values(noise_graph(3, {}, output="color"), pts)
    np.testing.assert_array_equal(colour[:, 0], fac)
    assert np.abs(colour[:, 1] - colour[:, 0]).mean() > 0.05 and np.abs(colour[:, 2] - colour[:, 1]).mean() > 0.05


def test_noise_takes_any_input_without_failing(rng):
    """Values Blender's sliders allow, and beyond: no NaN, no hang (Detail is clamped to 15 octaves)."""
    pts = np.zeros((50, 8), np.float32)
    pts[:, 2:5] = rng.uniform(-1e7, 1e7, (50, 3))
    for mode in ("fbm", "multifractal", "ridged_multifractal", "hybrid_multifractal", "hetero_terrain"):
        for inputs in ({"Detail": 1e9, "Roughness": 0.9}, {"Detail": -3.0, "Scale": -2.0}, {"Lacunarity": 0.0},
                       {"Distortion": 1e6, "Roughness": -1.0}, {"Scale": 1e30}):
            value = graph_values(noise_graph(4, inputs, mode=mode), pts)
            assert np.isfinite(value).all(), (mode, inputs)


def voronoi_graph(feature, inputs, dims=3, output="distance", **extra):
    """A Voronoi node of the Object coordinates and W = u, its other inputs constants (Blender's names)."""
    values = {"Scale": 1.0, "Detail": 0.0, "Roughness": 0.5, "Lacunarity": 2.0, "Smoothness": 1.0, "Exponent": 0.5,
              "Randomness": 1.0, **inputs}
    nodes = [{"op": "coordinates", "mode": "object"}, {"op": "coordinates", "mode": "uv"},
             {"op": "separate", "mode": "r", "inputs": [1]}]
    nodes += [const(float(values[k])) for k in ("Scale", "Detail", "Roughness", "Lacunarity", "Smoothness",
                                                "Exponent", "Randomness")]
    return nodes + [{"op": "voronoi", "mode": feature, "dimensions": dims, "output": output,
                     "inputs": [0, 2, 3, 4, 5, 6, 7, 8, 9], **extra}]


@pytest.mark.parametrize("generation", ["blender3", "blender4", "blender5"])
def test_voronoi_of_a_regular_lattice_has_closed_forms(generation, rng):
    """At Randomness 0 every cell's point is its corner, so the points are the integer lattice and each
    feature has a closed form in d = q - round(q) (q the scaled point): F1 |d| (Manhattan sum |d_k|,
    Chebychev max |d_k|), F2 the lattice point one step along the axis of largest |d_k|, Position
    round(q) / Scale, Distance to Edge 0.5 - max |d_k|, N-Sphere Radius 0.5. The hashes only pick colours
    there: Blender's own values are blender_tests/test_nodes_in_blender.py's."""
    pts = np.zeros((400, 8), np.float32)
    pts[:, 2:5] = rng.uniform(-5, 5, (400, 3))
    scale = 1.7
    q = pts[:, 2:5].astype(np.float64) * scale
    d = np.abs(q - np.round(q))
    lattice = {"Randomness": 0.0, "Scale": scale}

    def at(feature, output="distance", **extra):
        values = graph_values(voronoi_graph(feature, lattice, output=output, generation=generation, **extra), pts)
        return values if output in ("color", "position") else values[:, 0]

    tol = 2e-5 * scale * 5
    np.testing.assert_allclose(at("f1"), np.linalg.norm(d, axis=1), atol=tol)
    np.testing.assert_allclose(at("f1", metric="manhattan"), d.sum(axis=1), atol=tol)
    np.testing.assert_allclose(at("f1", metric="chebychev"), d.max(axis=1), atol=tol)
    np.testing.assert_allclose(at("f1", "position"), np.round(q) / scale, atol=tol)
    largest = d.max(axis=1)
    f2 = np.sqrt((d ** 2).sum(axis=1) - largest ** 2 + (1 - largest) ** 2)
    np.testing.assert_allclose(at("f2"), f2, atol=tol)
    np.testing.assert_allclose(at("distance_to_edge"), 0.5 - largest, atol=tol)
    np.testing.assert_allclose(at("n_sphere_radius", "radius"), 0.5, atol=tol)
    colour = at("f1", "color")
    assert colour.min() >= 0.0 and colour.max() <= 1.0 and colour.std(axis=0).min() > 0.2  # a colour per cell


def test_voronoi_generations_draw_different_patterns_from_the_same_rule(rng):
    """Blender 5 hashes the cells differently (2D to 4D), Blender 4 only adds octaves to Blender 3: with
    one octave, 3 and 4 agree exactly, 5 differs; in 1D all three hash alike."""
    pts = np.zeros((300, 8), np.float32)
    pts[:, 0] = rng.uniform(-5, 5, 300)
    pts[:, 2:5] = rng.uniform(-5, 5, (300, 3))
    for dims in (1, 2, 3, 4):
        v = {g: graph_values(voronoi_graph("f1", {}, dims=dims, generation=g), pts)[:, 0]
             for g in ("blender3", "blender4", "blender5")}
        np.testing.assert_array_equal(v["blender3"], v["blender4"])
        assert (np.abs(v["blender5"] - v["blender4"]).max() < 1e-6) == (dims == 1), dims
    octaves = {"Detail": 2.0}
    assert np.abs(graph_values(voronoi_graph("f1", octaves, generation="blender4"), pts) -
                  graph_values(voronoi_graph("f1", octaves, generation="blender3"), pts)).max() > 0.05


def test_voronoi_takes_any_input_without_failing(rng):
    """Values Blender's sliders allow, and beyond: no NaN where Blender has a number, no hang (Detail is
    clamped to 15 octaves), no undefined behaviour when a cell's coordinates overflow an int (the
    sanitizer build runs this). Not Lacunarity 0: it divides the octaves by a zero scale, in Blender too,
    whose result is then NaN (which a BSDF input reads as 0)."""
    pts = np.zeros((30, 8), np.float32)
    pts[:, 0] = rng.uniform(-1e7, 1e7, 30)
    pts[:, 2:5] = rng.uniform(-1e7, 1e7, (30, 3))
    for generation in ("blender3", "blender5"):
        for feature in ("f1", "f2", "smooth_f1", "distance_to_edge", "n_sphere_radius"):
            for inputs in ({"Detail": 1e9, "Roughness": 0.9, "Lacunarity": 9.0}, {"Scale": -2.0, "Randomness": 7.0},
                           {"Scale": 1e30}, {"Smoothness": -1.0, "Randomness": -1.0},
                           {"Lacunarity": 0.01, "Detail": 15}):
                for output in ("distance", "color", "position", "w", "radius"):
                    value = graph_values(voronoi_graph(feature, inputs, dims=4, output=output, generation=generation,
                                                       normalize=True), pts)
                    assert np.isfinite(value).all(), (generation, feature, inputs, output)


def test_white_noise_hashes_exactly_its_dimensions_coordinates(rng):
    """A value in [0, 1] per point, depending on exactly its dimensions' coordinates (bit for bit: the
    next float changes it), the colour's first channel the value. Blender's own values:
    blender_tests/test_nodes_in_blender.py."""
    pts = np.zeros((300, 8), np.float32)
    pts[:, 0] = rng.uniform(-4, 4, 300)
    pts[:, 2:5] = rng.uniform(-4, 4, (300, 3))
    for dims, used in ((1, [0]), (2, [2, 3]), (3, [2, 3, 4]), (4, [2, 3, 4, 0])):
        nodes = [{"op": "coordinates", "mode": "object"}, {"op": "coordinates", "mode": "uv"},
                 {"op": "separate", "mode": "r", "inputs": [1]},
                 {"op": "white_noise", "dimensions": dims, "output": "value", "inputs": [0, 2]}]
        value = graph_values(nodes, pts)[:, 0]
        assert value.min() >= 0.0 and value.max() <= 1.0 and 0.4 < value.mean() < 0.6
        colour = graph_values(nodes[:-1] + [{**nodes[-1], "output": "color"}], pts)
        np.testing.assert_array_equal(colour[:, 0], value)
        for column in (0, 2, 3, 4):
            moved = pts.copy()
            moved[:, column] = np.nextafter(moved[:, column], np.float32(np.inf))
            assert (np.abs(graph_values(nodes, moved)[:, 0] - value).max() > 0.01) == (column in used), (dims, column)


def brick_graph(**extra):
    """A Brick Texture of the object coordinates: bricks 0.5 x 0.25, mortar 0.05 (Blender's defaults but the
    mortar), Color1 red, Color2 blue, the mortar black."""
    inputs = [{"op": "coordinates", "mode": "object"}, const((1.0, 0.0, 0.0)), const((0.0, 0.0, 1.0)),
              const((0.0, 0.0, 0.0)), const(1.0), const(0.05), const(extra.pop("smooth", 0.0)), const(0.0),
              const(0.5), const(0.25)]
    return inputs + [{"op": "brick", "inputs": list(range(10)), **extra}]


def test_brick_rows_mortar_and_blender_3s_smoothstep():
    """Row 0 is offset by half a brick (Offset 0.5 every 2nd row), row 1 not; the mortar is 1 within
    0.05 of a brick's edge, 0 inside; Blender 3's unclamped smoothstep overshoots where Mortar Smooth < 1
    (at the mortar line, 1 - 0 / 0.05 = 1 over 0.4: 3 x 2.5^2 - 2 x 2.5^3 = -12.5), Blender 5's clamps."""
    pts = np.zeros((4, 8), np.float32)
    pts[:, 2:4] = [[0.1, 0.125], [0.26, 0.125], [0.3, 0.375], [0.5, 0.375]]  # x, y
    fac = graph_values(brick_graph(output="fac"), pts)[:, 0]
    # Row 0 (offset 0.25): x + 0.25 = 0.35 inside, 0.51 beside the joint at 0.5; row 1: 0.3 inside, 0.5 on it.
    np.testing.assert_array_equal(fac, [0.0, 1.0, 0.0, 1.0])
    colour = graph_values(brick_graph(output="color"), pts)
    assert np.all(colour[[1, 3]] == 0.0) and np.all(colour[[0, 2], 1] == 0.0)  # mortar black; bricks red to blue
    np.testing.assert_allclose(colour[[0, 2]].sum(axis=1), 1.0, rtol=1e-6)
    line = np.zeros((1, 8), np.float32)
    line[0, 2:4] = [0.5, 0.375]  # on a vertical joint of row 1
    for generation, want in (("blender3", -12.5), ("blender5", 1.0)):
        got = graph_values(brick_graph(output="fac", smooth=0.4, generation=generation), line)[0, 0]
        assert got == pytest.approx(want, abs=1e-4), generation


VECTOR_MATH = {  # numpy statements of Blender's Vector Math (a, b, c vectors, s the Scale)
    "add": lambda a, b, c, s: a + b, "cross_product": lambda a, b, c, s: np.cross(a, b),
    "project": lambda a, b, c, s: b * (a @ b) / (b @ b),
    "reflect": lambda a, b, c, s: a - 2 * (a @ (b / np.linalg.norm(b))) * (b / np.linalg.norm(b)),
    "faceforward": lambda a, b, c, s: a if c @ b < 0 else -a, "scale": lambda a, b, c, s: a * s,
    "wrap": lambda a, b, c, s: a - (b - c) * np.floor((a - c) / (b - c)),
    "snap": lambda a, b, c, s: np.floor(a / b) * b,
    "modulo": lambda a, b, c, s: np.fmod(a, b), "multiply_add": lambda a, b, c, s: a * b + c,
}


def test_vector_math_matches_its_definitions(rng):
    for _ in range(20):
        a, b, c = rng.uniform(-2, 2, (3, 3))
        s = float(rng.uniform(-2, 2))
        for op, f in VECTOR_MATH.items():
            nodes = [const(tuple(a)), const(tuple(b)), const(tuple(c)), const(s),
                     {"op": "vector_math", "mode": op, "inputs": [0, 1, 2, 3]}]
            np.testing.assert_allclose(graph_values(nodes)[0], f(a, b, c, s), rtol=1e-4, atol=1e-4, err_msg=op)
        values = {"dot_product": a @ b, "distance": np.linalg.norm(a - b), "length": np.linalg.norm(a)}
        for op, expected in values.items():
            nodes = [const(tuple(a)), const(tuple(b)), const(tuple(c)), const(s),
                     {"op": "vector_math", "mode": op, "inputs": [0, 1, 2, 3], "output": "value"}]
            np.testing.assert_allclose(graph_values(nodes)[0], [expected] * 3, rtol=1e-5, atol=1e-5, err_msg=op)
            nodes[-1]["output"] = "vector"
            np.testing.assert_array_equal(graph_values(nodes)[0], [0, 0, 0])


def test_curves_read_their_table_over_its_domain_and_extend_it_as_cycles_does():
    """A curve table spans [lo, hi]; beyond it the end value (Extend Horizontal) or the line through the
    last two entries (Extrapolated, Cycles' rule), and the factor mixes the curve with its input."""
    x = np.linspace(0.0, 1.0, 256)
    rgb = np.stack([x ** 2, np.sqrt(x), 1.0 - x], axis=1)
    lo, hi = -1.0, 3.0
    def curve(colour, fac=1.0, extrapolate=False, mode="rgb"):
        nodes = [const(fac), const(colour), {"op": "curves", "mode": mode, "inputs": [0, 1], "domain": (lo, hi),
                                             "extrapolate": extrapolate, "table": rgb.ravel().tolist()}]
        return graph_values(nodes)[0]
    at = lambda v, k: np.interp((v - lo) / (hi - lo), x, rgb[:, k])  # noqa: E731
    c = (0.3, 1.7, 2.9)
    np.testing.assert_allclose(curve(c), [at(c[k], k) for k in range(3)], atol=1e-6)
    np.testing.assert_allclose(curve(c, fac=0.25), [0.75 * c[k] + 0.25 * at(c[k], k) for k in range(3)], atol=1e-6)
    below, above = (-3.0, -2.0, 5.0), (4.0, 7.0, -1.5)
    np.testing.assert_allclose(curve(below), [rgb[0, 0], rgb[0, 1], rgb[-1, 2]], atol=1e-6)
    slope_lo = (rgb[0] - rgb[1]) * 255  # per unit of the table's [0, 1]
    slope_hi = (rgb[-1] - rgb[-2]) * 255
    t = lambda v: (v - lo) / (hi - lo)  # noqa: E731
    expected = [rgb[0, 0] + slope_lo[0] * -t(-3.0), rgb[0, 1] + slope_lo[1] * -t(-2.0),
                rgb[-1, 2] + slope_hi[2] * (t(5.0) - 1)]
    np.testing.assert_allclose(curve(below, extrapolate=True), expected, rtol=1e-5, atol=1e-5)
    expected = [rgb[-1, 0] + slope_hi[0] * (t(4.0) - 1), rgb[-1, 1] + slope_hi[1] * (t(7.0) - 1),
                rgb[0, 2] + slope_lo[2] * -t(-1.5)]
    np.testing.assert_allclose(curve(above, extrapolate=True), expected, rtol=1e-5, atol=1e-5)
    # Float Curve: the red column for the value in all three channels.
    np.testing.assert_allclose(curve((1.2, 9.0, 9.0), mode="float"), [at(1.2, 0)] * 3, atol=1e-6)
    with pytest.raises(ValueError, match="domain must be finite and increasing"):
        core.Scene().add_graph([const(1.0), const(1.0), {"op": "curves", "inputs": [0, 1], "domain": (1.0, 1.0),
                                                         "table": rgb.ravel().tolist()}])


def quad_scene(closure, graph_nodes, attributes=None):
    """A unit quad (UVs 0..1) facing a camera looking straight down, under a uniform white world;
    attributes: add_mesh's, for its two triangles."""
    scene = core.Scene()
    scene.set_background((1.0, 1.0, 1.0))
    graph = scene.add_graph(graph_nodes)
    material = scene.add_material("surface", closures=[{**closure, "color_graph": graph}])
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    uvs = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], np.float32)
    mesh = scene.add_mesh(positions, triangles, np.full(2, material, np.uint32), uvs=uvs, attributes=attributes)
    scene.add_instance(mesh, np.eye(4))
    camera = core.Camera()
    camera.projection = "orthographic"
    camera.ortho_scale = 2.0
    camera.width = camera.height = 8
    m = np.eye(4)
    m[2, 3] = 3.0
    camera.matrix = m
    return scene, camera


def test_a_colour_graph_reaches_the_render():
    """A diffuse quad under a white world with no other geometry reflects its albedo exactly (a furnace of
    one bounce: max_depth 1, every light path sees the world): the albedo comes from a Checker of
    Generated at scale 2 over the quad, 0.2 and 0.8 in alternating quarters."""
    nodes = [{"op": "coordinates", "mode": "generated"}, const((0.8, 0.8, 0.8)), const((0.2, 0.2, 0.2)), const(2.0),
             {"op": "checker", "mode": "color", "inputs": [0, 1, 2, 3]}]
    scene, camera = quad_scene({"type": "diffuse"}, nodes)
    settings = core.RenderSettings()
    settings.samples, settings.max_depth, settings.seed = 16, 1, 1
    image = core.render(scene, camera, settings)[0][..., 0]
    # Generated z of a flat quad is 0.5 (a zero extent counts as 1 around the centre): at scale 2 that is
    # 1, which Blender's nudge (x + 1e-6) * 0.999999 puts in cell 0 (even), so colour 1 where the x and y
    # cells' parities differ: the top left quarter (x cell 0, y cell 1). Image rows go top (y = +1) down.
    quarters = image.reshape(2, 4, 2, 4).mean(axis=(1, 3))
    np.testing.assert_allclose(quarters, [[0.8, 0.2], [0.2, 0.8]], atol=1e-5)


@pytest.mark.parametrize("name,output,first,second", [
    ("paint", "color", (0.3, 0.6, 0.9), (0.7, 0.2, 0.5)),
    ("paint", "float", (0.6,) * 3, ((0.7 + 0.2 + 0.5) / 3,) * 3),
    ("paint", "alpha", (0.25,) * 3, (0.75,) * 3),
    ("uv2", "float", (0.4,) * 3, (0.9,) * 3),  # a UV map's u
    ("uv2", "color", (0.4, 0.1, 0.0), (0.9, 0.8, 0.0)),
    ("weight", "color", (0.35,) * 3, (0.05,) * 3),  # one float: grey
    ("missing", "color", (0.0,) * 3, (0.0,) * 3),  # as in Cycles: 0, and alpha 1
    ("missing", "alpha", (1.0,) * 3, (1.0,) * 3),
])
def test_an_attribute_node_reads_the_mesh_attribute_as_cycles_does(name, output, first, second):
    """The albedo furnace of the colour graph test with the colour an 'attribute' node of the mesh's named
    per-corner data, constant over each triangle (the first covers the quad's upper left): a colour with
    alpha, a UV map, one float, and a name the mesh lacks. Float output: a colour's or vector's mean, a
    UV map's u, as Cycles' Attribute node."""
    def per_triangle(a, b):
        return np.array([[a] * 3, [b] * 3], np.float32)
    attributes = {"paint": per_triangle((0.3, 0.6, 0.9, 0.25), (0.7, 0.2, 0.5, 0.75)),
                  "uv2": per_triangle((0.4, 0.1), (0.9, 0.8)), "weight": per_triangle((0.35,), (0.05,))}
    scene, camera = quad_scene({"type": "diffuse"}, [{"op": "attribute", "name": name, "output": output}],
                               attributes)
    settings = core.RenderSettings()
    settings.samples, settings.max_depth, settings.seed = 4, 1, 1
    image = core.render(scene, camera, settings)[0][..., :3]
    # Triangle 0 is (-1,-1) (1,-1) (1,1): below the diagonal y = x, i.e. the image's lower right (rows top down).
    rows, cols = np.mgrid[0:8, 0:8]
    lower_right, upper_left = cols > 7 - rows, cols < 7 - rows
    np.testing.assert_allclose(image[lower_right], np.broadcast_to(first, image[lower_right].shape), atol=1e-5)
    np.testing.assert_allclose(image[upper_left], np.broadcast_to(second, image[upper_left].shape), atol=1e-5)


def test_attributes_of_the_wrong_shape_are_clear_errors():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    for bad, match in (({"c": np.zeros((1, 3, 5), np.float32)}, "1 to 4 components"),
                       ({"c": np.zeros((2, 3, 4), np.float32)}, "shape"),
                       ({"c": np.full((1, 3, 1), np.nan, np.float32)}, "finite")):
        with pytest.raises(ValueError, match=match):
            core.Scene().add_mesh(positions, np.array([[0, 1, 2]], np.uint32), np.zeros(1, np.uint32),
                                  attributes=bad)


def test_a_roughness_graph_changes_a_glossy_surface():
    """Roughness from a graph (Math: 0.1 + 0.5) renders as the same constant roughness given directly."""
    scene, camera = quad_scene({"type": "glossy", "roughness": 0.05}, [const((0.9, 0.9, 0.9))])
    settings = core.RenderSettings()
    settings.samples, settings.max_depth, settings.seed = 32, 2, 4
    scene.clear_shading()
    scene.set_background((1.0, 1.0, 1.0))
    rough = scene.add_graph([const(0.1), const(0.5), {"op": "math", "mode": "add", "inputs": [0, 1, 1]}])
    scene.add_material("surface", closures=[{"type": "glossy", "roughness": 0.05, "color": (0.9, 0.9, 0.9),
                                             "roughness_graph": rough}])
    by_graph = core.render(scene, camera, settings)[0]
    scene.clear_shading()
    scene.set_background((1.0, 1.0, 1.0))
    scene.add_material("surface", closures=[{"type": "glossy", "roughness": 0.6, "color": (0.9, 0.9, 0.9)}])
    direct = core.render(scene, camera, settings)[0]
    np.testing.assert_array_equal(by_graph, direct)
    scene.clear_shading()
    scene.set_background((1.0, 1.0, 1.0))
    scene.add_material("surface", closures=[{"type": "glossy", "roughness": 0.05, "color": (0.9, 0.9, 0.9)}])
    assert not np.array_equal(core.render(scene, camera, settings)[0], direct)


def test_a_constant_graph_has_one_value_and_others_are_refused():
    """constant_graph_value (a lamp's nodes): a Blackbody of 6500 K x 2 through a Multiply mix; a graph
    reading coordinates or an object is refused with a clear error, not evaluated somewhere arbitrary."""
    blackbody = [{"op": "constant", "value": 6500.0}, {"op": "blackbody", "inputs": [0]}]
    one = core.constant_graph_value(blackbody)
    # Cycles' fit at 6500 K (its seventh range): r = a / T + b T + c with its constants.
    assert one[0] == pytest.approx(3.78717450e+03 / 6500 + 9.35907826e-06 * 6500 + 3.99075871e-01, rel=1e-6)
    doubled = core.constant_graph_value(blackbody + [{"op": "constant", "value": 1.0},
                                                     {"op": "constant", "value": 2.0},
                                                     {"op": "mix", "mode": "multiply", "inputs": [2, 1, 3]}])
    assert doubled == pytest.approx(tuple(2 * c for c in one), rel=1e-6)
    for varying in ([{"op": "coordinates", "mode": "generated"}], [{"op": "object_info", "mode": "random"}]):
        with pytest.raises(ValueError, match="not a constant"):
            core.constant_graph_value(varying)


# ---- Image Texture projections ----------------------------------------------------------------------

def projected(projection, co, normal=None, blend=0.0, texels=None):
    """An image node under `projection` read at object coordinates co (N, 3) with object-space normals
    (N, 3); the image is Closest, Repeat, its texels (H, W, 3) as given."""
    scene = core.Scene()
    texture = scene.add_texture(np.asarray(texels, np.float32), srgb=False, filter="closest", wrap="repeat")
    graph = scene.add_graph([{"op": "coordinates", "mode": "object"},
                             {"op": "image", "mode": projection, "inputs": [0], "texture": texture, "blend": blend}])
    scene.add_material("diffuse")
    co = np.asarray(co, np.float32)
    points = np.zeros((len(co), 11), np.float32)
    points[:, 2:5] = co
    if normal is not None:
        points[:, 8:11] = normal
    return _core.testing.eval_graph(scene, graph, points)


# Three texels, red, green and blue, read at co = (0.5, 0.1, 0.5) under normals with positive components:
# Blender's box projection reads the x image at (co.y, co.z) = red, the y image at (1 - co.x, co.z) =
# green and the z image at (1 - co.y, co.x) = blue, so the colour is the three weights themselves.
RGB_TEXELS = [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]]
WEIGHT_POINT = (0.5, 0.1, 0.5)


def box_weights(normals, blend):
    normals = np.asarray(normals, np.float64)
    return projected("box", np.tile(WEIGHT_POINT, (len(normals), 1)), normals, blend, RGB_TEXELS)


def test_box_weights_are_a_partition_that_follows_the_normal(rng):
    n = np.abs(rng.normal(size=(4000, 3))) + 1e-3
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for blend in (0.0, 0.2, 0.6, 1.0):
        w = box_weights(n, blend)
        assert (w >= -1e-6).all()
        np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-5)
        # The largest weight is the image of the normal's largest component (where the two largest differ).
        clear = np.sort(n, axis=1)[:, -1] > np.sort(n, axis=1)[:, -2] * 1.01
        assert (w[clear].argmax(axis=1) == n[clear].argmax(axis=1)).all()
    # No blend: one image per point; a blend spreads over two or three images near edges and corners.
    assert np.isin(box_weights(n, 0.0), [0.0, 1.0]).all()
    np.testing.assert_allclose(box_weights([[1, 1, 1]], 0.5), [[1 / 3] * 3], atol=1e-5)
    np.testing.assert_allclose(box_weights([[1, 1, 0]], 0.5), [[0.5, 0.5, 0.0]], atol=1e-5)
    # Near an axis the blend leaves that image alone: |n| / sum = (0.83, 0.08, 0.08) is past 0.8 of each pair.
    np.testing.assert_allclose(box_weights([[1, 0.1, 0.1]], 0.6), [[1, 0, 0]], atol=1e-6)


def test_box_weights_change_continuously_with_a_blend():
    """Along arcs of normals through the three blending kinds of region the weights have no jumps: the
    largest step between neighbours 1e-3 apart is a small multiple of it (a wrong region formula jumps)."""
    t = np.linspace(0.0, 1.0, 1001)[:, None]
    arcs = [np.array([1, 0.05, 0]) * (1 - t) + np.array([0.05, 1, 0]) * t,  # across the x/y edge
            np.array([1, 0.2, 0.1]) * (1 - t) + np.array([0.3, 0.4, 1]) * t,  # through the corner region
            np.array([1, 1, 1]) * (1 - t) + np.array([0.02, 0.02, 1]) * t]
    for arc in arcs:
        w = box_weights(arc / np.linalg.norm(arc, axis=1, keepdims=True), 0.5)
        assert np.abs(np.diff(w, axis=0)).max() < 0.02


def test_box_faces_are_laid_unmirrored():
    """Each side's image as Blender lays it: at co = (0.5, 0.1, 0.5) the x image reads u = co.y (red)
    facing +x and 1 - co.y (blue) facing -x, the z image 1 - co.y (blue) facing +z and co.y (red) facing
    -z; at co = (0.1, 0.5, 0.5) the y image reads 1 - co.x (blue) facing +y and co.x (red) facing -y."""
    axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1]], np.float32)
    got = projected("box", np.tile(WEIGHT_POINT, (4, 1)), axes, 0.0, RGB_TEXELS)
    np.testing.assert_array_equal(got, [[1, 0, 0], [0, 0, 1], [0, 0, 1], [1, 0, 0]])
    got = projected("box", [(0.1, 0.5, 0.5), (0.1, 0.5, 0.5)], [[0, 1, 0], [0, -1, 0]], 0.0, RGB_TEXELS)
    np.testing.assert_array_equal(got, [[0, 0, 1], [1, 0, 0]])


@pytest.mark.parametrize("projection", ["sphere", "tube"])
def test_sphere_and_tube_maps_are_blenders(projection, rng):
    """Texels that encode their own column and row (64 x 32), read at random points of [0, 1]^3: the texel
    is the one Blender's map names (about the cube's centre; u from atan2(x, y), v from the polar angle
    or the height), away from texel edges."""
    w, h = 64, 32
    iy, ix = np.mgrid[0:h, 0:w]
    texels = np.stack([(ix + 0.5) / w, (iy + 0.5) / h, np.zeros((h, w))], axis=-1)
    co = rng.uniform(0.0, 1.0, size=(3000, 3))
    c = co * 2 - 1
    u = 0.5 * (1 - np.arctan2(c[:, 0], c[:, 1]) / math.pi)
    if projection == "sphere":
        v = 1 - np.arccos(c[:, 2] / np.linalg.norm(c, axis=1)) / math.pi
    else:
        v = 0.5 * (c[:, 2] + 1)
    got = projected(projection, co, texels=texels)
    away = (np.abs(u * w - np.round(u * w)) > 1e-3) & (np.abs(v * h - np.round(v * h)) > 1e-3)
    np.testing.assert_allclose(got[away, 0], (np.floor(u[away] * w) + 0.5) / w, atol=1e-5)
    np.testing.assert_allclose(got[away, 1], (np.floor(v[away] * h) + 0.5) / h, atol=1e-5)
    assert away.mean() > 0.9


def test_image_projection_and_blend_are_validated():
    scene = core.Scene()
    texture = scene.add_texture(np.ones((1, 1, 3), np.float32), srgb=False)
    with pytest.raises(ValueError, match="mode"):
        scene.add_graph([{"op": "coordinates", "mode": "object"},
                         {"op": "image", "mode": "cylinder", "inputs": [0], "texture": texture}])
    with pytest.raises(ValueError, match="blend"):
        scene.add_graph([{"op": "coordinates", "mode": "object"},
                         {"op": "image", "mode": "box", "inputs": [0], "texture": texture, "blend": 1.5}])
