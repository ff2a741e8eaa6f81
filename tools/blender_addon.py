"""Make the ADRRS engine available in a running Blender: the installed add-on when one is enabled, else
this repository's ``addon/`` folder registered under the module name ``adrrs`` (development, tests)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import bpy

REPO_ADDON = Path(__file__).resolve().parent.parent / "addon"


def engine_registered() -> bool:
    # Not RenderSettings.engine's enum items: Blender 5.0 lists only its built-in engines there.
    return any(getattr(cls, "bl_idname", None) == "ADRRS" and getattr(cls, "is_registered", False)
               for cls in bpy.types.RenderEngine.__subclasses__())


def enable_addon(prefer_installed: bool = True) -> str:
    """Register the engine; returns where it came from ('installed' or the repo folder's path)."""
    if prefer_installed:
        for name in ("adrrs", "bl_ext.user_default.adrrs"):
            try:
                import addon_utils
                if addon_utils.check(name)[1] or name in bpy.context.preferences.addons:
                    engine_module()
                    return "installed"
            except Exception:
                pass
        if engine_registered():
            engine_module()
            return "installed"
    if "adrrs" not in sys.modules:
        spec = importlib.util.spec_from_file_location("adrrs", REPO_ADDON / "__init__.py",
                                                      submodule_search_locations=[str(REPO_ADDON)])
        module = importlib.util.module_from_spec(spec)
        sys.modules["adrrs"] = module
        spec.loader.exec_module(module)
    if not engine_registered():
        sys.modules["adrrs"].register()
    engine_module()  # development, tests and the command-line renderer read engine.last_render
    return str(REPO_ADDON)


def engine_module():
    """The add-on's engine module, told to keep the last render's image and statistics (last_render)."""
    for name in ("adrrs.engine", "bl_ext.user_default.adrrs.engine"):
        if name in sys.modules:
            module = sys.modules[name]
            module.keep_last_render = True
            return module
    raise RuntimeError("the ADRRS add-on is not loaded")
