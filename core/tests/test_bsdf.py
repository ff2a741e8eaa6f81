"""BSDFs (core/src/bsdf.h): sampling against the pdf, eval/pdf/weight consistency, energy.

Each case is a closure list (add_material's dicts) seen from a few directions, at a surface with normal +z.
- chi-square: sampled directions binned on the sphere (theta x phi, uniform in angle so that narrow lobes
  near the pole are resolved) against the pdf integrated over each bin by a midpoint rule; cells with
  expected count < 5 pooled; p >= 0.01 / number of chi-square tests
  (Bonferroni). The test also fails outright on any non-delta sample whose pdf() is 0.
- normalisation: the share of non-delta samples that are valid equals the pdf's integral over the sphere,
  within 5 binomial standard errors plus 0.004, the midpoint rule's error where the pdf jumps (horizon,
  total internal reflection; measured <= 0.003 at this resolution). Chi-square alone rescales the
  expectation and would miss a wrong normalisation; the 1/eta^2 of refraction, say, is 0.56.
- weight: every non-delta sample's weight equals eval() / pdf() at its direction (float rounding).
- white furnace: the mean sample weight (the directional albedo) is at most 1.01 for white colours, from
  both sides for glass (refraction carries no 1/eta^2 radiance factor, as in Blender).
"""
from __future__ import annotations

import math
import os
import zlib

import numpy as np
import pytest

from adrrs_core import _core
from adrrs_core.metrics import chi_square_p_value

# The sanitizer build (memory errors and undefined behaviour, not statistics) draws a tenth: every sampling
# and evaluation path still runs, and the tests' tolerances follow from N (a fifth of the stage's time).
N = 20_000 if os.environ.get("ADRRS_SANITIZED") else 200_000
THETA_BINS, PHI_BINS, SUB = 24, 48, 32

