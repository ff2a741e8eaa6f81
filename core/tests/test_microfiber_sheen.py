"""Blender 4+'s microfiber sheen (core/src/microfiber_sheen.h): the core renders the LTC of the committed
table, the table is what tools/fit_microfiber_sheen.py fits, and the Principled BSDF layers the sheen
over everything else. (Sampling against the density, and the furnace: test_bsdf.py's sheen cases.)"""
from __future__ import annotations

import math

import numpy as np
import pytest

from adrrs_core import _core
from tools import fit_microfiber_sheen as fit

TABLE = fit.read_table()


def lookup(mu, roughness):
    """(A, B, R) bilinearly interpolated between the table's nodes at i / 31, as the core should."""
    def coordinate(x):
        x = min(max(x, 0.0), 1.0) * 31
        i = min(int(x), 30)
        return i, x - i
    i, tx = coordinate(mu)
    j, ty = coordinate(roughness)
    t = TABLE
    lo = t[:, j, i] + tx * (t[:, j, i + 1] - t[:, j, i])
    hi = t[:, j + 1, i] + tx * (t[:, j + 1, i + 1] - t[:, j + 1, i])
    return lo + ty * (hi - lo)


def directions(n, seed):
    w = np.random.default_rng(seed).normal(size=(n, 3))
    w[:, 2] = np.abs(w[:, 2])
    return (w / np.linalg.norm(w, axis=1, keepdims=True)).astype(np.float32)


@pytest.mark.parametrize("angle,azimuth,roughness", [(0.0, 0.0, 0.5), (40.0, 0.0, 0.3), (70.0, 2.0, 0.8),
                                                     (85.0, -1.0, 0.12)])
def test_the_core_renders_the_tables_ltc(angle, azimuth, roughness):
    """f cos = colour x R x (1/pi) z (A / |M^-1 w|^2)^2 in the frame whose x axis is the view's tangent
    direction, with (A, B, R) the table's at the view's cosine and the roughness; pdf = the same without
    colour x R. A view turned about the normal (azimuth) turns the lobe with it."""
    t, p = math.radians(angle), azimuth
    wo = (math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t))
    color = (0.9, 0.6, 0.3)
    wi = directions(3000, seed=5)
    got = _core.testing.bsdf_eval([{"type": "sheen", "color": color, "roughness": roughness}], wo, wi, True)
    a, b, r = lookup(math.cos(t), roughness)
    c, s = (1.0, 0.0) if angle == 0.0 else (math.cos(p), math.sin(p))
    local = np.stack([c * wi[:, 0] + s * wi[:, 1], c * wi[:, 1] - s * wi[:, 0], wi[:, 2]], axis=1).astype(np.float64)
    density = fit.ltc_shape(a, b, local)
    np.testing.assert_allclose(got["pdf"], density, rtol=2e-4, atol=1e-7)
    np.testing.assert_allclose(got["f"], density[:, None] * r * np.asarray(color), rtol=2e-4, atol=1e-7)


def test_its_albedo_is_the_tables():
    """Every sample's weight is colour x R: the layer's directional albedo, nothing lost or gained."""
    wo = (math.sin(1.0), 0.0, math.cos(1.0))
    u = np.random.default_rng(2).random((20_000, 3), dtype=np.float32)
    d = _core.testing.bsdf_samples([{"type": "sheen", "color": (1.0, 1.0, 1.0), "roughness": 0.4}], wo, u, True,
                                   (1.0, 0.0, 0.0))
    valid = d["weight"][:, 0] > 0
    assert valid.mean() > 0.999
    np.testing.assert_allclose(d["weight"][valid, 0], lookup(math.cos(1.0), 0.4)[2], rtol=1e-4)


@pytest.mark.parametrize("mu_index,alpha_index", [(9, 15), (22, 6)])
def test_the_table_is_the_fit(mu_index, alpha_index):
    """Refitting a cell (its own seeded walks; the search from the rougher neighbour's committed (A, B),
    as the tool started it) gives the committed values: R exactly (the same walks), A and B to the
    search's tolerance. The cells: a middle one and a smooth, reflective one near grazing."""
    start = TABLE[:2, alpha_index + 1, mu_index]
    a, b, r = fit.fit_cell(mu_index, alpha_index, start)
    committed = TABLE[:, alpha_index, mu_index]
    assert r == pytest.approx(committed[2], rel=1e-5, abs=1e-7)
    assert (a, b) == pytest.approx(tuple(committed[:2]), abs=2e-3)


def test_the_principled_sheen_is_the_top_layer():
    """A Principled BSDF with sheen = the sheen lobe (sheen x tint x the layer) + the BSDF without it dimmed
    by 1 - max over RGB of sheen x tint x R, coat included; the sheen reads its own roughness."""
    wo = (math.sin(1.25), 0.0, math.cos(1.25))
    wi = directions(2000, seed=9)
    base = {"type": "principled", "color": (0.8, 0.3, 0.2), "roughness": 0.4, "coat": 0.5}
    tint, weight, roughness = np.array([0.9, 0.8, 1.0]), 0.7, 0.5
    with_sheen = {**base, "sheen": weight, "sheen_roughness": roughness, "sheen_color": tuple(tint)}
    alone = {"type": "sheen", "color": tuple(tint * weight), "roughness": roughness}
    f = {name: _core.testing.bsdf_eval([c], wo, wi, True)["f"].astype(np.float64)
         for name, c in (("with", with_sheen), ("base", base), ("sheen", alone))}
    r = lookup(math.cos(1.25), roughness)[2]
    below = 1.0 - (weight * tint * r).max()
    np.testing.assert_allclose(f["with"], f["sheen"] + below * f["base"], rtol=1e-4, atol=1e-7)
    assert f["sheen"].max() > 0.05  # the case is not vacuous


def test_bad_sheen_parameters_are_clear_errors():
    with pytest.raises(ValueError, match="sheen_color"):
        _core.testing.bsdf_eval([{"type": "principled", "sheen": 1.0, "sheen_color": (1.0, -1.0, 1.0)}],
                                (0.0, 0.0, 1.0), directions(2, 1), True)
    with pytest.raises(ValueError, match="finite"):
        _core.testing.bsdf_eval([{"type": "principled", "sheen": 1.0, "sheen_roughness": float("nan")}],
                                (0.0, 0.0, 1.0), directions(2, 1), True)
