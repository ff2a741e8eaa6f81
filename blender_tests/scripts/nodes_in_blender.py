"""Blender's own values of texture and colour nodes (Noise, Voronoi, Gradient and Wave Textures, Math,
Vector Math, RGB Curves, Float Curve), and the add-on's shader graphs for the same nodes in a material,
for test_nodes_in_blender.py.

Shader nodes cannot be evaluated from Python, but the same nodes run in geometry nodes on the same
code (Blender keeps the two identical): loose vertices at the given points, a W attribute, and a
geometry-node tree that stores the node's outputs as attributes, read back from the evaluated mesh.
The material feeds the node the same inputs from Object coordinates (the points) and the UV's u (W),
so the graph evaluated at (u = w, object = x y z) must give the same values.
Usage: nodes_in_blender.py CASES_JSON OUT_NPZ, CASES_JSON {"points": (N, 4) x y z w, "curve_mapping": [scale,
offset] of the points into the curves' x range, "cases": [{"node": 'noise' | 'voronoi' | 'gradient' | 'wave' |
'math' (its first input W) | 'mix' (its A the mapped points) | 'white_noise' | 'brick' | 'magic' |
'vector_math' | 'rgb_curves' | 'vector_curves' | 'float_curve' | 'blackbody' (its temperature 2500 W + 7000),
"settings": {...}, "inputs": {socket identifier: value},
"curves": [[[x, y], ...] per curve] and "extend" (curve
nodes), "outputs": [the outputs to compare: 'fac',
'color' / 'vector', 'value' (Blender 5.0 disables the one a Vector Math operation lacks), Voronoi's
'distance', 'color', 'position', 'w', 'radius', Mix's 'result']}]}; writes per case "<output>_K" and reports the graphs
and the material reader's notes by those names."""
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

NODE_TYPES = {"noise": "ShaderNodeTexNoise", "voronoi": "ShaderNodeTexVoronoi", "vector_math": "ShaderNodeVectorMath",
              "gradient": "ShaderNodeTexGradient", "wave": "ShaderNodeTexWave", "math": "ShaderNodeMath",
              "mix": "ShaderNodeMix", "white_noise": "ShaderNodeTexWhiteNoise", "brick": "ShaderNodeTexBrick",
              "magic": "ShaderNodeTexMagic",
              "rgb_curves": "ShaderNodeRGBCurve", "vector_curves": "ShaderNodeVectorCurve",
              "float_curve": "ShaderNodeFloatCurve", "blackbody": "ShaderNodeBlackbody"}
OUTPUTS = {"fac": "Fac", "color": "Color", "vector": "Vector", "value": "Value", "distance": "Distance",
           "position": "Position", "w": "W", "radius": "Radius", "result": "Result_Color"}
FLOAT_OUTPUTS = ("fac", "value", "distance", "w", "radius")
# The curve nodes read the points mapped into their x range: scale * p + offset (the test's numbers).
CURVE_SCALE, CURVE_OFFSET = spec["curve_mapping"]


def input_socket(node, identifier):
    return next(s for s in node.inputs if s.identifier == identifier)


def output_socket(node, identifier):
    return next(s for s in node.outputs if s.identifier == identifier or s.name == identifier)


def configure(node, case):
    for key, value in case.get("settings", {}).items():
        setattr(node, key, value)
    for identifier, value in case.get("inputs", {}).items():
        input_socket(node, identifier).default_value = value
    if "curves" in case:
        mapping = node.mapping
        mapping.extend = case.get("extend", "EXTRAPOLATED")
        for curve, wanted in zip(mapping.curves, case["curves"]):
            while len(curve.points) < len(wanted):
                curve.points.new(0.5, 0.5)
            for point, (x, y) in zip(curve.points, wanted):
                point.location = (x, y)
        mapping.update()