WHITE = (1.0, 1.0, 1.0)
CASES = {
    "diffuse": [{"type": "diffuse", "color": WHITE}],
    "glossy_0.2": [{"type": "glossy", "color": WHITE, "roughness": 0.2}],
    "glossy_0.5": [{"type": "glossy", "color": WHITE, "roughness": 0.5}],
    "glossy_1.0": [{"type": "glossy", "color": WHITE, "roughness": 1.0}],
    "glossy_multiscatter": [{"type": "glossy", "color": WHITE, "roughness": 0.7, "energy_compensation": True}],
    "glass_0.3": [{"type": "glass", "color": WHITE, "roughness": 0.3, "ior": 1.5}],
    "glass_0.7": [{"type": "glass", "color": WHITE, "roughness": 0.7, "ior": 1.45}],
    "principled_plastic": [{"type": "principled", "color": (0.8, 0.3, 0.2), "roughness": 0.3}],
    "principled_metal": [{"type": "principled", "color": (0.9, 0.6, 0.3), "roughness": 0.4, "metallic": 1.0}],
    "principled_glass": [{"type": "principled", "color": WHITE, "roughness": 0.4, "transmission": 1.0}],
    # (coat roughness 0.2: at 80 degrees a sharper lobe outruns the pdf integration grid, as glossy would)
    "principled_coat": [{"type": "principled", "color": WHITE, "roughness": 0.5, "coat": 1.0,
                         "coat_roughness": 0.2}],
    "principled_coat_metal": [{"type": "principled", "color": WHITE, "roughness": 0.3, "metallic": 1.0,
                               "coat": 0.7, "coat_roughness": 0.3, "coat_ior": 1.6, "coat_tint": (0.9, 0.7, 0.5)}],
    "oren_nayar_0.5": [{"type": "diffuse", "color": WHITE, "diffuse_roughness": 0.5}],
    "oren_nayar_single_1.0": [{"type": "diffuse", "color": (0.8, 0.6, 0.4), "diffuse_roughness": 1.0,
                               "oren_nayar_multiscatter": False}],
    "principled_rough_diffuse": [{"type": "principled", "color": (0.8, 0.3, 0.2), "roughness": 0.3,
                                  "diffuse_roughness": 0.8}],
    "principled_v1": [{"type": "principled_v1", "color": (0.8, 0.3, 0.2), "roughness": 0.4, "specular_level": 0.5,
                       "specular_tint": (0.5, 0.5, 0.5)}],
    "principled_v1_glass": [{"type": "principled_v1", "color": WHITE, "roughness": 0.3, "transmission": 1.0,
                             "ior": 1.45}],
    "principled_v1_sheen": [{"type": "principled_v1", "color": (0.8, 0.3, 0.2), "roughness": 0.4, "sheen": 1.0,
                             "sheen_tint": 0.5}],
    # Blender 4+'s microfiber sheen (an LTC per view angle and roughness), alone and over a Principled.
    "sheen_microfiber_0.5": [{"type": "sheen", "color": WHITE, "roughness": 0.5}],
    "sheen_microfiber_0.15": [{"type": "sheen", "color": (0.9, 0.7, 0.5), "roughness": 0.15}],
    "principled_sheen": [{"type": "principled", "color": (0.8, 0.3, 0.2), "roughness": 0.4, "sheen": 1.0,
                          "sheen_roughness": 0.3, "sheen_color": (0.9, 0.8, 1.0), "coat": 0.5,
                          "coat_roughness": 0.25}],
    # Anisotropic GGX (alpha_x = alpha x ratio along the tangent, alpha_y = alpha / ratio), each with a
    # tangent off the frame's axes (TANGENTS), a turned one and one out of the surface's plane.
    "glossy_anisotropic": [{"type": "glossy", "color": WHITE, "roughness": 0.4, "anisotropy_ratio": 0.4}],
    "principled_anisotropic_metal": [{"type": "principled", "color": (0.9, 0.6, 0.3), "roughness": 0.5,
                                      "metallic": 1.0, "anisotropy_ratio": 1 / math.sqrt(0.1),
                                      "anisotropic_rotation": 0.125}],
    "principled_v1_anisotropic": [{"type": "principled_v1", "color": (0.8, 0.3, 0.2), "roughness": 0.4,
                                   "anisotropy_ratio": 2.0, "separable_shadowing": True}],
    "mix_diffuse_glossy_mirror": [
        {"type": "diffuse", "color": WHITE, "weight": (0.4, 0.4, 0.4)},
        {"type": "glossy", "color": WHITE, "roughness": 0.35, "weight": (0.3, 0.3, 0.3)},
        {"type": "glossy", "color": WHITE, "roughness": 0.0, "weight": (0.3, 0.3, 0.3)},
    ],
    # Beckmann's distribution (normals sampled by D cos), reflection, anisotropic and glass.
    "glossy_beckmann_0.4": [{"type": "glossy", "color": WHITE, "roughness": 0.4, "beckmann": True}],
    "glossy_beckmann_anisotropic": [{"type": "glossy", "color": WHITE, "roughness": 0.5, "anisotropy_ratio": 0.5,
                                     "beckmann": True}],
    "glass_beckmann_0.4": [{"type": "glass", "color": WHITE, "roughness": 0.4, "ior": 1.5, "beckmann": True}],
    # Lambertian transmission (Blender's Translucent BSDF), alone and beside the reflection it usually has.
    "translucent": [{"type": "translucent", "color": (0.7, 0.5, 0.3)}],
    "mix_diffuse_translucent": [
        {"type": "diffuse", "color": WHITE, "weight": (0.6, 0.6, 0.6)},
        {"type": "translucent", "color": WHITE, "weight": (0.4, 0.4, 0.4)},
    ],
    "mix_diffuse_smooth_glass": [
        {"type": "diffuse", "color": WHITE, "weight": (0.5, 0.5, 0.5)},
        {"type": "glass", "color": WHITE, "roughness": 0.0, "weight": (0.5, 0.5, 0.5)},
    ],
}
TANGENTS = {"glossy_anisotropic": (0.6, 0.8, 0.0), "principled_anisotropic_metal": (1.0, 0.0, 0.3),
            "glossy_beckmann_anisotropic": (0.3, 1.0, 0.0),
            "principled_v1_anisotropic": (-0.3, 1.0, 0.0)}
