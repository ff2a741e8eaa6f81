"""Tools that run inside Blender or beside it: the command-line renderer (render_in_blender.py), the
add-on installer (install_in_blender.py), the EXR/PNG writer (render_outputs.py), loading the add-on in
a running Blender (blender_addon.py), building a scene spec with bpy (blender_scene.py), and the
microfiber sheen's table fit (fit_microfiber_sheen.py)."""
