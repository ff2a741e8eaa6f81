"""Writing a finished render: the EXR (settings and statistics in its header) and an sRGB PNG preview.
No bpy here, so ``build.py`` can finish what a Blender binary could not write itself."""
from __future__ import annotations

import json
from pathlib import Path


def write_outputs(out: Path, image, attributes: dict) -> None:
    from adrrs_core.image_io import write_exr, write_png_preview

    write_exr(out, image, attributes)
    write_png_preview(Path(out).with_suffix(".png"), image)


def finish_handoff(handoff: Path) -> None:
    """Write the EXR and PNG of an image a Blender binary handed over as .npz, then delete the .npz."""
    import numpy as np

    handoff = Path(handoff)
    with np.load(handoff) as data:
        image, attributes = data["image"], json.loads(str(data["attributes"]))
    write_outputs(handoff.with_suffix(".exr"), image, attributes)
    handoff.unlink()
