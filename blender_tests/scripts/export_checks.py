"""Checks of the add-on's export inside Blender (the bpy 5.0 module or `blender -b` 3.4): materials to
closures, instances and visibility, normals and UVs, the world, the camera, and what re-renders reuse.
Usage: export_checks.py CHECK TMPDIR; facts as JSON, assertions in test_export.py."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from addon_checks import cornell, render  # noqa: E402
from tools.blender_addon import enable_addon, engine_module  # noqa: E402
from tools.blender_scene import node_material  # noqa: E402

checks = _bootstrap.Checks()
check = checks.add


def _export(scene):
    from importlib import import_module
    export = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".export")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return export.export_scene(depsgraph)


def _principled(name, base, emission=(0, 0, 0), strength=0.0, metallic=0.0):
    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    node = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    node.inputs["Base Color"].default_value = (*base, 1.0)
    emission_socket = node.inputs.get("Emission Color") or node.inputs["Emission"]
    emission_socket.default_value = (*emission, 1.0)
    node.inputs["Emission Strength"].default_value = strength
    node.inputs["Metallic"].default_value = metallic
    return mat


@check
def materials(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    mats = {}
    mats["principled"] = _principled("principled", (0.2, 0.4, 0.6))
    mats["principled_emit"] = _principled("principled_emit", (0.5, 0.5, 0.5), (1.0, 0.5, 0.25), 4.0)
    mats["principled_metal"] = _principled("principled_metal", (0.9, 0.9, 0.9), metallic=1.0)

    def diffuse(tree):
        n = tree.nodes.new("ShaderNodeBsdfDiffuse")
        n.inputs["Color"].default_value = (0.1, 0.2, 0.3, 1)
        return n

    def emission(tree):
        n = tree.nodes.new("ShaderNodeEmission")
        n.inputs["Color"].default_value = (1, 1, 0.5, 1)
        n.inputs["Strength"].default_value = 3.0
        return n

    def mix(tree):
        m = tree.nodes.new("ShaderNodeMixShader")
        m.inputs["Fac"].default_value = 0.25
        tree.links.new(diffuse(tree).outputs[0], m.inputs[1])
        tree.links.new(emission(tree).outputs[0], m.inputs[2])
        return m

    def add(tree):
        a = tree.nodes.new("ShaderNodeAddShader")
        tree.links.new(diffuse(tree).outputs[0], a.inputs[0])
        tree.links.new(emission(tree).outputs[0], a.inputs[1])
        return a

    def glossy(tree):
        n = tree.nodes.new("ShaderNodeBsdfGlossy")
        n.inputs["Roughness"].default_value = 0.3
        return n

    def unsupported(tree):
        n = tree.nodes.new("ShaderNodeBsdfHair")  # (Translucent was this until it was rendered)
        n.name = "WaxyNode"
        return n

    def glass(tree):
        n = tree.nodes.new("ShaderNodeBsdfGlass")
        n.distribution = "GGX"  # (3.4's default is Beckmann)
        n.inputs["IOR"].default_value = 1.33
        n.inputs["Roughness"].default_value = 0.1
        return n

    def rough_image(tree):  # glossy with an image on roughness and an object-space normal map
        n = tree.nodes.new("ShaderNodeBsdfGlossy")
        img = image("roughness_image")
        img.colorspace_settings.name = "Non-Color"
        tree.links.new(image_node(tree, img).outputs["Color"], n.inputs["Roughness"])
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        normal_map.name = "MyNormalMap"
        normal_map.space = "OBJECT"
        tree.links.new(image_node(tree, img).outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs[0], n.inputs["Normal"])
        return n

    def bumped(tree):  # glass with an inverted Bump over a tangent-space Normal Map, and a noise-driven Bump
        n = glass(tree)
        bump = tree.nodes.new("ShaderNodeBump")
        bump.invert = True
        bump.inputs["Strength"].default_value, bump.inputs["Distance"].default_value = 0.8, 0.5
        height = image("height_image")
        height.colorspace_settings.name = "Non-Color"
        tree.links.new(image_node(tree, height).outputs["Color"], bump.inputs["Height"])
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        tree.links.new(image_node(tree, height).outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs[0], bump.inputs["Normal"])
        tree.links.new(bump.outputs[0], n.inputs["Normal"])
        return n

    def noise_bump(tree):  # a Noise-driven Bump over a Normal Map whose Color is a MixRGB of an image
        n = diffuse(tree)
        bump = tree.nodes.new("ShaderNodeBump")
        tree.links.new(tree.nodes.new("ShaderNodeTexNoise").outputs[0], bump.inputs["Height"])
        mix = tree.nodes.new("ShaderNodeMixRGB")
        tree.links.new(image_node(tree, image("normal_image")).outputs["Color"], mix.inputs["Color1"])
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        tree.links.new(mix.outputs[0], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs[0], bump.inputs["Normal"])
        tree.links.new(bump.outputs[0], n.inputs["Normal"])
        return n

    def attribute_bump(tree):  # a Bump whose Height is a node the graphs do not have
        n = diffuse(tree)
        bump = tree.nodes.new("ShaderNodeBump")
        bump.name = "AttributeBump"
        tree.links.new(tree.nodes.new("ShaderNodeTexIES").outputs["Fac"], bump.inputs["Height"])
        tree.links.new(bump.outputs[0], n.inputs["Normal"])
        return n

    def cutout(tree):  # Principled with an image's Alpha output on its Alpha
        p = tree.nodes.new("ShaderNodeBsdfPrincipled")
        tree.links.new(image_node(tree, image("leaf_image")).outputs["Alpha"], p.inputs["Alpha"])
        return p

    def ghost(tree):  # Principled Alpha 0.4
        p = tree.nodes.new("ShaderNodeBsdfPrincipled")
        p.inputs["Alpha"].default_value = 0.4
        return p

    def fence(tree):  # Mix of Transparent and Diffuse by an image's Color
        m = tree.nodes.new("ShaderNodeMixShader")
        tree.links.new(image_node(tree, image("mask_image")).outputs["Color"], m.inputs["Fac"])
        t = tree.nodes.new("ShaderNodeBsdfTransparent")
        t.inputs["Color"].default_value = (0.5, 0.6, 0.7, 1.0)
        tree.links.new(t.outputs[0], m.inputs[1])
        tree.links.new(diffuse(tree).outputs[0], m.inputs[2])
        return m

    def glowing(tree):  # an Emission node whose Color is an image, at strength 4
        n = tree.nodes.new("ShaderNodeEmission")
        n.inputs["Strength"].default_value = 4.0
        tree.links.new(image_node(tree, image("glow_image")).outputs["Color"], n.inputs["Color"])
        return n

    def crowded(tree):  # Principled BSDFs weighted 0.8, 0.1, 0.1 need 12 lobes: one 0.1 is left out
        a, b = tree.nodes.new("ShaderNodeMixShader"), tree.nodes.new("ShaderNodeMixShader")
        a.inputs["Fac"].default_value, b.inputs["Fac"].default_value = 0.2, 0.5
        tree.links.new(tree.nodes.new("ShaderNodeBsdfPrincipled").outputs[0], a.inputs[1])
        tree.links.new(b.outputs[0], a.inputs[2])
        tree.links.new(tree.nodes.new("ShaderNodeBsdfPrincipled").outputs[0], b.inputs[1])
        tree.links.new(tree.nodes.new("ShaderNodeBsdfPrincipled").outputs[0], b.inputs[2])
        return a

    def textured(tree):
        n = diffuse(tree)
        tex = tree.nodes.new("ShaderNodeTexChecker")
        tree.links.new(tex.outputs["Color"], n.inputs["Color"])
        return n

    def noisy(tree):  # a node the graph compiler does not know: the colour's own value, warned
        n = diffuse(tree)
        noise = tree.nodes.new("ShaderNodeTexSky")
        noise.name = "MyAttribute"
        tree.links.new(noise.outputs["Color"], n.inputs["Color"])
        return n

    def brushed(tree):  # anisotropy -0.5 along a Tangent node's UV map (naming another map: warned)
        n = tree.nodes.new("ShaderNodeBsdfGlossy" if bpy.app.version >= (4, 0) else "ShaderNodeBsdfAnisotropic")
        n.inputs["Anisotropy"].default_value, n.inputs["Rotation"].default_value = -0.5, 0.2
        t = tree.nodes.new("ShaderNodeTangent")
        t.direction_type, t.uv_map = "UV_MAP", "OtherUVs"
        tree.links.new(t.outputs["Tangent"], n.inputs["Tangent"])
        return n

    def brushed_odd(tree):  # Principled Anisotropic 0.5 along a node the tangent cannot be: warned, radial Z
        n = tree.nodes.new("ShaderNodeBsdfPrincipled")
        n.inputs["Anisotropic"].default_value = 0.5
        xyz = tree.nodes.new("ShaderNodeCombineXYZ")
        xyz.name = "OddTangent"
        tree.links.new(xyz.outputs[0], n.inputs["Tangent"])
        return n

    def attribute_missing(tree):  # an Attribute the mesh lacks: reads 0, warned per mesh
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        a = tree.nodes.new("ShaderNodeAttribute")
        a.attribute_name = "nonexistent"
        tree.links.new(a.outputs["Color"], d.inputs["Color"])
        return d

    def attribute_object(tree):  # an object's attribute: not supported, warned, the unconnected colour
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        a = tree.nodes.new("ShaderNodeAttribute")
        a.attribute_type, a.attribute_name = "OBJECT", "color"
        tree.links.new(a.outputs["Color"], d.inputs["Color"])
        return d

    def image(name, width=4, height=2):
        img = bpy.data.images.new(name, width, height)
        img.pixels.foreach_set(np.full(width * height * 4, 0.5, np.float32))
        return img

    def image_node(tree, img, interpolation="Linear", extension="REPEAT"):
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image, tex.interpolation, tex.extension = img, interpolation, extension
        return tex

    def principled_image(tree):
        p = tree.nodes.new("ShaderNodeBsdfPrincipled")
        p.inputs["Metallic"].default_value = 0.0
        tree.links.new(image_node(tree, image("base_image")).outputs["Color"], p.inputs["Base Color"])
        return p

    def mapped_image(tree):
        n = diffuse(tree)
        tex = image_node(tree, image("mapped_image"), "Cubic", "CLIP")
        tex.projection = "BOX"
        tex.projection_blend = 0.25
        mapping = tree.nodes.new("ShaderNodeMapping")
        mapping.name = "MyMapping"
        tree.links.new(mapping.outputs[0], tex.inputs["Vector"])
        tree.links.new(tex.outputs["Color"], n.inputs["Color"])
        return n

    def missing_image(tree):
        n = diffuse(tree)
        tex = image_node(tree, None)
        tree.links.new(tex.outputs["Color"], n.inputs["Color"])
        return n

    def mixed_image(tree):  # half textured diffuse, half emission
        m = tree.nodes.new("ShaderNodeMixShader")
        m.inputs["Fac"].default_value = 0.5
        d = tree.nodes.new("ShaderNodeBsdfDiffuse")
        tree.links.new(image_node(tree, image("mixed_image")).outputs["Color"], d.inputs["Color"])
        tree.links.new(d.outputs[0], m.inputs[1])
        tree.links.new(emission(tree).outputs[0], m.inputs[2])
        return m

    for name, build in (("diffuse", diffuse), ("emission", emission), ("mix", mix), ("add", add),
                        ("glossy", glossy), ("unsupported", unsupported), ("glass", glass),
                        ("rough_image", rough_image), ("bumped", bumped), ("noise_bump", noise_bump),
                        ("attribute_bump", attribute_bump),
                        ("cutout", cutout), ("ghost", ghost), ("fence", fence), ("glowing", glowing),
                        ("crowded", crowded),
                        ("textured", textured), ("noisy", noisy), ("principled_image", principled_image),
                        ("mapped_image", mapped_image), ("missing_image", missing_image),
                        ("mixed_image", mixed_image), ("brushed", brushed), ("brushed_odd", brushed_odd),
                        ("attribute_missing", attribute_missing), ("attribute_object", attribute_object)):
        mats[name] = node_material(name, build)
    for i, (name, mat) in enumerate(mats.items()):
        mesh = bpy.data.meshes.new(f"m_{name}")
        mesh.from_pydata([(i, 0, 5), (i + 0.5, 0, 5), (i, 0.5, 5)], [], [(0, 1, 2)])
        mesh.materials.append(mat)
        obj = bpy.data.objects.new(f"o_{name}", mesh)
        scene.collection.objects.link(obj)
    for obj in scene.objects:  # textures need UVs to be looked up
        if obj.type == "MESH" and obj.name.startswith("o_") and not obj.data.uv_layers:
            obj.data.uv_layers.new(name="UVMap")
    bare = bpy.data.meshes.new("m_bare")  # a textured material on a mesh without a UV map: warned
    bare.from_pydata([(0, 2, 5), (0.5, 2, 5), (0, 2.5, 5)], [], [(0, 1, 2)])
    bare.materials.append(mats["principled_image"])
    scene.collection.objects.link(bpy.data.objects.new("bare", bare))
    exported = _export(scene)
    def texture(index):
        if index is None:
            return None
        t = exported.textures[index]
        return {"name": t.name, "shape": list(t.pixels.shape), "dtype": str(t.pixels.dtype), "srgb": t.srgb,
                "wrap": t.wrap, "filter": t.filter}

    def graph(source):  # a GraphRef's ops, images by name
        if not hasattr(source, "nodes"):
            return None
        return [n["op"] if n["op"] != "image" else
                f"image:{n['image'].image.name}" + (f":{n['mode']}" if n.get("mode", "flat") != "flat" else "")
                for n in source.nodes]

    described = {m.name: {"kind": m.kind, "emission": list(m.emission),
                          "closures": [{"type": c.type, "weight": list(c.weight), "color": list(c.color),
                                        "roughness": c.roughness, "params": {k: (list(v) if isinstance(v, tuple)
                                                                                else v) for k, v in c.params.items()},
                                        "texture": texture(c.color_texture_index), "coverage": c.coverage,
                                        "roughness_texture": texture(c.roughness_texture_index),
                                        "graph": graph(c.color_texture), "roughness_graph": graph(c.roughness_texture)}
                                       for c in m.closures],
                          "normal_map": None if m.normal is None or m.normal.normal_map is None else
                          {"space": m.normal.normal_map.space, "texture": texture(m.normal_map_index),
                           "graph": graph(m.normal.normal_map.texture), "strength": m.normal.normal_map.strength},
                          "alpha": texture(m.alpha_index), "emission_texture": texture(m.emission_index),
                          "tangent": m.tangent, "needs_tangents": m.needs_tangents,
                          "bump": None if m.normal is None or m.normal.bump is None else
                          {"texture": texture(m.bump_index), "graph": graph(m.normal.bump.texture),
                           "strength": m.normal.bump.strength, "distance": m.normal.bump.distance},
                          # what the core's add_material is given for them
                          "arguments": sorted(m.texture_arguments(range(len(exported.textures)), lambda g: 0))}
                 for m in exported.materials}
    return {"materials": described, "warnings": exported.warnings}


@check
def instances(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    # A collection with one subdivided cube, instanced three times by empties.
    collection = bpy.data.collections.new("props")
    cube_mesh = bpy.data.meshes.new("cube")
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=0.2)
    bm.to_mesh(cube_mesh)
    bm.free()
    cube = bpy.data.objects.new("cube", cube_mesh)
    cube.modifiers.new("subsurf", "SUBSURF").levels = 1
    cube.modifiers["subsurf"].render_levels = 2
    collection.objects.link(cube)
    for i in range(3):
        empty = bpy.data.objects.new(f"instancer{i}", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = collection
        empty.location = (0.5 + 0.1 * i, 0.5, 0.3)
        scene.collection.objects.link(empty)
    # Two linked duplicates share one mesh; a render-hidden object is left out, a holdout one exported.
    shared = bpy.data.meshes.new("shared")
    shared.from_pydata([(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0)], [], [(0, 1, 2)])
    for name in ("dup_a", "dup_b", "hidden", "holdout"):
        obj = bpy.data.objects.new(name, shared)
        scene.collection.objects.link(obj)
    bpy.data.objects["hidden"].hide_render = True
    bpy.data.objects["holdout"].is_holdout = True
    bpy.data.objects["dup_a"].color = (0.2, 0.4, 0.6, 0.8)
    bpy.data.objects["dup_a"].pass_index = 7
    scene.adrrs.samples = 1
    # What Object Info reads per instance: Blender's random id for the instances, Cycles' name hash otherwise.
    exported = _export(scene)
    from importlib import import_module
    export = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".export")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    instanced = sorted(int(i.random_id) & 0xFFFFFFFF for i in depsgraph.object_instances
                       if i.is_instance and i.object.name == "cube")
    info = {name: {k: v for k, v in args.items() if k in ("random_id", "color", "pass_index")}
            for name, args in zip(exported.instance_names, exported.instance_arguments)}
    cube_ids = sorted(args["random_id"] for name, args in zip(exported.instance_names, exported.instance_arguments)
                      if name == "cube")
    last, error, _ = render(scene)
    base_scene = cornell()
    base_scene.adrrs.samples = 1
    base, _, _ = render(base_scene)
    return {"error": error, "export": last["stats"]["export"], "scene": last["stats"]["scene"],
            "base_export": base["stats"]["export"], "info": {k: info[k] for k in ("dup_a", "dup_b")},
            "cube_ids": cube_ids, "blender_cube_ids": instanced,
            "dup_a_hash": export.object_random_id("dup_a"), "cube_hash": export.object_random_id("Cube")}


@check
def particles_and_custom_normals(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    scene.adrrs.samples = 1
    base, _, _ = render(scene)
    # 25 hair particles rendered as instances of one small cube: one mesh, 25 instances.
    bpy.ops.mesh.primitive_cube_add(size=0.05, location=(5, 5, 5))
    particle = bpy.context.active_object
    particle.name = "particle"
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(0, 0, 0.01))
    emitter = bpy.context.active_object
    emitter.name = "emitter"
    emitter.modifiers.new("hair", "PARTICLE_SYSTEM")
    settings = emitter.particle_systems[0].settings
    settings.type = "HAIR"
    settings.count = 25
    settings.render_type = "OBJECT"
    settings.instance_object = particle
    settings.particle_size = 1.0
    settings.use_emit_random = True
    emitter.show_instancer_for_render = True
    # Custom normals on a sphere: all pointing up.
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6, radius=0.2, location=(0, 0, 1))
    sphere = bpy.context.active_object
    sphere.name = "custom_sphere"
    mesh = sphere.data
    if hasattr(mesh, "use_auto_smooth"):  # Blender < 4.1 uses custom normals only with auto smooth
        mesh.use_auto_smooth = True
    mesh.normals_split_custom_set([(0.0, 0.0, 1.0)] * len(mesh.loops))
    last, error, _ = render(scene)
    exported = _export(scene)
    custom = next(m for m in exported.meshes if m.name == "custom_sphere")
    return {"error": error, "export": last["stats"]["export"], "base": base["stats"]["export"],
            "custom_min_z": float(custom.normals[..., 2].min()) if custom.normals is not None else None}


@check
def normals_and_uvs(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, radius=0.3, location=(0, 0, 0))
    sphere = bpy.context.active_object
    sphere.name = "sphere"
    for p in sphere.data.polygons:
        p.use_smooth = True
    untextured = next(m for m in _export(scene).meshes if m.name == "sphere")
    # UVs are exported only for meshes with a textured material (nothing else reads them).
    img = bpy.data.images.new("sphere_tex", 4, 4)
    mat = bpy.data.materials.new("sphere_mat")
    if mat.node_tree is None:
        mat.use_nodes = True
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    principled = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    mat.node_tree.links.new(tex.outputs["Color"], principled.inputs["Base Color"])
    sphere.data.materials.append(mat)
    exported = _export(scene)
    mesh = next(m for m in exported.meshes if m.name == "sphere")
    positions = mesh.positions[mesh.triangles.astype(np.int64)]  # (M, 3, 3)
    radial = positions / np.linalg.norm(positions, axis=2, keepdims=True)
    cosines = np.sum(radial * mesh.normals, axis=2) if mesh.normals is not None else None
    # A normal map on the same image: the UV tangents come along (unit, across the normals, sign +-1).
    normal_map = mat.node_tree.nodes.new("ShaderNodeNormalMap")
    mat.node_tree.links.new(tex.outputs["Color"], normal_map.inputs["Color"])
    mat.node_tree.links.new(normal_map.outputs["Normal"], principled.inputs["Normal"])
    mapped = _export(scene)
    tangents = next(m for m in mapped.meshes if m.name == "sphere").tangents
    # A mesh with an n-gon has none (Blender computes them for triangles and quads), with a warning.
    bpy.ops.mesh.primitive_circle_add(vertices=7, radius=0.2, fill_type="NGON", location=(0.5, 0.5, 0.5))
    ngon = bpy.context.active_object
    ngon.name = "ngon"
    ngon.data.uv_layers.new(name="UVMap")
    ngon.data.materials.append(mat)
    with_ngon = _export(scene)
    ngon_tangents = next(m for m in with_ngon.meshes if m.name == "ngon").tangents
    bpy.data.objects.remove(ngon)
    for p in sphere.data.polygons:
        p.use_smooth = False
    flat_exported = _export(scene)
    flat = next(m for m in flat_exported.meshes if m.name == "sphere")
    return {"tangent_shape": list(tangents.shape) if tangents is not None else None,
            "triangles": len(mesh.triangles),
            "tangent_lengths": [float(x) for x in np.percentile(np.linalg.norm(tangents[..., :3], axis=2), [0, 100])],
            "max_tangent_normal_cos": float(np.abs(np.sum(tangents[..., :3] * mesh.normals, axis=2)).max()),
            "signs": sorted(set(float(x) for x in tangents[..., 3].ravel())),
            "mapped_warnings": mapped.warnings, "ngon_tangents": ngon_tangents is not None,
            "ngon_warnings": with_ngon.warnings,
            "untextured_has_uvs": untextured.uvs is not None,
            "has_normals": mesh.normals is not None, "min_cos_normal_radial": float(cosines.min()),
            "has_uvs": mesh.uvs is not None,
            "uv_range": [float(mesh.uvs.min()), float(mesh.uvs.max())] if mesh.uvs is not None else None,
            "flat_has_normals": flat.normals is not None}


@check
def world_environment(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell()
    img = bpy.data.images.new("sky", 8, 4, float_buffer=True)
    img.pixels.foreach_set(np.full(8 * 4 * 4, 2.0, np.float32))
    tree = scene.world.node_tree
    background = tree.nodes["Background"]
    background.inputs["Strength"].default_value = 1.5
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = img
    mapping = tree.nodes.new("ShaderNodeMapping")
    mapping.name = "SkyMapping"
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(90.0))
    mapping.inputs["Location"].default_value = (1.0, 0.0, 0.0)
    coords = tree.nodes.new("ShaderNodeTexCoord")
    tree.links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    tree.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    tree.links.new(env.outputs["Color"], background.inputs["Color"])
    exported = _export(scene)
    e = exported.environment
    return {"has_environment": e is not None, "strength": list(e.strength), "rotation": e.rotation.tolist(),
            "shape": list(e.pixels.shape), "dtype": str(e.pixels.dtype), "filter": e.filter,
            "warnings": exported.warnings, "has_light": exported.has_light()}


@check
def reuse(tmp):
    """Persistent Data: renders after edits reuse what did not change, and each reuse renders exactly what a
    fresh render of the same scene and seed renders (bit for bit) unless it reused training."""
    enable_addon(prefer_installed=False)
    scene = cornell(24, 24, samples=16)
    scene.adrrs.seed = 5
    scene.render.use_persistent_data = True
    out = {}

    def step(name, edit=lambda: None):
        before, _, _ = render(scene)  # with persistent data: builds (or refreshes) what the next render can reuse
        before = np.array(before["image"])
        edit()
        r, error, _ = render(scene)
        assert error is None, error
        image = np.asarray(r["image"])
        # The same scene from scratch (persistent data off: a fresh engine, full export, BVH, training).
        scene.render.use_persistent_data = False
        fresh, error, _ = render(scene)
        assert error is None, error
        scene.render.use_persistent_data = True
        out[name] = {"skipped": r["stats"]["skipped"], "reused_training": r["stats"]["reused_training"],
                     "identical_to_fresh": bool(np.array_equal(image, fresh["image"])),
                     "fresh_skipped": fresh["stats"]["skipped"], "mean": float(image[..., :3].mean()),
                     "fresh_mean": float(np.asarray(fresh["image"])[..., :3].mean()),
                     "changed_pixels": float(np.mean(np.any(image[..., :3] != before[..., :3], axis=-1)))}

    def set_(obj, attr, value):
        return lambda: setattr(obj, attr, value)

    def move():
        bpy.data.objects["short_block"].location.x += 0.1

    def edit_mesh():
        mesh = bpy.data.objects["back"].data
        mesh.vertices[0].co.z += 0.3
        mesh.update()

    def recolour():
        mat = bpy.data.objects["floor"].material_slots[0].material
        mat.node_tree.nodes["Diffuse BSDF"].inputs["Color"].default_value = (0.2, 0.5, 0.2, 1.0)

    def add_normal_map():  # a node-tree edit that makes the floor's mesh need its UV tangents
        mat = bpy.data.objects["floor"].material_slots[0].material
        tree = mat.node_tree
        image = bpy.data.images.new("tilted", 2, 2, float_buffer=True)
        image.colorspace_settings.name = "Non-Color"
        image.pixels.foreach_set(np.tile([0.8, 0.5, 0.9, 1.0], 4).astype(np.float32))
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        tree.links.new(tex.outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs["Normal"], tree.nodes["Diffuse BSDF"].inputs["Normal"])

    def add_noise():  # a Noise Texture on the red wall's colour: a shader graph
        tree = bpy.data.objects["left"].material_slots[0].material.node_tree
        noise = tree.nodes.new("ShaderNodeTexNoise")
        noise.name = "wall_noise"
        tree.links.new(noise.outputs["Color"], tree.nodes["Diffuse BSDF"].inputs["Color"])

    def rescale_noise():  # only a value inside that graph
        tree = bpy.data.objects["left"].material_slots[0].material.node_tree
        tree.nodes["wall_noise"].inputs["Scale"].default_value = 1.5

    def weaken_normal_map():  # only a material-wide texture argument (the map's strength)
        tree = bpy.data.objects["floor"].material_slots[0].material.node_tree
        next(n for n in tree.nodes if n.type == "NORMAL_MAP").inputs["Strength"].default_value = 0.3

    from _textured import set_floor_uvs
    set_floor_uvs(bpy.data.objects["floor"], 1.0)

    step("unchanged")
    step("window_width", set_(scene.adrrs, "window_width", 30.0))
    step("cache_resolution", set_(scene.adrrs, "cache_resolution", 8))
    step("moved", move)
    step("edited", edit_mesh)
    step("material", recolour)
    step("normal_map", add_normal_map)
    step("noise", add_noise)
    step("noise_scale", rescale_noise)
    step("normal_strength", weaken_normal_map)
    # The signature that decides "unchanged" (reuse.scene_signature's materials part) sees such edits itself
    # (the viewport keeps its scene, unrestarted, when the signature is equal).
    from importlib import import_module
    reuse_module = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".reuse")

    def materials_signature():
        return reuse_module.scene_signature(_export(scene))[0]
    tree = bpy.data.objects["left"].material_slots[0].material.node_tree
    floor_tree = bpy.data.objects["floor"].material_slots[0].material.node_tree
    edits = {"none": lambda: None,
             "graph_value": lambda: setattr(tree.nodes["wall_noise"].inputs["Detail"], "default_value", 5.0),
             "map_strength": lambda: setattr(next(n for n in floor_tree.nodes if n.type == "NORMAL_MAP")
                                             .inputs["Strength"], "default_value", 0.6)}
    out["signature_sees"] = {}
    for name, edit in edits.items():
        before = materials_signature()
        edit()
        out["signature_sees"][name] = materials_signature() != before
    return out


@check
def camera(tmp):
    enable_addon(prefer_installed=False)
    scene = cornell(40, 30)
    cam = scene.camera.data
    cam.sensor_fit = "VERTICAL"
    cam.sensor_height = 20.0
    cam.lens = 30.0
    cam.shift_x, cam.shift_y = 0.1, -0.05
    cam.clip_start, cam.clip_end = 0.5, 50.0
    scene.camera.scale = (2.0, 2.0, 2.0)  # Blender ignores camera scale
    scene.render.resolution_percentage = 50
    scene.render.use_border = True
    scene.render.border_min_x, scene.render.border_max_x = 0.25, 0.75
    scene.render.border_min_y, scene.render.border_max_y = 0.0, 0.5
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = 1.0, 1.5
    exported = _export(scene)
    c = exported.camera
    expected_fov = 2 * math.atan(20.0 / 2 / 30.0)
    return {"fov": c.fov, "expected_fov": expected_fov, "fit": c.sensor_fit, "shift": [c.shift_x, c.shift_y],
            "clip": [c.clip_start, c.clip_end], "size": [c.width, c.height], "border": list(c.border),
            "matrix_column_norms": np.linalg.norm(c.matrix[:3, :3], axis=0).tolist(), "projection": c.projection,
            "pixel_aspect": c.pixel_aspect, "warnings": exported.warnings}


@check
def panorama(tmp):
    """Panoramic cameras: what each panorama type exports (Blender 4+ keeps the settings on the camera, 3.x
    in its Cycles settings), and the error for a type the core does not map."""
    from importlib import import_module
    enable_addon(prefer_installed=False)
    export = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".export")
    scene = cornell(40, 30)
    cam = scene.camera.data
    cam.type = "PANO"
    pano = cam if hasattr(cam, "panorama_type") else cam.cycles
    pano.longitude_min, pano.latitude_max = -1.25, 0.75
    pano.fisheye_lens, pano.fisheye_fov = 8.0, 3.0
    pano.fisheye_polynomial_k1 = -0.02
    cam.sensor_width = 30.0
    if hasattr(cam, "central_cylindrical_radius"):  # Blender 4.5+
        cam.central_cylindrical_range_u_min, cam.central_cylindrical_range_u_max = -1.25, 1.0
        cam.central_cylindrical_range_v_min, cam.central_cylindrical_range_v_max = -0.5, 1.5
        cam.central_cylindrical_radius = 2.0
    out = {"types": {}}
    types = [item.identifier for item in pano.bl_rna.properties["panorama_type"].enum_items]
    for kind in (t for t in export.PANORAMA_TYPES if t in types):
        pano.panorama_type = kind
        cam.update_tag()  # 3.x: the Cycles settings are ID properties, which do not tag the camera themselves
        c = _export(scene).camera
        out["types"][kind] = {"projection": c.projection, **c.panorama}
    out["blender_types"] = [item.identifier for item in pano.bl_rna.properties["panorama_type"].enum_items]
    return out


@check
def depth_of_field(tmp):
    """Camera > Depth of Field as the core's lens: each case's exported lens (None when off)."""
    enable_addon(prefer_installed=False)
    scene = cornell(40, 30)
    cam_object, cam = scene.camera, scene.camera.data
    out = {"off": _export(scene).camera.lens}
    cam.dof.use_dof = True
    cam.lens = 35.0
    cam.dof.aperture_fstop = 1.4
    cam.dof.focus_distance = 2.5
    cam.dof.aperture_blades = 0  # a disc
    cam.dof.aperture_rotation = 0.3
    cam.dof.aperture_ratio = 1.6
    out["distance"] = _export(scene).camera.lens
    # A focus object: its distance along the view axis, not the straight line to it.
    target = bpy.data.objects.new("focus_target", None)
    scene.collection.objects.link(target)
    axis = np.array(cam_object.matrix_world.col[2][:3])
    side = np.array(cam_object.matrix_world.col[0][:3])
    target.location = np.array(cam_object.matrix_world.translation) - 3.0 * axis + 1.5 * side
    cam.dof.focus_object = target
    cam.dof.aperture_blades = 6
    bpy.context.view_layer.update()
    out["object"] = _export(scene).camera.lens
    cam.type = "ORTHO"
    out["ortho"] = _export(scene).camera.lens
    return {name: (vars(lens) if lens is not None else None) for name, lens in out.items()}


if __name__ == "__main__":
    checks.run()
