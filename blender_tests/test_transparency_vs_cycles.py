"""Transparency against Cycles in each Blender (scripts/transparency_vs_cycles.py): a Diffuse + tinted
Transparent pane in front of the box and past its opening, a Principled cut-out by an image's Alpha, a
fence mixed by an image's Color, a cube of Principled Alpha 0.4, Film > Transparent. Statistic as for the
other Cycles comparisons (per 8x8 tile and channel |t| <= 5, image means within 1%), for the colour and,
the same way, for the film's alpha."""
import numpy as np
import pytest

from blender_helpers import BLENDERS, assert_matches_cycles, render_for_comparison, tile_t


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_transparency_matches_cycles(runner, tmp_path):
    def render(renderer, samples, seed):
        return render_for_comparison(runner, "transparency_vs_cycles.py", renderer, tmp_path / f"{renderer}.exr", 64,
                                     samples, 16, seed, tmp_path)

    cycles = render("cycles", 512, 1)
    ours = render("adrrs", 1024, 9)
    assert_matches_cycles(ours, cycles)
    alpha, reference = ours[..., 3:4].astype(np.float64), cycles[..., 3:4].astype(np.float64)
    assert 0.05 < reference.mean() < 0.95  # the film shows both the scene and the empty world
    t = tile_t(alpha - reference, reference=reference)
    assert np.abs(t).max() <= 5.0, f"alpha: max |t| {np.abs(t).max():.2f}"
    assert abs(alpha.mean() / reference.mean() - 1.0) < 0.01
