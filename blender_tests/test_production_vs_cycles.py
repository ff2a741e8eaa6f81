"""The production scene (scenes/production.py: a room with a normal-mapped plank floor, wallpaper, a
coated car-paint sphere, a cushion with sheen, a plant cut out by an image's alpha, an area and a point
lamp, depth of field) against Cycles in each Blender, through the add-on as an artist renders it: 96 x 64,
max depth 16, Cycles 128 samples, ADRRS (roulette adrrs) 256, no warnings.

Statistic as in test_materials_vs_cycles.py: per 8x8 tile and channel |t| <= 5, image means within 1%.
Measured: max |t| 2.5 in 5.0 (mean within 0.2%), 3.2 in 3.4 (0.1%). What each feature adds, in 5.0:
the leaves' alpha ignored 11.5, the coat left out 16.5, the sheen left out 9.0, the normal map left out
5.7 (7.1 in 3.4). Depth of field left out is not seen by this statistic (a blur of a pixel or two averages out
within a tile): test_depth_of_field.py and the bokeh scene check it. Blender 3.x's sphere is uncoated
(its clearcoat is not rendered) and its cushion has 3.x's sheen."""
import pytest

from blender_helpers import BLENDERS, assert_matches_cycles, render_for_comparison


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_production_scene_matches_cycles(runner, tmp_path):
    def render(renderer, samples, seed):
        return render_for_comparison(runner, "production_vs_cycles.py", renderer, tmp_path / f"{renderer}.exr",
                                     96, 64, samples, 16, seed, tmp_path)

    assert_matches_cycles(render("adrrs", 256, 9), render("cycles", 128, 1))
