"""Blender lamps against Cycles, in each Blender with its own Cycles (their conventions differ: see
addon/lights.py): the Cornell box lit by one lamp (point with and without radius, a scaled and rotated
spot with blend, a sun with an angle through the open ceiling, a scaled rectangle, a disk with spread),
rendered by the ADRRS engine and by Cycles with the reference settings. The *_mirror cases add a perfect
mirror and a sharp glossy block: lamps seen in the mirror (BSDF rays hit them) and glossy highlights
(BSDF hits and light samples weighted by MIS); left to light sampling alone, the mirror shows no lamp.
A negative point lamp beside an area lamp subtracts light, as Cycles does. A point lamp whose nodes give
it a Blackbody colour beside an area lamp with a colour Temperature (5.0; white in 3.4): max |t| 2.3 in
5.0, 3.7 in 3.4; without the lamp's nodes 55 / 51, without the Temperature 52 (5.0).

Statistic as in test_addon_vs_cycles.py: per 8x8 tile and channel, mean per-pixel difference over its
standard error, |t| <= 5 over 192 tiles x channels (a false alarm for a correct pair well under 1%), and
the image means within 1%."""
import pytest

from adrrs_core.image_io import read_exr
from blender_helpers import BLENDERS, assert_matches_cycles

# No spot_mirror: its 5 cm radius makes the mirror's caustic a firefly field in both renderers (the image
# mean is then noise at these sample counts); the spot's hit code is the point lamp's (core/tests/test_lamps.py).
CASES = ["point", "point_sharp", "spot", "sun", "area", "area_disk_spread", "point_mirror", "sun_mirror",
         "area_mirror", "area_and_negative_point", "blackbody"]
LAMPS = {"area_and_negative_point": 2, "blackbody": 2}
SIZE, MAX_DEPTH = 64, 16


def render(runner, renderer, case, tmp_path, samples, seed):
    out = tmp_path / f"{renderer}_{case}.exr"
    r = BLENDERS[runner]("lamps_vs_cycles.py", renderer, case, out, SIZE, samples, MAX_DEPTH, seed)
    if renderer != "cycles":
        assert r["engine"] == "ADRRS" and r["lamps"] == LAMPS.get(case, 1) and r["warnings"] == []
    return read_exr(out)


# The mirror cases test what BSDF rays and MIS do with a lamp, the same core in either Blender; a sharp
# point, a disk with spread and a negative point convert units as the point and the square area do in
# the same Blender. Blender 5.0's runs of those are in --full (the CI's time); each lamp type's units,
# which differ between the Blenders, are checked in both by the other cases.
FULL_IN_BPY5 = {"point_mirror", "sun_mirror", "area_mirror", "point_sharp", "area_disk_spread",
                "area_and_negative_point"}
# The lamp nodes are the same add-on code in either Blender; only 5.0 also has the Temperature.
FULL_IN_BLENDER34 = {"blackbody"}
LAMP_CASES = [pytest.param(case, runner, marks=[pytest.mark.full] if (runner == "bpy5" and case in FULL_IN_BPY5) or
                           (runner == "blender34" and case in FULL_IN_BLENDER34) else [])
              for case in CASES for runner in sorted(BLENDERS)]


@pytest.mark.parametrize("case,runner", LAMP_CASES)
def test_lamp_matches_cycles(runner, case, tmp_path):
    cycles = render(runner, "cycles", case, tmp_path, 256, 1)
    ours = render(runner, "adrrs", case, tmp_path, 512, 7)
    assert ours[..., :3].mean() > 0.01
    assert_matches_cycles(ours, cycles)
