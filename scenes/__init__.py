"""Scene builders shared by the README's render command, the tests and the benchmarks.

Each builder returns a :class:`scenes.spec.SceneSpec` (plain numpy data), which ``scenes.spec.to_core``
turns into an ``adrrs_core`` scene and camera. ``SCENES`` lists them (the modules beside ``spec``).
"""

SCENES = ("bokeh", "cornell_box", "dense_box", "furnace", "glossy_cornell", "two_rooms")
