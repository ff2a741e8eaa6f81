"""Pixel filters are importance sampled: offsets must follow the filter's shape (chi-square test)."""
import math

import numpy as np
import pytest

import adrrs_core as core
from render_helpers import render_spec


def blackman_harris(x, width):
    t = x / width + 0.5
    w = 0.35875 - 0.48829 * np.cos(2 * np.pi * t) + 0.14128 * np.cos(4 * np.pi * t) - 0.01168 * np.cos(6 * np.pi * t)
    return np.where((t >= 0) & (t <= 1), w, 0.0)


def chi_square_p_value(observed, expected):
    # Cells with expected count < 5 are pooled into one (TESTING.md).
    small = expected < 5
    obs = np.append(observed[~small], observed[small].sum())
    exp = np.append(expected[~small], expected[small].sum())
    keep = exp > 0
    stat = ((obs[keep] - exp[keep]) ** 2 / exp[keep]).sum()
    dof = keep.sum() - 1
    # Wilson-Hilferty normal approximation of the chi-square tail (accurate for dof > 30).
    z = ((stat / dof) ** (1 / 3) - (1 - 2 / (9 * dof))) / math.sqrt(2 / (9 * dof))
    return 0.5 * math.erfc(z / math.sqrt(2))


@pytest.mark.parametrize("width", [1.5, 3.0])
def test_blackman_harris_offsets_follow_the_window(width, rng):
    u = rng.random(1_000_000).astype(np.float32)
    offsets = core._core.testing.sample_pixel_filter("blackman_harris", width, u)
    assert np.abs(offsets).max() <= width / 2
    edges = np.linspace(-width / 2, width / 2, 102)
    observed, _ = np.histogram(offsets, edges)
    fine = np.linspace(-width / 2, width / 2, 101 * 50 + 1)
    density = blackman_harris(fine, width)
    cell_mass = np.add.reduceat(density[:-1], np.arange(0, 101 * 50, 50))
    expected = cell_mass / cell_mass.sum() * u.size
    assert chi_square_p_value(observed, expected) > 0.01 / 2  # two widths tested


def test_box_offsets_are_uniform_over_the_pixel():
    u = np.linspace(0, 1, 1001, endpoint=False, dtype=np.float32)
    offsets = core._core.testing.sample_pixel_filter("box", 1.0, u)
    assert np.allclose(offsets, u - 0.5)


def test_wider_filter_blurs_edges_and_keeps_a_large_emitters_total():
    """Filter importance sampling conserves energy for features much larger than the filter (the shifted
    filters sum to 1 on average over sub-pixel positions); edges spread over more pixels."""
    from test_camera import LE, square_scene
    from scenes.spec import CameraSpec

    spec = square_scene(CameraSpec(np.eye(4), fov=2 * math.atan(0.5), width=64, height=64))
    box, _ = render_spec(spec, samples=256, seed=2)
    bh, _ = render_spec(spec, samples=256, seed=2, pixel_filter="blackman_harris", filter_width=1.5)
    assert abs(bh[..., 0].sum() / box[..., 0].sum() - 1) < 1e-3
    def partial(im):
        return ((im[..., 0] > 0) & (im[..., 0] < LE)).sum()
    assert partial(box) == 0  # the square's edges fall on pixel boundaries here
    assert partial(bh) >= 4 * 32
