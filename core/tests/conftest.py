"""Fixtures for the core's tests (helpers live in render_helpers.py)."""
import os

import numpy as np
import pytest


def pytest_collection_modifyitems(config, items):
    if os.environ.get("ADRRS_SANITIZED") != "1":
        return
    skip = pytest.mark.skip(reason="statistical comparison: not run on the sanitizer build (see pytest.ini)")
    for item in items:
        if item.get_closest_marker("statistical"):
            item.add_marker(skip)


@pytest.fixture
def rng():
    """A fixed-seed generator: test inputs are reproducible."""
    return np.random.default_rng(12345)
