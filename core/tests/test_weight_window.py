"""The weight window's arithmetic (weight_window.h) against the formulas of docs/DESIGN.md."""
import numpy as np
import pytest

from adrrs_core import _core


@pytest.mark.parametrize("width", [1.0001, 1.5, 5.0, 50.0, 1e6])
def test_bounds_centre_and_factors(width, rng):
    pixel = 0.37
    lower = 2 * pixel / (1 + width)
    upper = width * lower
    assert np.isclose((lower + upper) / 2, pixel) and np.isclose(upper / lower, width)
    for expected in rng.uniform(0, 3, 200) * pixel:
        kind, q, capped = _core.testing.weight_window_decision(float(expected), pixel, width, 1e-9, 1e9)
        if expected < lower * (1 - 1e-6):
            assert kind == "roulette" and np.isclose(q, expected / lower, rtol=1e-5) and 0 < q < 1
        elif expected > upper * (1 + 1e-6):
            assert kind == "split" and np.isclose(q, expected / upper, rtol=1e-5) and q > 1
        elif lower * (1 + 1e-6) < expected < upper * (1 - 1e-6):
            assert kind == "pass" and q == 1.0
        assert not capped
        # A survivor / copy carries expected / q: roulette lifts it to the lower bound, splitting lowers
        # it to the upper bound (ADRRS.md: "a survivor leaves with weight delta-minus").
        if kind == "roulette":
            assert np.isclose(expected / q, lower, rtol=1e-5)
        if kind == "split":
            assert np.isclose(expected / q, upper, rtol=1e-5)


def test_width_five_rouletts_below_a_third_and_splits_above_five_thirds():
    assert _core.testing.weight_window_decision(0.33, 1.0, 5.0, 0.05, 20.0)[0] == "roulette"
    assert _core.testing.weight_window_decision(0.34, 1.0, 5.0, 0.05, 20.0)[0] == "pass"
    assert _core.testing.weight_window_decision(1.66, 1.0, 5.0, 0.05, 20.0)[0] == "pass"
    assert _core.testing.weight_window_decision(1.67, 1.0, 5.0, 0.05, 20.0)[0] == "split"


def test_caps_clamp_and_report():
    kind, q, capped = _core.testing.weight_window_decision(1e-6, 1.0, 5.0, 0.05, 20.0)
    assert kind == "roulette" and q == pytest.approx(0.05) and capped
    kind, q, capped = _core.testing.weight_window_decision(1e6, 1.0, 5.0, 0.05, 20.0)
    assert kind == "split" and q == pytest.approx(20.0) and capped
