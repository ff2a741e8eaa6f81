"""Shared helpers for the core's tests: build a scene spec into the core and render it."""
from __future__ import annotations

import numpy as np
import adrrs_core as core
from scenes.spec import to_core


def make_settings(**fields) -> core.RenderSettings:
    settings = core.RenderSettings()
    for name, value in fields.items():
        setattr(settings, name, value)
    return settings


def render_spec(spec, width=None, height=None, **settings):
    scene, camera = to_core(spec, width, height)
    return core.render(scene, camera, make_settings(**settings))


def mean_and_standard_error(values: np.ndarray):
    """Mean of independent per-pixel estimates and its standard error."""
    v = np.asarray(values, dtype=np.float64).ravel()
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size))
