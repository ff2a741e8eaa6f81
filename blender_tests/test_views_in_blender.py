"""ADRRS Views through the add-on, in both Blenders: View Layer -> Passes -> ADRRS Views on, F12 into a
multilayer EXR Blender writes, the two rooms seen from outside (the known answer of
core/tests/test_adrrs_views.py: the room lit only through the gap splits more and survives less than the
lit room; margins of 4 standard errors of the difference, pixels as independent estimates, fixed seed).
In Blender 3.4 the compositor's Render Layers node offers every view as a socket."""
import numpy as np
import pytest

from blender_helpers import BLENDERS
from test_passes_vs_cycles import read_passes

VIEWS = ("ADRRS Adjoint", "ADRRS Pixel Estimate", "ADRRS Split Factor", "ADRRS Survival", "ADRRS Tree Size",
         "ADRRS Fallbacks")


def lit_and_unlit(values):
    h, w = values.shape[:2]
    return values[4:h - 4, 4:w // 2 - 4].ravel(), values[4:h - 4, w // 2 + 4:w - 4].ravel()


def separation(a, b):
    return (a.mean() - b.mean()) / np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)


@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_views_come_out_of_blender(blender, tmp_path):
    report = BLENDERS[blender]("views_in_blender.py", tmp_path / "views.exr", 64, "ADRRS")
    passes = read_passes(report["output"])
    assert set(passes) == {"Combined", *VIEWS}
    assert passes["ADRRS Adjoint"].shape == (32, 64, 3) and passes["ADRRS Split Factor"].shape == (32, 64, 1)
    if blender == "blender34":
        assert set(VIEWS) <= set(report["sockets"])
    # Blender's rows run bottom to top; the lit room stays on the left.
    lit, unlit = lit_and_unlit(passes["ADRRS Split Factor"][..., 0])
    assert separation(unlit, lit) > 4.0, (lit.mean(), unlit.mean())
    lit, unlit = lit_and_unlit(passes["ADRRS Survival"][..., 0])
    assert separation(lit, unlit) > 4.0, (lit.mean(), unlit.mean())
    lit, unlit = lit_and_unlit(passes["ADRRS Adjoint"].mean(axis=2))
    assert lit.mean() > 5 * unlit.mean()
    assert passes["ADRRS Tree Size"].min() >= 1.0
    # Fallbacks are rare in this well-trained scene, but a pixel's share is a ratio of small counts (one
    # fallback in 12 decisions is 0.083), so the image's share is bounded, not the worst pixel's. Over
    # seeds 5-10 and both sample patterns the mean share was 0.0016-0.010, the 99th percentile
    # 0.018-0.065 and the worst pixel 0.033-0.117 (a bound of 0.05 on that passed seed 5 by luck).
    fallbacks = passes["ADRRS Fallbacks"][..., 0]
    assert 0.0 <= fallbacks.min() and fallbacks.mean() < 0.02 and np.percentile(fallbacks, 99) < 0.15, \
        (fallbacks.mean(), np.percentile(fallbacks, 99), fallbacks.max())
