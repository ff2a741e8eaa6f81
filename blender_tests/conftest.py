"""Shared fixtures of the in-Blender tests: Cycles reference renders, made once per test session."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import CORNELL_CYCLES_SAMPLES, CORNELL_SIZE, MAX_DEPTH, run_bpy_module


@pytest.fixture(scope="session")
def cycles_cornell(tmp_path_factory):
    out = tmp_path_factory.mktemp("cycles") / "cornell_box.exr"
    run_bpy_module("cycles_reference.py", "cornell_box", out, CORNELL_SIZE, CORNELL_SIZE, CORNELL_CYCLES_SAMPLES,
                   MAX_DEPTH, 1)
    image = read_exr(out)
    assert image.shape == (CORNELL_SIZE, CORNELL_SIZE, 4)
    return image
