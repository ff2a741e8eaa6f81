"""The README's render command end to end (small): EXR + PNG written, one JSON line with the statistics."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from adrrs_core.image_io import read_exr

ROOT = Path(__file__).resolve().parents[2]


def run_render(tmp_path, *extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "scenes.render_default", "--samples", "4", "--width", "48",
                           "--height", "40", "--out", str(tmp_path), *extra], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    return json.loads(last)


def test_render_writes_exr_png_and_a_json_line(tmp_path):
    result = run_render(tmp_path)
    exr = Path(result["output"])
    assert exr.exists() and Path(result["preview"]).exists()
    image = read_exr(exr)
    assert image.shape == (40, 48, 4) and np.isfinite(image).all() and image[..., :3].mean() > 0.01
    assert result["samples_per_pixel"] == 4 and result["seconds"] > 0
    assert result["stats"]["nonfinite_samples"] == 0 and result["stats"]["rays"] > 0


def test_render_with_adrrs_writes_the_cache_view(tmp_path):
    result = run_render(tmp_path, "--roulette", "adrrs")
    assert Path(result["cache_view"]).exists()
    assert result["stats"]["adrrs"]["training_samples"] >= 1