# The sanitizer build re-runs these for memory errors and undefined behaviour, not for the statistics the
# main run already checked: there one angle per closure drives every sampling and evaluation path (the
# sweep was a quarter of that stage).
ANGLES = [45.0] if os.environ.get("ADRRS_SANITIZED") else [0.0, 45.0, 80.0]
SIDES = {"front": True, "back": False}
# Glass is tested from both sides (entering and leaving the medium); everything else from the front.
PARAMS = [(name, angle, side) for name in CASES for angle in ANGLES
          for side in (SIDES if "glass" in name else ["front"])]
P_MIN = 0.01 / len(PARAMS)


def wo_of(angle):
    t = math.radians(angle)
    return (math.sin(t), 0.0, math.cos(t))


def samples(closures, wo, front, seed, tangent=(1.0, 0.0, 0.0), n=None):
    u = np.random.default_rng(seed).random((n or N, 3), dtype=np.float32)
    return _core.testing.bsdf_samples(closures, wo, u, front, tangent)


def bin_index(wi):
    theta = np.arccos(np.clip(wi[:, 2], -1.0, 1.0))
    phi = np.mod(np.arctan2(wi[:, 1], wi[:, 0]), 2 * math.pi)
    i = np.minimum((theta / math.pi * THETA_BINS).astype(int), THETA_BINS - 1)
    j = np.minimum((phi / (2 * math.pi) * PHI_BINS).astype(int), PHI_BINS - 1)
    return i * PHI_BINS + j


