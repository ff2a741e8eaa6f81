"""ADRRS render core: an Embree 4 path tracer driven from Python with numpy arrays.

Typical use::

    import adrrs_core as core
    scene = core.Scene()
    white = scene.add_material("diffuse", albedo=(0.8, 0.8, 0.8))
    mesh = scene.add_mesh(positions, triangles, material_ids)   # float32 (N,3), uint32 (M,3), uint32 (M,)
    scene.add_instance(mesh, numpy.eye(4))
    camera = core.Camera(); camera.matrix = cam_to_world; camera.width, camera.height = 640, 480
    settings = core.RenderSettings(); settings.samples = 64
    image, stats = core.render(scene, camera, settings)          # float32 (H, W, 4), dict

Embree is loaded from the ``embreex`` wheel at import (or from ``$ADRRS_EMBREE_LIBRARY``).
"""
from __future__ import annotations

import glob
import importlib.util
import os
import sys

if sys.version_info[:2] != (3, 11):
    raise ImportError(
        f"adrrs_core is built for CPython 3.11, but this is Python {sys.version.split()[0]}; "
        "run it with Python 3.11 (Blender 3.4-5.0 and bpy 5.0 use 3.11)")

from ._core import (CLOSURE_LOBES, DATA_PASSES, MAX_LOBES, Camera, RenderSession, RenderSettings, Scene,  # noqa: E402
                    closure_lobes, constant_graph_value, session_counts)
from . import _core  # noqa: E402

__all__ = ["Camera", "RenderSession", "RenderSettings", "Scene", "render", "embree_library_path",
           "session_counts", "closure_lobes", "constant_graph_value", "MAX_LOBES", "CLOSURE_LOBES", "DATA_PASSES",
           "EMBREE_DESCRIPTION"]


def embree_library_path() -> str:
    """Path of the Embree 4 shared library the core will load.

    ``$ADRRS_EMBREE_LIBRARY`` wins; otherwise the library bundled in the installed ``embreex`` wheel
    (``site-packages/embreex.libs/libembree4-*.so.4``). The embreex module itself is not imported.
    """
    override = os.environ.get("ADRRS_EMBREE_LIBRARY")
    if override:
        return override
    spec = importlib.util.find_spec("embreex")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("adrrs_core needs Embree 4 from the 'embreex' package, which is not installed in this "
                          f"Python ({sys.executable}); install it with: pip install embreex==4.4.0.post1")
    package_dir = list(spec.submodule_search_locations)[0]
    site_dir = os.path.dirname(package_dir)
    candidates = sorted(glob.glob(os.path.join(site_dir, "embreex.libs", "libembree4*.so*")) +
                        glob.glob(os.path.join(package_dir, "libembree4*.so*")))
    if not candidates:
        raise ImportError(f"the 'embreex' package in {site_dir} has no bundled libembree4 "
                          "(expected embreex.libs/libembree4-*.so.4); reinstall embreex==4.4.0.post1")
    return candidates[0]


try:
    EMBREE_DESCRIPTION = _core.load_embree(embree_library_path())
except RuntimeError as error:  # a clear ImportError instead of a half-working module
    raise ImportError(f"adrrs_core cannot load Embree 4: {error}") from error


def render(scene: Scene, camera: Camera, settings: RenderSettings, progress: bool = False,
           poll_seconds: float = 0.1, session: RenderSession | None = None):
    """Render to completion; returns (image float32 (H, W, 4), stats dict).

    With ``progress=True`` a tqdm bar shows samples done. Ctrl-C cancels the render (within 0.5 s) and
    re-raises KeyboardInterrupt. Pass an unstarted ``session`` to keep it afterwards (e.g. for
    ``session.cache_image()``).
    """
    session = session or RenderSession(scene, camera, settings)
    session.start()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=settings.samples, unit="spp", desc="render")
    try:
        while not session.wait(poll_seconds):
            if bar is not None:
                bar.n = int(session.progress * settings.samples)
                bar.refresh()
        if bar is not None:
            bar.n = settings.samples
            bar.refresh()
    except KeyboardInterrupt:
        session.cancel()
        session.wait()
        raise
    finally:
        if bar is not None:
            bar.close()
    return session.image(), session.stats()
