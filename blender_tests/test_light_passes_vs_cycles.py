"""Light passes against Cycles' same passes, in both Blenders: the Cornell box (diffuse only) and the glossy
Cornell box (Principled plastic and gold, rough glass, a glossy floor), 48 x 48, 256 samples, max depth 8,
rendered by Cycles and by the ADRRS add-on into multilayer EXR files Blender writes, under the names that
Blender uses (3.4: DiffDir, ..., Emit, Env; 5.0: Diffuse Direct, ..., Emission, Environment).

- Ours add up: Combined = the Colors x (Direct + Indirect) + Emission + Environment per pixel (float
  rounding of the file's 32-bit floats).
- Light: each kind's Color x Direct and Color x Indirect (the light itself, whatever either renderer
  calls colour) per 8x8 tile within |t| <= 5 of Cycles' (blender_helpers.tile_t: the per-pixel
  difference over its standard error), and the image means within 5 standard errors of their difference.
- Colors: Diffuse Color in both, and Glossy/Transmission Color in 3.4, are the shader's colour weights
  as in Cycles: equal per pixel for 3/4 of the pixels (edges mix two surfaces at random). Blender 4+'s
  Cycles weights its Glossy Color by the lobe's Fresnel albedo; ours keeps 3.4's colour weights (the
  light passes above are the same either way), so 5.0's Glossy Color is not compared."""
import numpy as np
import pytest

from blender_helpers import BLENDERS, tile_t
from test_passes_vs_cycles import read_passes

KINDS = (("Diffuse", "Diff"), ("Glossy", "Gloss"), ("Transmission", "Trans"))


def names(blender):
    """{(kind, part): pass name} and the (emission, environment) names in this Blender."""
    short = blender == "blender34"
    kinds = {(kind, part): (f"{s}{part[:3]}" if short else f"{kind} {part}")
             for kind, s in KINDS for part in ("Direct", "Indirect", "Color")}
    return kinds, (("Emit", "Env") if short else ("Emission", "Environment"))


# The plain box's diffuse light is in the glossy box too: by default the glossy box, both with --full.
@pytest.mark.parametrize("scene", [pytest.param("cornell_box", marks=pytest.mark.full), "glossy_cornell"])
@pytest.mark.parametrize("blender", sorted(BLENDERS))
def test_light_passes_match_cycles(blender, scene, tmp_path):
    run = BLENDERS[blender]
    cycles = read_passes(run("light_passes_vs_cycles.py", "cycles", scene, tmp_path / "cycles.exr", 256, 48)["output"])
    report = run("light_passes_vs_cycles.py", "classic", scene, tmp_path / "adrrs.exr", 256, 48)
    ours = read_passes(report["output"])
    kinds, (emission, environment) = names(blender)
    wanted = {"Combined", emission, environment, *kinds.values()}
    assert set(ours) == wanted and wanted <= set(cycles)
    if blender == "blender34":
        assert wanted - {"Combined"} <= set(report["sockets"])

    total = ours[emission] + ours[environment]
    for kind, _ in KINDS:
        colour = ours[kinds[kind, "Color"]]
        total = total + colour * (ours[kinds[kind, "Direct"]] + ours[kinds[kind, "Indirect"]])
    combined = ours["Combined"][..., :3]
    assert np.abs(total - combined).max() <= 1e-5 * combined.max()

    for kind, _ in KINDS:
        for part in ("Direct", "Indirect"):
            light = {who: p[kinds[kind, part]] * p[kinds[kind, "Color"]] for who, p in (("ours", ours),
                                                                                        ("cycles", cycles))}
            t = tile_t((light["ours"] - light["cycles"]).astype(np.float64), reference=light["cycles"])
            assert np.abs(t).max() <= 5.0, (kind, part, np.abs(t).max())
            # The image means: within 5 standard errors of their difference, the pixels as independent
            # estimates. (A fixed 5% was 1.2 of those on the glossy box's Glossy Indirect, whose image
            # mean varies by 2% between seeds: two Cycles seeds differed by 4.6% there.)
            pixel = (light["ours"] - light["cycles"]).astype(np.float64).sum(axis=2).ravel()
            assert abs(pixel.mean()) <= 5 * pixel.std(ddof=1) / np.sqrt(pixel.size) + 1e-7, \
                (kind, part, light["ours"].mean(), light["cycles"].mean())
        if kind == "Diffuse" or blender == "blender34":
            diff = np.abs(ours[kinds[kind, "Color"]] - cycles[kinds[kind, "Color"]]).max(axis=2)
            assert np.mean(diff < 1e-4) >= 0.75, (kind, np.percentile(diff, [50, 75, 90]))
    t = tile_t((ours[emission] - cycles[emission]).astype(np.float64), reference=cycles[emission])
    assert np.abs(t).max() <= 5.0
    assert not ours[environment].any() and not cycles[environment].any()  # closed boxes: no world in view
