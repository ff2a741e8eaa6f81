"""An HDRI world against Cycles in each Blender: an equirectangular float image (sky gradient, horizon
band, small bright sun) on an Environment Texture rotated by a Mapping node lights the Cornell box's floor
and blocks and is seen directly by the camera. Statistic as in test_lamps_vs_cycles.py: per 8x8 tile and
channel |t| <= 5 (noise-free background tiles compare to float rounding), image means within 1%."""
import pytest

from blender_helpers import BLENDERS, compare_with_cycles


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_hdri_world_matches_cycles(runner, tmp_path):
    compare_with_cycles(runner, "world_vs_cycles.py", tmp_path)


# The Environment Texture's Cubic interpolation (the B-spline, as Cycles 3.4 filters float maps; Cycles 5.0
# filters them sharper, README's known difference, so this runs in 3.4): max |t| 2.7, mean ratio 1.0000;
# rendered as Linear 13.8.
def test_cubic_hdri_world_matches_cycles_34(tmp_path):
    compare_with_cycles("blender34", "world_vs_cycles.py", tmp_path, "cubic")
