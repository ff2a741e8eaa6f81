"""Fixtures for the core's tests (helpers live in render_helpers.py)."""
import os

import numpy as np
import pytest


def pytest_collection_modifyitems(config, items):
    if os.environ.get("ADRRS_SANITIZED") != "1":
        return
    for item in items:
        for marker in ("statistical", "long_paths"):
            if item.get_closest_marker(marker):
                item.add_marker(pytest.mark.skip(reason=f"{marker}: not run on the sanitizer build (see pytest.ini)"))


@pytest.fixture
def rng():
    """A fixed-seed generator: test inputs are reproducible."""
    return np.random.default_rng(12345)
