"""ADRRS: adjoint-driven Russian roulette and splitting, a path tracer for Blender.

The add-on (engine, export, properties, UI) is Python and bpy; the render core is the ``adrrs_core``
extension module, found by core_loader.py. The same package installs as a legacy add-on (``bl_info``,
Blender 3.4-4.1) and as an extension (``blender_manifest.toml``, Blender 4.2+).
"""

bl_info = {
    "name": "ADRRS Render Engine",
    "author": "ADRRS developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > Render Engine > ADRRS",
    "description": "Path tracer with adjoint-driven Russian roulette and splitting (Vorba & Krivanek 2016)",
    "category": "Render",
}

VERSION = ".".join(map(str, bl_info["version"]))

if "bpy" in locals():  # F8 / reload scripts: pick up edited modules
    import importlib
    # Dependencies first: a module is reloaded after the ones it imports from.
    for _module in (properties, core_loader, images, lights, shader_graphs, materials, world,  # noqa: F821
                    reuse, export, core_bridge, denoise, exr_file, farm, cryptomatte, passes,  # noqa: F821
                    viewport, engine, ui):  # noqa: F821
        importlib.reload(_module)

import bpy  # noqa: E402,F401

from . import (core_bridge, core_loader, cryptomatte, denoise, engine, export, exr_file, farm,  # noqa: E402,F401
               images, lights, materials, passes, properties, reuse, shader_graphs, ui, viewport, world)

_modules = (properties, engine, ui)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
