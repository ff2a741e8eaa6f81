"""Scene builders shared by the README's render command, the tests and the benchmarks.

Each builder returns a :class:`scenes.spec.SceneSpec` (plain numpy data), which ``scenes.spec.to_core``
turns into an ``adrrs_core`` scene and camera, with ``build()``. A scene made of Blender's own nodes
(image textures, normal maps, coats...) exists only inside Blender: its module has
``build_in_blender()`` instead, and the core gets it through the add-on's export. ``SCENES`` lists them
(the modules beside ``spec``).
"""

SCENES = ("bokeh", "cornell_box", "dense_box", "furnace", "glossy_cornell", "production", "two_rooms")


def built_in_blender(module) -> bool:
    """Whether a scene module builds its scene with bpy (build_in_blender) rather than as a SceneSpec."""
    return hasattr(module, "build_in_blender")
