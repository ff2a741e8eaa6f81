"""Fixtures for the core's tests (helpers live in render_helpers.py)."""
import numpy as np
import pytest


@pytest.fixture
def rng():
    """A fixed-seed generator: test inputs are reproducible."""
    return np.random.default_rng(12345)