def pdf_integrals(closures, wo, front, tangent=(1.0, 0.0, 0.0)):
    """Integral of pdf() over each (theta, phi) bin by a SUB x SUB midpoint rule (d omega = sin dtheta dphi)."""
    nt, nphi = THETA_BINS * SUB, PHI_BINS * SUB
    theta = (np.arange(nt) + 0.5) * (math.pi / nt)
    phi = (np.arange(nphi) + 0.5) * (2 * math.pi / nphi)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    s = np.sin(t)
    wi = np.stack([s * np.cos(p), s * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3).astype(np.float32)
    pdf = _core.testing.bsdf_eval(closures, wo, wi, front, tangent)["pdf"].astype(np.float64).reshape(nt, nphi)
    cell = s * (math.pi / nt) * (2 * math.pi / nphi)
    return (pdf * cell).reshape(THETA_BINS, SUB, PHI_BINS, SUB).sum(axis=(1, 3)).ravel()


@pytest.mark.parametrize("name,angle,side", PARAMS)
def test_sampling_matches_pdf(name, angle, side):
    closures, wo, front = CASES[name], wo_of(angle), SIDES[side]
    tangent = TANGENTS.get(name, (1.0, 0.0, 0.0))
    # A fixed seed per case. (It was hash() of the case, which Python salts per process: every run drew new
    # seeds, and one sanitizer run met p = 2.7e-6 on glass_0.7 at 80 degrees from behind; over 3000 seeds
    # that case gives p < 1e-3 six times and p < 1e-4 once, a tail 2-3x the nominal one, not a bias.)
    d = samples(closures, wo, front, seed=zlib.crc32(f"{name}/{angle}/{side}".encode()) & 0xFFFF, tangent=tangent)
    valid = d["weight"].max(axis=1) > 0
    smooth = valid & (d["delta"] == 0)
    # Hard failure: a non-delta sample whose density the BSDF claims is zero (or disagrees with sample()).
    assert np.all(d["pdf"][smooth] > 0), "sample() returned pdf 0 for a non-delta direction"
    assert np.all(d["pdf_eval"][smooth] > 0), "pdf() is 0 where sample() put a direction"
    np.testing.assert_allclose(d["pdf_eval"][smooth], d["pdf"][smooth], rtol=2e-4)
    # Weight = eval / pdf for non-delta samples.
    ratio = d["f_eval"][smooth] / d["pdf_eval"][smooth, None]
    np.testing.assert_allclose(d["weight"][smooth], ratio, rtol=2e-4, atol=1e-7)

    expected = pdf_integrals(closures, wo, front, tangent)
    mass = expected.sum()
    share = smooth.mean()
    sigma = math.sqrt(max(mass * (1 - mass), 1e-12) / N)
    assert abs(share - mass) <= 5 * sigma + 4e-3, \
        f"valid non-delta share {share:.4f} but the pdf integrates to {mass:.4f}"
    if smooth.sum() < 1000:
        return
    counts = np.bincount(bin_index(d["wi"][smooth]), minlength=expected.size).astype(np.float64)
    expected = expected * N
    # Pool every bin expecting fewer than 5 samples into one cell.
    small = expected < 5
    assert counts[expected <= 0].sum() <= 0.0005 * N, "samples land where the pdf integrates to zero"
    c = np.append(counts[~small], counts[small].sum())
    e = np.append(expected[~small], expected[small].sum())
    keep = e > 0
    p = chi_square_p_value(c[keep], e[keep])
    assert p >= P_MIN, f"chi-square p = {p:.2e} < {P_MIN:.1e}"


# Blender 3.x's sheen is added, not layered: test_principled_v1_sheen_is_disneys_formula checks it alone
# (4+'s microfiber sheen is layered, and in the furnace).
# So is its specular: anisotropic, the view across the tangent meets alpha / 2 and reflects more at grazing
# angles (1.08 at 85 degrees, 1.03 isotropic) over the same undimmed diffuse; glossy_anisotropic is the
# anisotropic lobe's furnace.
FURNACE_CASES = [name for name in CASES if name not in ("principled_v1_sheen", "principled_v1_anisotropic")]


@pytest.mark.parametrize("name", FURNACE_CASES)
@pytest.mark.parametrize("angle", [0.0, 30.0, 60.0, 85.0])
def test_white_furnace(name, angle):
    """No white BSDF returns more energy than it receives (mean weight <= 1.01). Blender 3.x's Principled
    adds its specular to an undimmed, retro-reflective Disney diffuse, so it exceeds 1 at grazing angles by
    design (1.015 at 85 degrees here): matched, not fixed, and bounded at 1.03."""
    bound = 1.03 if name.startswith("principled_v1") else 1.01
    for front in ([True, False] if "glass" in name else [True]):
        d = samples(CASES[name], wo_of(angle), front, seed=7, tangent=TANGENTS.get(name, (1.0, 0.0, 0.0)))
        weight = d["weight"][:, 0].astype(np.float64)
        mean, err = weight.mean(), weight.std() / math.sqrt(N)
        assert mean <= bound + 3 * err, f"albedo {mean:.4f} ± {err:.4f} > {bound} ({'front' if front else 'back'})"
        assert np.all(np.isfinite(d["weight"]))


@pytest.mark.parametrize("angle", [0.0, 45.0, 75.0])
def test_oren_nayar_multiple_scattering_keeps_a_white_lobes_energy(angle):
    # Portsmouth et al.'s term gives back what single scattering loses (to within its fit: a white lobe
    # reflects 1 within 1%), where the single-scattering model alone at roughness 1 loses over 5%. The
    # tolerance adds 4 standard errors of the mean weight (200 000 samples on every build: the margin
    # needs them).
    def albedo(multiscatter):
        d = samples([{"type": "diffuse", "color": WHITE, "diffuse_roughness": 1.0,
                      "oren_nayar_multiscatter": multiscatter}], wo_of(angle), True, seed=11, n=200_000)
        w = d["weight"][:, 0].astype(np.float64)
        return w.mean(), w.std() / math.sqrt(len(w))
    mean, err = albedo(True)
    assert abs(mean - 1.0) <= 0.01 + 4 * err, mean
    single, err = albedo(False)
    assert single < 0.95 - 4 * err, single


def test_principled_v1_sheen_is_disneys_formula():
    """Blender 3.x's sheen, f cos = sheen x tint x (1 - wi . h)^5 cos_i (no 1/pi; Cycles 3.x's
    bsdf_principled_sheen): alone (black base, no specular) against that formula at random directions,
    its albedo (the mean sample weight) against the formula's integral, and its tint, white blended with
    the base colour over its Rec. 709 luminance."""
    rng = np.random.default_rng(3)
    wi = rng.normal(size=(2000, 3))
    wi[:, 2] = np.abs(wi[:, 2])
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    only_sheen = [{"type": "principled_v1", "color": (0.0, 0.0, 0.0), "specular_level": 0.0, "sheen": 0.7,
                   "sheen_tint": 0.0}]

    def formula(wo, directions):
        h = directions + np.asarray(wo)
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        return 0.7 * (1.0 - np.clip(np.sum(directions * h, axis=1), 0, 1)) ** 5 * directions[:, 2]

    for angle in (0.0, 50.0, 80.0):
        wo = wo_of(angle)
        got = _core.testing.bsdf_eval(only_sheen, wo, wi.astype(np.float32), True)
        np.testing.assert_allclose(got["f"][:, 0], formula(wo, wi), rtol=1e-4, atol=1e-7)
        np.testing.assert_allclose(got["pdf"], wi[:, 2] / math.pi, rtol=1e-5)
        # Its albedo: the formula integrated over the hemisphere (midpoint rule) vs the mean sample weight.
        n = 400
        t, p = np.meshgrid((np.arange(n) + 0.5) * (math.pi / 2 / n), (np.arange(2 * n) + 0.5) * (math.pi / n),
                           indexing="ij")
        grid = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3)
        albedo = (formula(wo, grid) * np.sin(t).ravel()).sum() * (math.pi / 2 / n) * (math.pi / n)
        d = samples(only_sheen, wo, True, seed=11)
        weight = d["weight"][:, 0].astype(np.float64)
        assert abs(weight.mean() - albedo) < 4 * weight.std() / math.sqrt(N) + 1e-4, (angle, weight.mean(), albedo)
    base = (0.8, 0.3, 0.2)
    tinted = [{"type": "principled_v1", "color": base, "specular_level": 0.0, "sheen": 0.7, "sheen_tint": 1.0}]
    plain = [{**tinted[0], "sheen": 0.0}]
    wo = wo_of(60.0)
    sheen = (_core.testing.bsdf_eval(tinted, wo, wi.astype(np.float32), True)["f"] -
             _core.testing.bsdf_eval(plain, wo, wi.astype(np.float32), True)["f"])
    hue = np.asarray(base) / (0.2126 * base[0] + 0.7152 * base[1] + 0.0722 * base[2])
    np.testing.assert_allclose(sheen, formula(wo, wi)[:, None] * hue, rtol=1e-3, atol=1e-6)


