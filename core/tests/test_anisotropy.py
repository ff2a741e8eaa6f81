"""Anisotropic GGX in a scene (the BSDF itself: test_bsdf.py): the tangent a material's closures align
with, from the mesh's UV tangents, and what happens without one. The glossy quad of test_normal_map.py
under its small light: the highlight stretches along or across the tangent."""
import numpy as np
import pytest

from test_normal_map import close, frame, render_quad

ROUGHNESS = 0.4


def glossy(ratio):
    return [{"type": "glossy", "color": (0.8, 0.8, 0.8), "roughness": ROUGHNESS, "anisotropy_ratio": ratio}]


def test_the_uv_tangent_aligns_the_lobe():
    """alpha_x along a tangent +x equals alpha_y along +y: ratio r along x renders as 1 / r along y (up to
    float rounding), and neither as the isotropic lobe."""
    along_x = render_quad(closures=glossy(0.3), tangents=frame((1.0, 0.0, 0.0)), tangent="uv_map")
    along_y = render_quad(closures=glossy(1 / 0.3), tangents=frame((0.0, 1.0, 0.0)), tangent="uv_map")
    isotropic = render_quad(closures=glossy(1.0), tangents=frame((1.0, 0.0, 0.0)))
    assert close(along_x, along_y)
    assert not close(along_x, isotropic)
    # Turning the tangent a quarter about the normal is the same as giving the other axis.
    turned = render_quad(closures=[{**glossy(0.3)[0], "anisotropic_rotation": 0.25}],
                         tangents=frame((0.0, 1.0, 0.0)), tangent="uv_map")
    assert close(along_x, turned)


def test_without_tangents_the_lobe_is_isotropic():
    """A UV-map tangent on a mesh that has none (Cycles would read a zero tangent) renders isotropic, as
    does a tangent along the normal: no direction in the surface to stretch along."""
    isotropic = render_quad(closures=glossy(1.0))
    assert np.array_equal(render_quad(closures=glossy(0.3), tangents=False, tangent="uv_map"), isotropic)
    assert np.array_equal(render_quad(closures=glossy(0.3), tangents=frame((0.0, 0.0, 1.0)), tangent="uv_map"),
                          isotropic)


def test_an_unknown_tangent_is_a_clear_error():
    from adrrs_core import _core
    with pytest.raises(ValueError, match="tangent"):
        _core.Scene().add_material("surface", closures=glossy(0.5), tangent="diagonal")
