"""The stress battery's fast variants (core/tests/stress_cases.py; the long ones run with
`python3 build.py stress`). Each case asserts its own bounds and reference values."""
import time

import pytest

from stress_cases import CASES


@pytest.mark.parametrize("name", sorted(CASES))
def test_stress_case_fast(name):
    t0 = time.monotonic()
    CASES[name]("fast")
    assert time.monotonic() - t0 < 30.0  # each fast case takes well under a second alone
