"""The stress battery's fast variants (core/tests/stress_cases.py; the long ones run with
`python3 build.py stress`). Each case asserts its own bounds and reference values."""
import pytest

from stress_cases import CASES


@pytest.mark.parametrize("name", sorted(CASES))
def test_stress_case_fast(name):
    CASES[name]("fast")
