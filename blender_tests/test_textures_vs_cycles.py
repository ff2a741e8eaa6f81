"""Image textures against Cycles in each Blender: the Cornell box with an 8-bit sRGB texture on the floor
(Linear, Repeat, twice across) and a float texture on the back wall (Closest, Extend, through a UV Map
node, UVs past the image's edge), rendered by the ADRRS engine and by Cycles with the reference settings.
Statistic as in test_lamps_vs_cycles.py: per 8x8 tile and channel |t| <= 5, image means within 1%."""
import pytest

from blender_helpers import BLENDERS, compare_with_cycles



@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_textured_cornell_box_matches_cycles(runner, tmp_path):
    compare_with_cycles(runner, "textures_vs_cycles.py", tmp_path)


# Cubic and Smart interpolation, which Cycles renders with the cubic B-spline on the CPU, Mirror (Blender
# 3.5+) and Clip extension (scripts/textures_vs_cycles.py's "cubic" case: which Blender gets which). The
# back wall's 6 x 4 texels are large on screen, where bilinear differs from the spline: Cubic and Smart
# rendered as Linear fail 3.4's case (max |t| 10.8); Mirror rendered as Repeat fails 5.0's (8.2).
@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_cubic_and_mirrored_textures_match_cycles(runner, tmp_path):
    compare_with_cycles(runner, "textures_vs_cycles.py", tmp_path, "cubic")


# Box, Sphere and Tube projection (scripts/_textured.py's project_cornell_box): Box on a turned block and
# on a smooth turned sphere with a wide blend, Sphere on the short block and Tube on the floor. Measured
# max |t| 2.6 in 5.0, 3.3 in 3.4; every projection rendered as Flat 10.0 / 10.0. The blend left out moves
# the tile means little (5.2 in 5.0): test_shader_graph.py checks the box weights themselves.
@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_projected_textures_match_cycles(runner, tmp_path):
    compare_with_cycles(runner, "textures_vs_cycles.py", tmp_path, "projection")