def test_translucent_is_lambertian_transmission():
    """Blender's Translucent BSDF, as Cycles has it: f cos = color |cos_i| / pi for wi below the normal and
    nothing above, pdf |cos_i| / pi there, seen from either side of the normal; white transmits all of it."""
    rng = np.random.default_rng(5)
    wi = rng.normal(size=(2000, 3))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    below = wi[:, 2] < 0
    colour = (0.7, 0.5, 0.3)
    for angle in (0.0, 50.0, 85.0):
        got = _core.testing.bsdf_eval([{"type": "translucent", "color": colour}], wo_of(angle), wi.astype(np.float32),
                                      True)
        expected = np.where(below, -wi[:, 2] / math.pi, 0.0)
        np.testing.assert_allclose(got["f"], expected[:, None] * np.asarray(colour), rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(got["pdf"], expected, rtol=1e-5, atol=1e-7)
    u = np.random.default_rng(8).random((N, 3), dtype=np.float32)
    d = _core.testing.bsdf_samples([{"type": "translucent", "color": WHITE}], wo_of(30.0), u, True, (1.0, 0.0, 0.0))
    assert (d["weight"][:, 0] > 0).all() and (d["wi"][:, 2] < 0).all()
    np.testing.assert_allclose(d["weight"], 1.0, rtol=1e-5)


def test_velvet_is_ashikhmins_formula():
    """Blender's Velvet BSDF (3.x) and the Sheen BSDF's Ashikhmin (4+), as Cycles has it: f cos_i = D G /
    (4 cos_o), D = exp(-cot^2(h) / s^2) / (pi s^2 sin^4(h)), G = min(1, 2 cos_h min(cos_i, cos_o) / (wo . h)),
    s = max(roughness, 0.01); pdf uniform over the hemisphere (1 / 2 pi)."""
    rng = np.random.default_rng(4)
    wi = rng.normal(size=(2000, 3))
    wi[:, 2] = np.abs(wi[:, 2])
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    for angle, s in ((0.0, 0.5), (45.0, 0.2), (80.0, 1.0), (30.0, 0.003)):
        wo = np.asarray(wo_of(angle))
        got = _core.testing.bsdf_eval([{"type": "velvet", "color": (0.5, 0.5, 0.5), "roughness": s}], tuple(wo),
                                      wi.astype(np.float32), True)
        h = wi + wo
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        sigma2 = max(s, 0.01) ** 2
        sin2 = 1.0 - h[:, 2] ** 2
        d = np.exp(-(h[:, 2] ** 2 / sin2) / sigma2) / (math.pi * sigma2 * sin2 ** 2)
        g = np.minimum(1.0, 2.0 * h[:, 2] / (h @ wo) * np.minimum(wi[:, 2], wo[2]))
        np.testing.assert_allclose(got["f"][:, 0], 0.5 * 0.25 * d * g / wo[2], rtol=2e-3, atol=1e-7)
        np.testing.assert_allclose(got["pdf"], 0.5 / math.pi, rtol=1e-6)
    # Its sampler: uniform over the hemisphere (z = u1, as Cycles draws it; the chi-square harness does
    # not fit a BSDF that is exactly 0 over much of its pdf's support), each weight f / pdf, and white
    # velvet reflects less than it receives.
    u = np.random.default_rng(6).random((N, 3), dtype=np.float32)
    white = [{"type": "velvet", "color": WHITE, "roughness": 0.4}]
    for angle in (0.0, 60.0, 85.0):
        d = _core.testing.bsdf_samples(white, wo_of(angle), u, True, (1.0, 0.0, 0.0))
        valid = d["weight"][:, 0] > 0
        assert valid.mean() > 0.5
        np.testing.assert_allclose(d["wi"][valid, 2], u[valid, 1], atol=1e-6)
        np.testing.assert_allclose(d["pdf"][valid], 0.5 / math.pi, rtol=1e-6)
        np.testing.assert_allclose(d["weight"][valid], d["f_eval"][valid] / d["pdf_eval"][valid, None], rtol=2e-4)
        weight = d["weight"][:, 0].astype(np.float64)
        assert weight.mean() <= 1.0 + 3 * weight.std() / math.sqrt(N), (angle, weight.mean())


@pytest.mark.parametrize("separable", [False, True])
def test_beckmann_is_the_formula(separable):
    """A white Beckmann Glossy (F = 1) against Beckmann written out here: D(h) = exp(-tan^2 / alpha^2) / (pi
    alpha^2 cos^4), Lambda from Walter et al.'s rational fit in a = 1 / (alpha tan) (0 from a = 1.6 on),
    shadowing height-correlated (4+) or separable (3.x); the pdf D(h) cos(h) / (4 wo.h), what the lobe
    samples (normals by D cos). Float rounding only."""
    rng = np.random.default_rng(7)
    wi = rng.normal(size=(3000, 3))
    wi[:, 2] = np.abs(wi[:, 2]) + 0.05
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    roughness = 0.45
    alpha = roughness ** 2
    closure = [{"type": "glossy", "color": WHITE, "roughness": roughness, "beckmann": True,
                "separable_shadowing": separable}]

    def lam(w):
        a = 1.0 / (alpha * np.sqrt(1.0 - w[..., 2] ** 2) / w[..., 2] + 1e-30)
        return np.where(a >= 1.6, 0.0, ((0.396 * a - 1.259) * a + 1.0) / ((2.181 * a + 3.535) * a))

    for theta in (20.0, 60.0, 84.0):
        wo = np.array(wo_of(theta))
        h = wi + wo
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        tan2 = (1.0 - h[:, 2] ** 2) / h[:, 2] ** 2
        d = np.exp(-tan2 / alpha ** 2) / (math.pi * alpha ** 2 * h[:, 2] ** 4)
        g = 1 / ((1 + lam(wo)) * (1 + lam(wi))) if separable else 1 / (1 + lam(wo) + lam(wi))
        got = _core.testing.bsdf_eval(closure, tuple(wo), wi.astype(np.float32), True)
        np.testing.assert_allclose(got["f"][:, 0], d * g / (4 * wo[2]), rtol=2e-4, atol=1e-6)
        np.testing.assert_allclose(got["pdf"], d * h[:, 2] / (4 * (h @ wo)), rtol=2e-4, atol=1e-6)


def test_anisotropic_ggx_is_the_formula():
    """A white anisotropic Glossy (F = 1) against anisotropic GGX written out here: f cos = D(h) G2 / (4
    cos_o) and pdf = G1(wo) D(h) / (4 cos_o) (visible normals), in the frame whose x axis is the tangent
    projected onto the surface and turned counter-clockwise about the normal by 2 pi x rotation (Cycles'
    rotate_around_axis), with alpha_x = alpha x ratio along it. Float rounding only."""
    rng = np.random.default_rng(5)
    wi = rng.normal(size=(3000, 3))
    wi[:, 2] = np.abs(wi[:, 2]) + 0.05
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    roughness, ratio, rotation = 0.5, 0.35, 0.1
    closure = [{"type": "glossy", "color": WHITE, "roughness": roughness, "anisotropy_ratio": ratio,
                "anisotropic_rotation": rotation}]
    tangent = (0.6, 0.8, 0.5)  # out of the surface's plane: only its (0.6, 0.8) part counts
    angle = math.atan2(0.8, 0.6) + 2 * math.pi * rotation
    x, y = np.array([math.cos(angle), math.sin(angle), 0.0]), np.array([-math.sin(angle), math.cos(angle), 0.0])
    ax, ay = roughness ** 2 * ratio, roughness ** 2 / ratio

    def local(w):
        return np.stack([w @ x, w @ y, w[..., 2]], axis=-1)

    def lam(w):
        return 0.5 * (np.sqrt(1 + ((ax * w[..., 0]) ** 2 + (ay * w[..., 1]) ** 2) / w[..., 2] ** 2) - 1)

    for theta, phi in ((30.0, 0.0), (70.0, 2.0), (85.0, 4.0)):
        t, p = math.radians(theta), phi
        wo = np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])
        h = wi + wo
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        hl, ol, il = local(h), local(wo), local(wi)
        d = 1 / (math.pi * ax * ay * ((hl[:, 0] / ax) ** 2 + (hl[:, 1] / ay) ** 2 + hl[:, 2] ** 2) ** 2)
        f = d / (1 + lam(ol) + lam(il)) / (4 * wo[2])
        pdf = d / (1 + lam(ol)) / (4 * wo[2])
        got = _core.testing.bsdf_eval(closure, tuple(wo), wi.astype(np.float32), True, tangent)
        np.testing.assert_allclose(got["f"][:, 0], f, rtol=2e-4, atol=1e-6)
        np.testing.assert_allclose(got["pdf"], pdf, rtol=2e-4, atol=1e-6)
        # The same lobe described the other way round: alpha_x and alpha_y swapped, the tangent a quarter turn on.
        swapped = [{**closure[0], "anisotropy_ratio": 1 / ratio, "anisotropic_rotation": rotation + 0.25}]
        other = _core.testing.bsdf_eval(swapped, tuple(wo), wi.astype(np.float32), True, tangent)
        np.testing.assert_allclose(other["f"], got["f"], rtol=2e-4, atol=1e-6)
    # Without a tangent (a zero vector, or one along the normal) the closure is isotropic.
    iso = _core.testing.bsdf_eval([{**closure[0], "anisotropy_ratio": 1.0}], wo_of(40), wi.astype(np.float32))
    for none in ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)):
        got = _core.testing.bsdf_eval(closure, wo_of(40), wi.astype(np.float32), True, none)
        np.testing.assert_allclose(got["f"], iso["f"], rtol=1e-6)


