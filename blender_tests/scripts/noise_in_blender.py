"""Blender's own values of its Noise Texture and Vector Math nodes, and the add-on's shader graphs for
the same nodes in a material, for test_noise_in_blender.py.

Shader nodes cannot be evaluated from Python, but the same nodes run in geometry nodes on the same
code (Blender keeps the two identical): loose vertices at the given points, a W attribute, and a
geometry-node tree that stores the node's outputs as attributes, read back from the evaluated mesh.
The material feeds the node Object coordinates and W from the UV's u, so the graph evaluated at
(u = w, object = x y z) must give the same values.
Usage: noise_in_blender.py CASES_JSON OUT_NPZ, CASES_JSON {"points": (N, 4) x y z w, "cases": [{"node":
'noise' | 'vector_math', "settings": {...}, "inputs": {socket identifier: value}, "outputs": [the outputs
to compare: 'fac', 'color' / 'vector', 'value' (Blender 5.0 disables the one an operation lacks)]}]}; writes per case
"fac_K" / "color_K" (noise) or "vector_K" / "value_K" (vector math), and reports the graphs by those names."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from tools.blender_addon import enable_addon, engine_module  # noqa: E402

cases_path, out_path = _bootstrap.script_args()[:2]
spec = json.loads(open(cases_path).read())
points = np.asarray(spec["points"], np.float32)

mesh = bpy.data.meshes.new("points")
mesh.vertices.add(len(points))
mesh.vertices.foreach_set("co", points[:, :3].ravel())
w_attribute = mesh.attributes.new("w", "FLOAT", "POINT")
w_attribute.data.foreach_set("value", np.ascontiguousarray(points[:, 3]))
obj = bpy.data.objects.new("points", mesh)
bpy.context.scene.collection.objects.link(obj)


def store(tree, geometry_socket, name, socket, data_type):
    node = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    node.data_type = data_type
    node.domain = "POINT"
    name_socket = node.inputs.get("Name")
    name_socket.default_value = name
    value_input = next(s for s in node.inputs if s.enabled and s.name == "Value")
    tree.links.new(geometry_socket, node.inputs[0])
    tree.links.new(socket, value_input)
    return node.outputs[0]


def input_socket(node, identifier):
    return next(s for s in node.inputs if s.identifier == identifier)


def output_socket(node, identifier):
    return next(s for s in node.outputs if s.identifier == identifier or s.name == identifier)


NODE_TYPES = {"noise": "ShaderNodeTexNoise", "vector_math": "ShaderNodeVectorMath"}
OUTPUTS = {"noise": {"fac": "Fac", "color": "Color"}, "vector_math": {"vector": "Vector", "value": "Value"}}


def configure(node, case):
    for key, value in case.get("settings", {}).items():
        setattr(node, key, value)
    for identifier, value in case.get("inputs", {}).items():
        input_socket(node, identifier).default_value = value


def compiled_graph(case, output):
    """The add-on's graph for a Diffuse BSDF's Color fed by the node's output."""
    from importlib import import_module
    materials = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".materials")
    material = bpy.data.materials.new("probe")
    material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    coordinates = tree.nodes.new("ShaderNodeTexCoord")
    node = tree.nodes.new(NODE_TYPES[case["node"]])
    configure(node, case)
    # Linked whatever the dimensions: a link into a socket the settings hide is ignored, as in Blender.
    tree.links.new(coordinates.outputs["Object"], node.inputs[0])
    if case["node"] == "noise":
        separate = tree.nodes.new("ShaderNodeSeparateXYZ")
        tree.links.new(coordinates.outputs["UV"], separate.inputs[0])
        tree.links.new(separate.outputs["X"], input_socket(node, "W"))
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.links.new(output_socket(node, OUTPUTS[case["node"]][output]), diffuse.inputs["Color"])
    tree.links.new(diffuse.outputs[0], tree.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    desc = materials.describe_material(material)
    assert desc.closures[0].color_texture is not None, (case, output, desc.notes, desc.closures[0])
    bpy.data.materials.remove(material)
    return desc.closures[0].color_texture.core_nodes({}), desc.notes


def evaluate(case):
    tree = bpy.data.node_groups.new("probe", "GeometryNodeTree")
    if hasattr(tree, "interface"):  # Blender 4+
        tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    else:
        tree.inputs.new("NodeSocketGeometry", "Geometry")
        tree.outputs.new("NodeSocketGeometry", "Geometry")
    group_in = tree.nodes.new("NodeGroupInput")
    group_out = tree.nodes.new("NodeGroupOutput")
    position = tree.nodes.new("GeometryNodeInputPosition")
    w = tree.nodes.new("GeometryNodeInputNamedAttribute")
    w.data_type = "FLOAT"
    w.inputs["Name"].default_value = "w"
    node = tree.nodes.new(NODE_TYPES[case["node"]])
    configure(node, case)
    geometry = group_in.outputs[0]
    if case["node"] == "noise":
        tree.links.new(position.outputs[0], input_socket(node, "Vector"))
        # Blender 3.x's Named Attribute has one output per data type, all named Attribute: the float one.
        w_output = next(s for s in w.outputs if s.enabled and s.type == "VALUE")
        tree.links.new(w_output, input_socket(node, "W"))
        geometry = store(tree, geometry, "fac", output_socket(node, "Fac"), "FLOAT")
        geometry = store(tree, geometry, "color", output_socket(node, "Color"), "FLOAT_VECTOR")
    else:
        tree.links.new(position.outputs[0], node.inputs[0])
        geometry = store(tree, geometry, "vector", output_socket(node, "Vector"), "FLOAT_VECTOR")
        geometry = store(tree, geometry, "value", output_socket(node, "Value"), "FLOAT")
    tree.links.new(geometry, group_out.inputs[0])
    modifier = obj.modifiers.new("probe", "NODES")
    modifier.node_group = tree
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph).data
    out = {}
    for name, attribute in evaluated.attributes.items():
        if name in ("fac", "value"):
            values = np.empty(len(points), np.float32)
            attribute.data.foreach_get("value", values)
            out[name] = values
        elif name in ("color", "vector"):
            values = np.empty(3 * len(points), np.float32)
            attribute.data.foreach_get("vector", values)
            out[name] = values.reshape(-1, 3)
    obj.modifiers.remove(modifier)
    bpy.data.node_groups.remove(tree)
    return out


enable_addon(prefer_installed=False)
arrays, graphs, notes = {}, {}, {}
for k, case in enumerate(spec["cases"]):
    for name, values in evaluate(case).items():
        if name in case["outputs"]:
            arrays[f"{name}_{k}"] = values
            graphs[f"{name}_{k}"], notes[f"{name}_{k}"] = compiled_graph(case, name)
np.savez(out_path, **arrays)
_bootstrap.report(blender=list(bpy.app.version), graphs=graphs, notes=notes)