def probe(tree, case, vector, value):
    """The case's node in a node tree, fed `vector` (the points) and `value` (W) as the case needs."""
    node = tree.nodes.new(NODE_TYPES[case["node"]])
    configure(node, case)
    kind = case["node"]
    if kind in ("noise", "voronoi", "white_noise"):  # linked whatever the dimensions: a hidden socket's link is ignored
        tree.links.new(vector, node.inputs[0])
        tree.links.new(value, input_socket(node, "W"))
    elif kind in ("vector_math", "gradient", "wave", "brick", "magic"):
        tree.links.new(vector, node.inputs[0])
    elif kind == "math":
        tree.links.new(value, node.inputs[0])
    elif kind == "blackbody":  # W as temperatures 2500 W + 7000 K: below 800 K to beyond 12000 K
        kelvin = tree.nodes.new("ShaderNodeMath")
        kelvin.operation = "MULTIPLY_ADD"
        kelvin.inputs[1].default_value, kelvin.inputs[2].default_value = 2500.0, 7000.0
        tree.links.new(value, kelvin.inputs[0])
        tree.links.new(kelvin.outputs[0], input_socket(node, "Temperature"))
    elif kind in ("rgb_curves", "vector_curves", "mix"):
        mapped = tree.nodes.new("ShaderNodeVectorMath")
        mapped.operation = "MULTIPLY_ADD"
        mapped.inputs[1].default_value = (CURVE_SCALE,) * 3
        mapped.inputs[2].default_value = (CURVE_OFFSET,) * 3
        tree.links.new(vector, mapped.inputs[0])
        target = {"rgb_curves": "Color", "vector_curves": "Vector", "mix": "A_Color"}[kind]
        tree.links.new(mapped.outputs[0], input_socket(node, target))
    else:
        mapped = tree.nodes.new("ShaderNodeMath")
        mapped.operation = "MULTIPLY_ADD"
        mapped.inputs[1].default_value, mapped.inputs[2].default_value = CURVE_SCALE, CURVE_OFFSET
        tree.links.new(value, mapped.inputs[0])
        tree.links.new(mapped.outputs[0], input_socket(node, "Value"))
    return node


def compiled_graph(case, output):
    """The add-on's graph for a Diffuse BSDF's Color fed by the node's output."""
    from importlib import import_module
    materials = import_module(engine_module().__name__.rsplit(".", 1)[0] + ".materials")
    material = bpy.data.materials.new("probe")
    material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    coordinates = tree.nodes.new("ShaderNodeTexCoord")
    separate = tree.nodes.new("ShaderNodeSeparateXYZ")
    tree.links.new(coordinates.outputs["UV"], separate.inputs[0])
    node = probe(tree, case, coordinates.outputs["Object"], separate.outputs["X"])
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    tree.links.new(output_socket(node, OUTPUTS[output]), diffuse.inputs["Color"])
    tree.links.new(diffuse.outputs[0], tree.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    desc = materials.describe_material(material)
    assert desc.closures[0].color_texture is not None, (case, output, desc.notes, desc.closures[0])
    bpy.data.materials.remove(material)
    return desc.closures[0].color_texture.core_nodes({}), desc.notes


def store(tree, geometry_socket, name, socket, data_type):
    node = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    node.data_type = data_type
    node.domain = "POINT"
    node.inputs.get("Name").default_value = name
    value_input = next(s for s in node.inputs if s.enabled and s.name == "Value")
    tree.links.new(geometry_socket, node.inputs[0])
    tree.links.new(socket, value_input)
    return node.outputs[0]


def evaluate(case):
    """Blender's values of the case's outputs at the points (geometry nodes)."""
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
    # Blender 3.x's Named Attribute has one output per data type, all named Attribute: the float one.
    w_output = next(s for s in w.outputs if s.enabled and s.type == "VALUE")
    node = probe(tree, case, position.outputs[0], w_output)
    geometry = group_in.outputs[0]
    for name in case["outputs"]:
        geometry = store(tree, geometry, "probe_" + name, output_socket(node, OUTPUTS[name]),  # not "position"
                         "FLOAT" if name in FLOAT_OUTPUTS else "FLOAT_VECTOR")
    tree.links.new(geometry, group_out.inputs[0])
    modifier = obj.modifiers.new("probe", "NODES")
    modifier.node_group = tree
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    out = {}
    for name in case["outputs"]:
        attribute = evaluated.attributes["probe_" + name]
        values = np.empty(len(points) * (1 if name in FLOAT_OUTPUTS else 3), np.float32)
        attribute.data.foreach_get("value" if name in FLOAT_OUTPUTS else "vector", values)
        out[name] = values if name in FLOAT_OUTPUTS else values.reshape(-1, 3)
    obj.modifiers.remove(modifier)
    bpy.data.node_groups.remove(tree)
    return out


enable_addon(prefer_installed=False)
arrays, graphs, notes = {}, {}, {}
for k, case in enumerate(spec["cases"]):
    for name, values in evaluate(case).items():
        arrays[f"{name}_{k}"] = values
        graphs[f"{name}_{k}"], notes[f"{name}_{k}"] = compiled_graph(case, name)
np.savez(out_path, **arrays)
_bootstrap.report(blender=list(bpy.app.version), graphs=graphs, notes=notes)