def test_white_diffuse_and_smooth_glass_are_exact():
    """Closed forms: Lambertian albedo 1; smooth glass at normal incidence reflects with probability
    F = ((n-1)/(n+1))^2 and refracts otherwise, each with weight 1 (R/F and T/(1-F))."""
    d = samples(CASES["diffuse"], (0, 0, 1), True, seed=3)
    assert abs(d["weight"][:, 0].mean() - 1.0) < 1e-5
    glass = [{"type": "glass", "color": WHITE, "roughness": 0.0, "ior": 1.5}]
    d = samples(glass, (0, 0, 1), True, seed=3)
    f = (0.5 / 2.5) ** 2
    reflected = d["transmitted"] == 0
    assert abs(reflected.mean() - f) < 5 * math.sqrt(f * (1 - f) / N)
    np.testing.assert_allclose(d["weight"][reflected, 0], 1.0, rtol=1e-6)
    np.testing.assert_allclose(d["weight"][~reflected, 0], 1.0, rtol=1e-5)
    np.testing.assert_allclose(np.abs(d["wi"][~reflected, 2]), 1.0, rtol=1e-6)


def test_rough_glass_total_internal_reflection():
    """From inside past the critical angle almost everything reflects (rough normals let a little out)."""
    glass = [{"type": "glass", "color": WHITE, "roughness": 0.05, "ior": 1.5}]
    d = samples(glass, wo_of(70.0), False, seed=5)
    assert (d["transmitted"] == 1).mean() < 0.01


