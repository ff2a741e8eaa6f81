"""The stress battery's fast variants (core/tests/stress_cases.py; the long ones run with
`python3 build.py stress`). Each case asserts its own bounds and reference values, and must finish
within 10x what it costs here (measured on 2 shared cores: 0.7 s for adrrs_extremes, at most 0.15 s for
the others), or 60x that on the sanitizer build, which runs 10-30x slower, and this shared machine up to
2x slower again on a busy day (adrrs_extremes took 25.6 s there on 2026-12-18, when raw Embree ran at
half its usual rays per second). The bound is for hangs and gross slowdowns, not for speed."""
import os
import time

import pytest

from stress_cases import CASES

# Seconds measured for each fast case (pytest --durations, this machine, idle); the rest take < 0.05 s.
MEASURED = {"adrrs_extremes": 0.7, "sobol_extremes": 0.45, "image_sizes": 0.15, "scale": 0.15}
SLOWDOWN = 60.0 if os.environ.get("ADRRS_SANITIZED") else 10.0


@pytest.mark.parametrize("name", sorted(CASES))
def test_stress_case_fast(name):
    t0 = time.monotonic()
    CASES[name]("fast")
    seconds = time.monotonic() - t0
    assert seconds < SLOWDOWN * max(MEASURED.get(name, 0.05), 0.1), f"{name} took {seconds:.2f} s"
