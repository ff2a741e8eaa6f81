"""The Cornell box with glossy and glass surfaces: the scene the BSDF-aware ADRRS tests and the glossy
benchmark use.

Tall block: rough gold (GGX, roughness 0.25); short block: smooth glass (IOR 1.5, lifted 1 cm off the
floor so no face is coplanar with it); floor: half diffuse, half blurry glossy (roughness 0.4); back wall:
a red Principled plastic (roughness 0.3). Single-scattering GGX everywhere, so the scene means the same
in the core and in Blender 3.x/4.x (built there with GGX nodes).
"""
from __future__ import annotations

from . import cornell_box
from .spec import MaterialSpec, SceneSpec, trs

GOLD = {"type": "glossy", "color": (1.0, 0.77, 0.34), "roughness": 0.25}
GLASS = {"type": "glass", "color": (1.0, 1.0, 1.0), "roughness": 0.0, "ior": 1.5}
FLOOR = [{"type": "diffuse", "color": (0.725, 0.71, 0.68), "weight": (0.5, 0.5, 0.5)},
         {"type": "glossy", "color": (0.9, 0.9, 0.9), "roughness": 0.4, "weight": (0.5, 0.5, 0.5)}]
PLASTIC = {"type": "principled", "color": (0.63, 0.12, 0.1), "roughness": 0.3}


def build(width: int = 256, height: int = 256) -> SceneSpec:
    base = cornell_box.build(width, height)
    materials = list(base.materials) + [
        MaterialSpec("gold", kind="surface", closures=[GOLD]),
        MaterialSpec("glass", kind="surface", closures=[GLASS]),
        MaterialSpec("glossy_floor", kind="surface", closures=FLOOR),
        MaterialSpec("plastic", kind="surface", closures=[PLASTIC]),
    ]
    gold, glass, floor, plastic = range(len(base.materials), len(materials))
    meshes = []
    for m in base.meshes:
        m = type(m)(m.name, m.positions, m.triangles, m.material_ids.copy())
        if m.name == "floor":
            m.material_ids[:] = floor
        elif m.name == "back":
            m.material_ids[:] = plastic
        meshes.append(m)
    block = next(m for m in meshes if m.name == "block")
    meshes.append(type(block)("gold_block", block.positions, block.triangles, block.material_ids * 0 + gold))
    meshes.append(type(block)("glass_block", block.positions, block.triangles, block.material_ids * 0 + glass))
    objects = [o for o in base.objects if o.name not in ("short_block", "tall_block")]
    objects.append(type(objects[0])("short_block", "glass_block", trs((0.33, -0.28, 0.31), -18.0, (0.6, 0.6, 0.6))))
    objects.append(type(objects[0])("tall_block", "gold_block", trs((-0.34, 0.3, 0.6), 17.0, (0.6, 0.6, 1.2))))
    return SceneSpec("glossy_cornell", materials, meshes, objects, base.camera, base.background)