def test_metal_fresnel_f82_limits():
    """F82-tinted Schlick: normal incidence gives the base colour; white tint at 1/7 gives Schlick's value."""
    metal = [{"type": "principled", "color": (0.9, 0.5, 0.1), "roughness": 0.0, "metallic": 1.0,
              "specular_tint": WHITE}]
    d = samples(metal, (0, 0, 1), True, seed=1)
    np.testing.assert_allclose(d["weight"][0], (0.9, 0.5, 0.1), rtol=1e-5)
    mu = 1 / 7
    d = samples(metal, (math.sqrt(1 - mu * mu), 0, mu), True, seed=1)
    schlick = np.array([0.9, 0.5, 0.1]) + (1 - np.array([0.9, 0.5, 0.1])) * (1 - mu) ** 5
    np.testing.assert_allclose(d["weight"][0], schlick, rtol=1e-4)


def test_mirror_reflects_exactly():
    d = samples([{"type": "glossy", "color": (0.5, 0.6, 0.7), "roughness": 0.0}], wo_of(30.0), True, seed=1)
    assert np.all(d["delta"] == 1)
    np.testing.assert_allclose(d["wi"], np.tile([-0.5, 0.0, math.cos(math.radians(30))], (N, 1)), atol=1e-6)
    np.testing.assert_allclose(d["weight"], np.tile([0.5, 0.6, 0.7], (N, 1)), rtol=1e-6)


