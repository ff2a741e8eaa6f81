"""Object > Visibility against Cycles in each Blender (scripts/visibility_vs_cycles.py): a holdout block
(RGB and alpha 0 where the camera sees it), a block hidden from the camera, a block that casts no
shadow, a block hidden from diffuse rays, and a black block a floor mirror does not show (hidden from
glossy rays). Statistic as for the other Cycles comparisons (per 8x8 tile |t| <= 5, means within 1%), on
RGB and also on alpha, where a holdout shows."""
import numpy as np
import pytest

from blender_helpers import BLENDERS, render_for_comparison, assert_matches_cycles, tile_t



# Each Blender's visibility flags are exported as test_export.py checks; the rays that honour them are the
# core's in either: Blender 5.0 renders the holdout here and the other cases in --full (the CI's time).
VISIBILITY_CASES = [pytest.param(runner, case, marks=[pytest.mark.full] if runner == "bpy5" and case != "holdout_camera"
                                 else []) for runner in sorted(BLENDERS)
                    for case in ("holdout_camera", "shadow", "diffuse", "glossy")]


@pytest.mark.parametrize("runner,case", VISIBILITY_CASES)
def test_visibility_matches_cycles(runner, case, tmp_path):
    def render(renderer, samples, seed):
        return render_for_comparison(runner, "visibility_vs_cycles.py", renderer, tmp_path / f"{renderer}.exr",
                                     samples, 16, seed, case=case)

    cycles = render("cycles", 512, 1)
    ours = render("adrrs", 512, 5)
    assert_matches_cycles(ours, cycles)
    if case == "holdout_camera":
        hole = cycles[..., 3] < 0.01
        assert hole.mean() > 0.02  # the short block is a hole in Cycles' alpha ...
        assert np.abs(ours[..., 3] - cycles[..., 3]).mean() < 0.01  # ... and in ours (edges differ by noise)
        ours_hole = ours[..., 3] == 0.0  # every sample on the holdout: nothing else may show there
        assert ours_hole.sum() >= 0.5 * hole.sum() and np.all(ours[ours_hole][:, :3] == 0.0)
        t = tile_t(ours[..., 3:4].astype(np.float64) - cycles[..., 3:4], reference=cycles[..., 3:4])
        assert np.abs(t).max() <= 5.0
