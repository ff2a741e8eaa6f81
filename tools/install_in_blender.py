"""Install and enable the packaged ADRRS add-on zip in this Blender's user profile (`build.py install`).

Blender 4.2+: as an extension in the user repository (Blender installs the bundled wheels);
Blender 3.4-4.1: as a legacy add-on (the wheels are unpacked by the add-on itself, done here once so a
farm node's first render does not pay for it). Then the render core is loaded once to prove it works and
the preferences are saved. Prints one line 'ADRRS_INSTALLED <json>'."""
import json
import sys

import bpy

archive = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else sys.argv[-1]
if bpy.app.version >= (4, 2, 0):
    result = bpy.ops.extensions.package_install_files(filepath=archive, repo="user_default", enable_on_install=True)
    module = "bl_ext.user_default.adrrs"
else:
    result = bpy.ops.preferences.addon_install(filepath=archive, overwrite=True)
    module = "adrrs"
    if "FINISHED" in result:
        result = bpy.ops.preferences.addon_enable(module=module)
if "FINISHED" not in result:
    raise SystemExit(f"installing {archive} failed: {result}")
addon = sys.modules[module]
core = addon.core_loader.core()
bpy.ops.wm.save_userpref()
print("ADRRS_INSTALLED " + json.dumps({"module": module, "blender": bpy.app.version_string,
                                       "addon_dir": addon.core_loader.ADDON_DIR, "core": core.__file__,
                                       "embree": core.EMBREE_DESCRIPTION}), flush=True)
