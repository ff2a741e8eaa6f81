"""Writing a finished render: the EXR (settings and statistics in its header) and an sRGB PNG preview.
No bpy here, so ``build.py`` can finish what a Blender binary could not write itself."""
from __future__ import annotations

import json
from pathlib import Path


# Blender's name of the image before denoising (addon/passes.py NOISY_IMAGE; not imported: no bpy here).
NOISY_IMAGE = "Noisy Image"


def write_outputs(out: Path, image, attributes: dict, layers: dict | None = None, noisy=None) -> None:
    """layers: pass name -> (channel letters, (H, W, channels)), written as channels "<name>.<letter>";
    noisy: the image before denoising (the EXR's "Noisy Image" layer and <out>_noisy.png), or None."""
    from adrrs_core.image_io import write_exr, write_png_preview

    layers = dict(layers or {})
    if noisy is not None:
        layers[NOISY_IMAGE] = ("RGBA", noisy)
        write_png_preview(Path(out).with_name(Path(out).stem + "_noisy.png"), noisy)
    write_exr(out, image, attributes, layers)
    write_png_preview(Path(out).with_suffix(".png"), image)


def finish_handoff(handoff: Path) -> None:
    """Write the EXR and PNG of an image a Blender binary handed over as .npz, then delete the .npz."""
    import numpy as np

    handoff = Path(handoff)
    with np.load(handoff) as data:
        image, attributes = data["image"], json.loads(str(data["attributes"]))
        layers = {key[len("layer "):].rpartition("|")[0]: (key.rpartition("|")[2], data[key])
                  for key in data.files if key.startswith("layer ")}
        noisy = data["noisy"] if "noisy" in data.files else None
    write_outputs(handoff.with_suffix(".exr"), image, attributes, layers, noisy)
    handoff.unlink()
