"""The core must work inside Blender processes that already hold another Embree with the same symbol
names (bpy 5.0 ships libembree4.so.4; Debian's Blender 3.4 links libembree3), and leave Blender's own
renderer working. The furnace result is checked against its analytic value (4 standard errors)."""
import pytest

from blender_helpers import run_blender_binary, run_bpy_module


def check_furnace(result):
    assert result["nonfinite"] == 0
    assert result["standard_error"] < 0.005 * result["expected"]
    assert abs(result["mean"] - result["expected"]) <= 4 * result["standard_error"], result
    assert result["cycles_rendered"]


@pytest.mark.parametrize("order", ["bpy-first", "core-first"])
def test_core_inside_bpy_module(order):
    result = run_bpy_module("core_beside_blender_embree.py", order)
    assert result["blender"].startswith("5.0")
    check_furnace(result)
    libraries = result["libraries"]
    # Both Embree 4 libraries are loaded side by side: Blender's and embreex's.
    assert any("embreex.libs" in lib for lib in libraries), libraries
    assert any("bpy" in lib and "embreex" not in lib for lib in libraries), libraries


def test_core_inside_blender_binary():
    result = run_blender_binary("core_beside_blender_embree.py", "bpy-first")
    check_furnace(result)
    assert any("embreex.libs" in lib for lib in result["libraries"]), result["libraries"]