@pytest.mark.parametrize("bad,match", [
    ({"type": "toon"}, "unknown value 'toon'"),
    ({"color": (1, 1, 1)}, "needs a 'type'"),
    ({"type": "glossy", "roughnes": 0.2}, "unknown closure parameter"),
    ({"type": "glass", "ior": 0.0}, "ior must be positive"),
    ({"type": "glossy", "roughness": float("nan")}, "must be finite"),
    ({"type": "diffuse", "color": (1, -1, 1)}, "finite and non-negative"),
    ({"type": "glossy", "anisotropy_ratio": 0.0}, "anisotropy_ratio must be in"),
    ({"type": "glossy", "anisotropic_rotation": float("inf")}, "must be finite"),
])
def test_bad_closures_are_clear_errors(bad, match):
    scene = _core.Scene()
    with pytest.raises(ValueError, match=match):
        scene.add_material("surface", closures=[bad])


def test_too_many_lobes_and_missing_textures_are_errors():
    scene = _core.Scene()
    scene.add_material("surface", closures=[{"type": "principled"}] * 3, name="layered")
    with pytest.raises(ValueError, match="'layered' combines more than 8 BSDF lobes"):
        scene.commit()
    scene = _core.Scene()
    scene.add_material("surface", closures=[{"type": "diffuse", "color_texture": 2}], name="textured")
    with pytest.raises(ValueError, match="'textured'.*uses texture 2 but the scene has 0 textures"):
        scene.commit()
