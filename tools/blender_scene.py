"""Build a SceneSpec inside a running Blender (bpy 5.0 module or a Blender 3.4+ binary), and set Cycles up
as an independent reference renderer (settings as in docs/DESIGN.md: CPU, Box filter, no denoising, no
adaptive sampling, no clamping, light threshold 0, deep bounces, caustics on).

Only ``bpy`` calls live here; nothing imports the core.
"""
from __future__ import annotations

import bpy
from mathutils import Matrix


def _matrix(m) -> Matrix:
    return Matrix([[float(v) for v in row] for row in m])


def _closure_node(nodes, c):
    """A Blender BSDF node for one of the core's closure dicts (GGX distribution, weight applied by Mix)."""
    kind = c["type"]
    color = (*c.get("color", (0.8, 0.8, 0.8)), 1.0)
    if kind == "diffuse":
        n = nodes.new("ShaderNodeBsdfDiffuse")
        n.inputs["Color"].default_value = color
        n.inputs["Roughness"].default_value = 0.0
        return n
    if kind in ("glossy", "glass"):
        n = nodes.new("ShaderNodeBsdfGlossy" if kind == "glossy" else "ShaderNodeBsdfGlass")
        n.distribution = "MULTI_GGX" if c.get("energy_compensation") else "GGX"
        n.inputs["Color"].default_value = color
        n.inputs["Roughness"].default_value = c.get("roughness", 0.5)
        if kind == "glass":
            n.inputs["IOR"].default_value = c.get("ior", 1.5)
        return n
    if kind == "principled":
        n = nodes.new("ShaderNodeBsdfPrincipled")
        n.distribution = "MULTI_GGX" if c.get("energy_compensation") else "GGX"
        n.inputs["Base Color"].default_value = color
        n.inputs["Roughness"].default_value = c.get("roughness", 0.5)
        n.inputs["Metallic"].default_value = c.get("metallic", 0.0)
        n.inputs["IOR"].default_value = c.get("ior", 1.5)
        n.inputs["Transmission Weight" if "Transmission Weight" in n.inputs else "Transmission"].default_value = \
            c.get("transmission", 0.0)
        return n
    raise ValueError(f"closure type {kind!r} has no Blender node here")


def _closures_node(nodes, links, closures):
    """Closures weighted w_i (grey weights summing to at most 1) as a chain of Mix shaders."""
    weights = [float(c.get("weight", (1.0, 1.0, 1.0))[0]) for c in closures]
    node = _closure_node(nodes, closures[0])
    total = weights[0]
    for c, w in zip(closures[1:], weights[1:]):
        # mix(acc, new, f) = (1 - f) acc + f new, with acc normalised to its total so far.
        m = nodes.new("ShaderNodeMixShader")
        m.inputs["Fac"].default_value = w / (total + w)
        links.new(node.outputs[0], m.inputs[1])
        links.new(_closure_node(nodes, c).outputs[0], m.inputs[2])
        node, total = m, total + w
    if abs(total - 1.0) > 1e-6:  # a total below 1 is a final mix with black (a Holdout-free "nothing")
        raise ValueError("closure weights must sum to 1 for the Blender build")
    return node


def node_material(name, build):
    """A material whose Surface is the node build(node_tree) returns (tests build their shaders this way)."""
    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:  # Blender < 5 creates node trees on request
        mat.use_nodes = True
    mat.node_tree.nodes.clear()
    out = mat.node_tree.nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(build(mat.node_tree).outputs[0], out.inputs["Surface"])
    return mat


def _material(spec):
    mat = bpy.data.materials.new(spec.name)
    if mat.node_tree is None:  # Blender < 5 creates node trees on request
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    emission = tuple(spec.emission)
    diffuse = None
    if spec.kind == "surface":
        diffuse = _closures_node(nodes, links, spec.closures)
    elif spec.kind == "diffuse":
        diffuse = nodes.new("ShaderNodeBsdfDiffuse")
        diffuse.inputs["Color"].default_value = (*spec.albedo, 1.0)
        diffuse.inputs["Roughness"].default_value = 0.0
    emit = None
    if any(v > 0 for v in emission):
        emit = nodes.new("ShaderNodeEmission")
        emit.inputs["Color"].default_value = (*emission, 1.0)
        emit.inputs["Strength"].default_value = 1.0  # strength 1 with colour c has radiance c
    if diffuse and emit:
        add = nodes.new("ShaderNodeAddShader")
        links.new(diffuse.outputs[0], add.inputs[0])
        links.new(emit.outputs[0], add.inputs[1])
        links.new(add.outputs[0], out.inputs["Surface"])
    elif diffuse or emit:
        links.new((diffuse or emit).outputs[0], out.inputs["Surface"])
    return mat


def build_in_blender(spec, scene=None):
    """Replace the scene's contents with the spec's objects, camera and world; returns the bpy scene."""
    scene = scene or bpy.context.scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj, do_unlink=True)

    materials = [_material(m) for m in spec.materials]
    meshes = {}
    for m in spec.meshes:
        mesh = bpy.data.meshes.new(m.name)
        mesh.from_pydata(m.positions.tolist(), [], m.triangles.tolist())
        used = sorted(set(int(i) for i in m.material_ids))
        for i in used:
            mesh.materials.append(materials[i])
        slot = {mat_index: n for n, mat_index in enumerate(used)}
        mesh.polygons.foreach_set("material_index", [slot[int(i)] for i in m.material_ids])
        mesh.update()
        meshes[m.name] = mesh
    for o in spec.objects:
        obj = bpy.data.objects.new(o.name, meshes[o.mesh])  # objects sharing a mesh are instances
        obj.matrix_world = _matrix(o.matrix)
        scene.collection.objects.link(obj)

    c = spec.camera
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "PERSP" if c.projection == "perspective" else "ORTHO"
    cam_data.sensor_fit = c.sensor_fit.upper()
    cam_data.angle = c.fov
    cam_data.ortho_scale = c.ortho_scale
    cam_data.shift_x, cam_data.shift_y = c.shift_x, c.shift_y
    cam_data.clip_start, cam_data.clip_end = c.clip_start, c.clip_end
    if c.lens is not None:  # the f-stop that gives the spec's lens radius (Blender's lens is in mm)
        dof = cam_data.dof
        dof.use_dof = True
        dof.aperture_fstop = cam_data.lens * 1e-3 / (2.0 * c.lens.aperture_radius)
        dof.focus_distance = c.lens.focus_distance
        dof.aperture_blades = c.lens.aperture_blades
        dof.aperture_rotation = c.lens.aperture_rotation
        dof.aperture_ratio = c.lens.aperture_ratio
    cam = bpy.data.objects.new("camera", cam_data)
    cam.matrix_world = _matrix(c.matrix)
    scene.collection.objects.link(cam)
    scene.camera = cam

    set_frame_and_world(scene, c.width, c.height, spec.background)
    # Blender keeps both pixel aspects at 1 or above: the larger side of the pixel is the one above 1.
    scene.render.pixel_aspect_x = max(1.0, 1.0 / c.pixel_aspect)
    scene.render.pixel_aspect_y = max(1.0, c.pixel_aspect)
    return scene


def set_frame_and_world(scene, width: int, height: int, background_colour):
    """The render size at 100% with square pixels, and a world of one background colour (strength 1)."""
    scene.render.resolution_x, scene.render.resolution_y = int(width), int(height)
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    world = scene.world or bpy.data.worlds.new("world")
    scene.world = world
    if world.node_tree is None:
        world.use_nodes = True
    background = world.node_tree.nodes.get("Background") or world.node_tree.nodes.new("ShaderNodeBackground")
    background.inputs["Color"].default_value = (*background_colour, 1.0)
    background.inputs["Strength"].default_value = 1.0


def build_scene_module(module, width=None, height=None, folder=None):
    """The bpy scene of a scenes/ module: its SceneSpec built here, or its own build_in_blender (images
    into `folder`); its default size unless width and height are given."""
    size = (int(width), int(height)) if width is not None else ()
    if hasattr(module, "build_in_blender"):  # scenes.built_in_blender
        return module.build_in_blender(*size, folder=folder)
    return build_in_blender(module.build(*size))


def configure_cycles_reference(scene, samples: int, max_depth: int, seed: int = 0, light_tree: bool = False):
    """Cycles as an unbiased reference: our max_depth counts scatterings, Cycles' max bounces one fewer.
    Film > Transparent stays as the scene has it (both renderers honour it).

    light_tree: Cycles 3.5+'s light tree, on by default for artists. Which light a sample picks changes
    only the noise, not the expected image, and the test scenes have one to three lights: without the
    tree Cycles 5.0 renders a 64 x 64 Cornell box at 256 samples in 2.7 s instead of 4.1 s. The
    benchmarks' equal-time Cycles keeps it on (Cycles as an artist runs it)."""
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    if hasattr(cy, "use_light_tree"):  # not in 3.4
        cy.use_light_tree = light_tree
    cy.device = "CPU"
    cy.samples = samples
    cy.seed = seed
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.light_sampling_threshold = 0.0
    bounces = max(0, max_depth - 1)
    cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = bounces
    cy.caustics_reflective = cy.caustics_refractive = True
    cy.blur_glossy = 0.0
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"


def use_multilayer_exr(scene, path: str):
    """F12's output: a float32 multilayer EXR at `path` (+ ".exr"), every pass of the view layer in it.
    Blender 5 moved the choice to media_type (and writes one part per pass)."""
    settings = scene.render.image_settings
    if bpy.app.version >= (5, 0, 0):
        settings.media_type = "MULTI_LAYER_IMAGE"
    else:
        settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    scene.render.filepath = str(path)


def render_to_exr(scene, path: str):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
