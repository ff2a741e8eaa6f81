"""The Cornell box with one BSDF feature on its blocks (and floor), rendered by ADRRS (the add-on) or by
Cycles in this Blender, to an EXR written by Blender. Arguments: feature, renderer (cycles | classic |
adrrs | none), output path, size, samples, max_depth, seed, tmp.

Features (materials built with Blender's own nodes, as an artist would):
- glossy_metal: tall block a gold Glossy BSDF (roughness 0.3), short block a Principled metal (copper,
  roughness 0.25, edge tint), floor a blurry white Glossy (roughness 0.6) mixed 50/50 with diffuse.
- rough_glass: short block a Glass BSDF (roughness 0.3, IOR 1.45), tall block Principled transmission 1
  (roughness 0.2, tinted): the light's caustics through both.
- plastic: Principled dielectrics (default specular, roughness 0.4 red / 0.15 blue), the floor's
  Principled roughness from an image (Non-Color checker of 0.1 / 0.7).
- smooth: tall block a perfect mirror (Glossy, roughness 0), short block smooth glass (IOR 1.5): delta
  lobes only, which next-event estimation cannot see and MIS must not weight.
- rough_diffuse: Oren-Nayar: the tall block a white Diffuse BSDF at roughness 1, the short block a red
  one at 0.5, the floor a Principled with Diffuse Roughness 0.7 (4.3+; a Diffuse BSDF at 0.7 in 3.x).
- emission_texture: the ceiling light's Emission colour an image (2 x 2 float texels, warm to cool,
  Closest) at strength 12, and the tall block a Principled whose Emission Color is that image (strength
  1.5).
- sheen: Blender 3.x: Principled sheen (Disney's) on a dark violet tall block (sheen 1, tint 0.5) and a
  grey floor (1, fully tinted), seen at grazing angles there; the short block a Velvet BSDF (Sigma 0.4)
  mixed half and half with a brown Diffuse. Blender 4+: the microfiber sheen on the dark violet tall
  block (Sheen Weight 1, roughness 0.5); on the short block a brown Diffuse (0.4) mixed with Sheen BSDFs,
  Microfiber (roughness 0.3, 0.35) and Ashikhmin (0.4, 0.25); a bluish low-roughness sheen (0.2) over a
  grey Principled with a thin coat on the floor.
- anisotropic: anisotropic GGX along three tangents: the tall block a gold Glossy (3.x: Anisotropic)
  BSDF, anisotropy 0.8 turned by 0.1, along Blender's default radial-Z tangent; the short block a
  Principled copper, Anisotropic 0.9 turned a quarter, along a Tangent node's radial X; the floor a
  Principled part-metal, Anisotropic 1, along a Tangent node's UV map.
- attributes: mesh attributes through the nodes that read them: the tall block's Diffuse colour its
  Color Attribute (a byte colour painted on its points by position, its render colour attribute), the
  short block's Principled Base Color a Color Ramp of an Attribute node's Fac (a float on its faces), the
  floor's Diffuse colour an image read through a UV Map node naming its second UV map.
- coat (Blender 4+): Principled coats: the tall block red plastic under a full, nearly smooth coat, the
  short block gold under a rougher tinted coat (IOR 1.6), the floor white under a half-weight mirror coat.
- color_nodes: texture and colour nodes between the inputs and the BSDFs: the floor's Principled Base
  Color a Multiply Mix (its factor a Noise) of a Checker (Generated coordinates) with a Hue/Saturation-
  shifted 8-bit image read through a Mapping node and RGB Curves, its Roughness a Map Range of the
  Checker's Fac; the tall block's Diffuse colour a linear Color Ramp of its Object z (Separate Color)
  plus a 4D Noise of its Object coordinates scaled by a Vector Math, plus 0.4 x a Voronoi F1 distance
  of its Object coordinates, times its object's Color (Object Info); the short block's an Invert of Gamma
  of Bright/Contrast of a Combine Color whose red is a Math Fraction of the Object x times 3, green a
  3D Noise (Generated, distorted) and blue its Object Info Random, mixed with a Transparent BSDF by a
  Checker of its Object coordinates (holes); the ceiling light's colour a Color Ramp of its Object x,
  its Strength a Math node of a Value.
In Blender 4+ the microfacet nodes use Multiscatter GGX (the default there: energy compensation), in 3.x GGX
(3.x's Multiscatter is a random walk we do not reproduce).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from scenes import cornell_box  # noqa: E402
from _compare import render_and_report  # noqa: E402
from tools.blender_scene import build_in_blender, node_material as material  # noqa: E402

feature, renderer, out, size, samples, max_depth, seed, tmp = _bootstrap.script_args()
scene = build_in_blender(cornell_box.build(int(size), int(size)))
MULTI = bpy.app.version[0] >= 4
DISTRIBUTION = "MULTI_GGX" if MULTI else "GGX"


def microfacet(node_type, color, roughness, distribution=None, **inputs):
    """A Glossy or Glass BSDF node builder with the distribution of this Blender's test (or the one given)."""
    def build(tree):
        n = tree.nodes.new(node_type)
        n.distribution = distribution or DISTRIBUTION
        n.inputs["Color"].default_value = (*color, 1.0)
        n.inputs["Roughness"].default_value = roughness
        for name, value in inputs.items():
            n.inputs[name].default_value = value
        return n
    return build


def glossy(color, roughness):
    return microfacet("ShaderNodeBsdfGlossy", color, roughness)


def glass(color, roughness, ior):
    return microfacet("ShaderNodeBsdfGlass", color, roughness, IOR=ior)


def principled(base, roughness, metallic=0.0, transmission=0.0, tint=None, roughness_image=None, coat=None):
    """coat: (weight, roughness, ior, tint) of a Blender 4+ Principled BSDF's coat."""
    def build(tree):
        n = tree.nodes.new("ShaderNodeBsdfPrincipled")
        n.distribution = DISTRIBUTION
        n.inputs["Base Color"].default_value = (*base, 1.0)
        n.inputs["Roughness"].default_value = roughness
        n.inputs["Metallic"].default_value = metallic
        n.inputs["Transmission Weight" if "Transmission Weight" in n.inputs else "Transmission"].default_value = \
            transmission
        if tint is not None and MULTI:
            n.inputs["Specular Tint"].default_value = (*tint, 1.0)
        if coat is not None:
            for name, value in zip(("Coat Weight", "Coat Roughness", "Coat IOR"), coat[:3]):
                n.inputs[name].default_value = value
            n.inputs["Coat Tint"].default_value = (*coat[3], 1.0)
        if roughness_image is not None:
            tex = tree.nodes.new("ShaderNodeTexImage")
            tex.image, tex.interpolation = roughness_image, "Closest"
            tree.links.new(tex.outputs["Color"], n.inputs["Roughness"])
        return n
    return build


def mix(a, b, fac):
    def build(tree):
        m = tree.nodes.new("ShaderNodeMixShader")
        m.inputs["Fac"].default_value = fac
        tree.links.new(a(tree).outputs[0], m.inputs[1])
        tree.links.new(b(tree).outputs[0], m.inputs[2])
        return m
    return build


def diffuse(color, roughness=0.0):
    def build(tree):
        n = tree.nodes.new("ShaderNodeBsdfDiffuse")
        n.inputs["Color"].default_value = (*color, 1.0)
        n.inputs["Roughness"].default_value = roughness
        return n
    return build


def translucent(color):
    def build(tree):
        n = tree.nodes.new("ShaderNodeBsdfTranslucent")
        n.inputs["Color"].default_value = (*color, 1.0)
        return n
    return build


def rough_principled(base, roughness, diffuse_roughness):
    def build(tree):
        n = principled(base, roughness)(tree)
        n.inputs["Diffuse Roughness"].default_value = diffuse_roughness
        return n
    return build


def checker_roughness():
    """A 4 x 4 Non-Color image of roughness 0.1 / 0.7 checks, saved so both renderers read the same file."""
    values = np.where((np.add.outer(np.arange(4), np.arange(4)) % 2) == 0, 0.1, 0.7)
    pixels = np.concatenate([np.repeat(values[..., None], 3, axis=2), np.ones((4, 4, 1))], axis=2)
    image = bpy.data.images.new("roughness_checks", 4, 4, alpha=True, float_buffer=True)
    image.pixels.foreach_set(pixels.astype(np.float32).ravel())
    path = os.path.join(tmp, "roughness_checks.exr")
    image.filepath_raw, image.file_format = path, "OPEN_EXR"
    image.save()
    bpy.data.images.remove(image)
    image = bpy.data.images.load(path)
    image.colorspace_settings.name = "Non-Color"
    return image


def floor_uvs(obj):
    mesh = obj.data
    layer = mesh.uv_layers.new(name="UVMap")
    for loop in mesh.loops:
        co = mesh.vertices[loop.vertex_index].co
        layer.data[loop.index].uv = ((co.x + 1) / 2, (co.y + 1) / 2)


def lift(obj_name, dz=0.02):
    """Glass resting exactly on the floor makes coplanar faces, where which surface a ray meets first is
    rounding (Cycles renders a black band there, we do not): lift it off the floor."""
    bpy.data.objects[obj_name].location.z += dz


def assign(obj_name, mat):
    obj = bpy.data.objects[obj_name]
    if obj.data.users > 1:  # the blocks share one mesh: give this object its own copy
        obj.data = obj.data.copy()
    obj.data.materials.clear()
    obj.data.materials.append(mat)


if feature == "glossy_metal":
    assign("tall_block", material("gold", glossy((1.0, 0.77, 0.34), 0.3)))
    assign("short_block", material("copper", principled((0.95, 0.64, 0.54), 0.25, metallic=1.0,
                                                        tint=(0.9, 0.7, 0.6))))
    assign("floor", material("glossy_floor", mix(diffuse((0.725, 0.71, 0.68)), glossy((0.9, 0.9, 0.9), 0.6), 0.5)))
elif feature == "translucent":
    # Light through closed blocks: the short one only transmits (it glows from the inside on its far
    # faces), the tall one reflects and transmits half each.
    # Lifted as glass is (`lift`): light through a bottom face would otherwise meet the coplanar floor.
    lift("short_block")
    lift("tall_block")
    assign("short_block", material("lampshade", translucent((0.3, 0.8, 0.35))))
    assign("tall_block", material("paper", mix(diffuse((0.8, 0.75, 0.7)), translucent((0.9, 0.6, 0.3)), 0.5)))
elif feature == "rough_diffuse":
    assign("tall_block", material("rough_white", diffuse((0.8, 0.8, 0.8), 1.0)))
    assign("short_block", material("rough_red", diffuse((0.7, 0.15, 0.1), 0.5)))
    floor = (rough_principled((0.725, 0.71, 0.68), 0.5, 0.7) if bpy.app.version >= (4, 3) else
             diffuse((0.725, 0.71, 0.68), 0.7))
    assign("floor", material("rough_floor", floor))
elif feature == "emission_texture":
    texels = np.array([[[1.4, 1.0, 0.4, 1.0], [0.5, 0.7, 1.6, 1.0]], [[1.0, 1.2, 0.6, 1.0], [1.6, 0.5, 0.3, 1.0]]])
    lamp_image = bpy.data.images.new("lamp_texels", 2, 2, alpha=True, float_buffer=True)
    lamp_image.pixels.foreach_set(texels.astype(np.float32).ravel())
    path = os.path.join(tmp, "lamp_texels.exr")
    lamp_image.filepath_raw, lamp_image.file_format = path, "OPEN_EXR"
    lamp_image.save()
    lamp_image = bpy.data.images.load(path)

    def glowing(tree):
        n = tree.nodes.new("ShaderNodeEmission")
        n.inputs["Strength"].default_value = 12.0
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image, tex.interpolation = lamp_image, "Closest"
        tree.links.new(tex.outputs["Color"], n.inputs["Color"])
        return n

    def glowing_block(tree):
        n = principled((0.5, 0.5, 0.5), 0.5)(tree)
        tex = tree.nodes.new("ShaderNodeTexImage")
        # Closest: Blender 5.0's Cycles filters this 2 x 2 float image with Linear differently from 3.4's
        # and ours (a 6% brighter block here; 8-bit Linear images agree, test_textures_vs_cycles).
        tex.image, tex.interpolation = lamp_image, "Closest"
        tree.links.new(tex.outputs["Color"], n.inputs["Emission Color" if MULTI else "Emission"])
        n.inputs["Emission Strength"].default_value = 1.5
        return n

    for name in ("light", "tall_block"):
        obj = bpy.data.objects[name]
        if obj.data.users > 1:
            obj.data = obj.data.copy()
        layer = obj.data.uv_layers.new(name="UVMap")
        for loop in obj.data.loops:
            co = obj.data.vertices[loop.vertex_index].co
            layer.data[loop.index].uv = (co.x + 0.5, co.y + 0.5) if name == "tall_block" else (
                (co.x + 0.24) / 0.48, (co.y + 0.19) / 0.38)
    assign("light", material("textured_light", glowing))
    assign("tall_block", material("glowing_block", glowing_block))
elif feature == "color_nodes":
    texels = np.zeros((8, 8, 4), np.uint8)
    yy, xx = np.mgrid[0:8, 0:8]
    texels[..., 0], texels[..., 1], texels[..., 2], texels[..., 3] = 40 + 25 * xx, 200 - 20 * yy, 90, 255
    photo = bpy.data.images.new("photo", 8, 8, alpha=True)
    photo.pixels.foreach_set((texels.astype(np.float32) / 255).ravel())
    path = os.path.join(tmp, "photo.png")
    photo.filepath_raw, photo.file_format = path, "PNG"
    photo.save()
    photo = bpy.data.images.load(path)

    def node(tree, kind, **inputs):
        n = tree.nodes.new(kind)
        for name, value in inputs.items():
            n.inputs[name].default_value = value
        return n

    def mix_colour(tree, blend, fac):
        m = tree.nodes.new("ShaderNodeMix")
        m.data_type, m.blend_type = "RGBA", blend
        m.inputs["Factor"].default_value = fac
        sockets = {s.identifier: s for s in m.inputs}
        return m, sockets["A_Color"], sockets["B_Color"]

    def floor_nodes(tree):
        n = principled((0.5, 0.5, 0.5), 0.5)(tree)
        checker = node(tree, "ShaderNodeTexChecker", Scale=3.0, Color1=(0.9, 0.85, 0.8, 1.0),
                       Color2=(0.3, 0.35, 0.5, 1.0))
        coords = tree.nodes.new("ShaderNodeTexCoord")
        tree.links.new(coords.outputs["Generated"], checker.inputs["Vector"])
        mapping = tree.nodes.new("ShaderNodeMapping")
        mapping.inputs["Scale"].default_value = (2.0, 1.5, 1.0)
        mapping.inputs["Rotation"].default_value = (0.0, 0.0, 0.4)
        tree.links.new(coords.outputs["UV"], mapping.inputs["Vector"])
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image = photo
        tree.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
        hue = node(tree, "ShaderNodeHueSaturation", Hue=0.6, Saturation=1.4, Value=1.1, Fac=0.9)
        tree.links.new(tex.outputs["Color"], hue.inputs["Color"])
        mix, a, b = mix_colour(tree, "MULTIPLY", 0.8)
        # The Multiply's factor a low-frequency noise (features larger than the comparison's tiles).
        noise = node(tree, "ShaderNodeTexNoise", Scale=1.5, Detail=2.0, Distortion=0.3)
        tree.links.new(noise.outputs["Fac"], next(i for i in mix.inputs if i.identifier == "Factor_Float"))
        tree.links.new(checker.outputs["Color"], a)
        # The hue-shifted image through RGB Curves: a darkening combined curve and a lifted red.
        curves = node(tree, "ShaderNodeRGBCurve", Fac=1.0)
        combined, red = curves.mapping.curves[3], curves.mapping.curves[0]
        combined.points.new(0.5, 0.2)
        red.points[0].location = (0.0, 0.4)
        curves.mapping.update()
        tree.links.new(hue.outputs["Color"], curves.inputs["Color"])
        tree.links.new(curves.outputs["Color"], b)
        tree.links.new(next(o for o in mix.outputs if o.identifier == "Result_Color"), n.inputs["Base Color"])
        ranged = tree.nodes.new("ShaderNodeMapRange")
        ranged.inputs["To Min"].default_value, ranged.inputs["To Max"].default_value = 0.2, 0.7
        tree.links.new(checker.outputs["Fac"], ranged.inputs["Value"])
        tree.links.new(ranged.outputs["Result"], n.inputs["Roughness"])
        return n

    def ramp_block(tree):
        n = diffuse((0.5, 0.5, 0.5))(tree)
        coords = tree.nodes.new("ShaderNodeTexCoord")
        split = tree.nodes.new("ShaderNodeSeparateColor")
        tree.links.new(coords.outputs["Object"], split.inputs["Color"])
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].position, ramp.color_ramp.elements[0].color = 0.0, (0.8, 0.2, 0.1, 1.0)
        ramp.color_ramp.elements[1].position, ramp.color_ramp.elements[1].color = 0.5, (0.1, 0.3, 0.8, 1.0)
        middle = ramp.color_ramp.elements.new(0.2)
        middle.color = (0.9, 0.9, 0.2, 1.0)
        offset = tree.nodes.new("ShaderNodeMath")
        offset.operation = "ADD"
        # Object z runs over [-0.5, 0.5]; the offset a 4D noise around 0.5 of the Object coordinates x 1.5
        # (Vector Math Scale).
        scaled = tree.nodes.new("ShaderNodeVectorMath")
        scaled.operation = "SCALE"
        next(i for i in scaled.inputs if i.identifier == "Scale").default_value = 1.5
        tree.links.new(coords.outputs["Object"], scaled.inputs[0])
        noise = node(tree, "ShaderNodeTexNoise", Scale=1.0, Detail=1.5)
        noise.noise_dimensions = "4D"
        next(i for i in noise.inputs if i.identifier == "W").default_value = 0.7
        tree.links.new(scaled.outputs["Vector"], noise.inputs["Vector"])
        tree.links.new(noise.outputs["Fac"], offset.inputs[1])
        tree.links.new(split.outputs["Blue"], offset.inputs[0])
        # Plus 0.4 x a Voronoi's F1 distance of the Object coordinates (Multiply Add).
        cells = node(tree, "ShaderNodeTexVoronoi", Scale=2.5)
        tree.links.new(coords.outputs["Object"], cells.inputs["Vector"])
        shifted = tree.nodes.new("ShaderNodeMath")
        shifted.operation, shifted.inputs[1].default_value = "MULTIPLY_ADD", 0.4
        tree.links.new(cells.outputs["Distance"], shifted.inputs[0])
        tree.links.new(offset.outputs[0], shifted.inputs[2])
        tree.links.new(shifted.outputs[0], ramp.inputs["Fac"])
        # The ramp's colour times the object's Color (Object Info).
        tinted, a, b = mix_colour(tree, "MULTIPLY", 1.0)
        tree.links.new(ramp.outputs["Color"], a)
        tree.links.new(tree.nodes.new("ShaderNodeObjectInfo").outputs["Color"], b)
        tree.links.new(next(o for o in tinted.outputs if o.identifier == "Result_Color"), n.inputs["Color"])
        return n

    def toned_block(tree):
        n = diffuse((0.5, 0.5, 0.5))(tree)
        coords = tree.nodes.new("ShaderNodeTexCoord")
        split = tree.nodes.new("ShaderNodeSeparateColor")
        tree.links.new(coords.outputs["Object"], split.inputs["Color"])
        times = tree.nodes.new("ShaderNodeMath")
        times.operation, times.inputs[1].default_value = "MULTIPLY", 3.0
        tree.links.new(split.outputs["Red"], times.inputs[0])
        fraction = tree.nodes.new("ShaderNodeMath")
        fraction.operation = "FRACT"
        tree.links.new(times.outputs[0], fraction.inputs[0])
        combine = node(tree, "ShaderNodeCombineColor")
        combine.mode = "HSL"  # hue from the fraction, saturation the noise, lightness the Random
        # Blue: the object's Object Info Random (its random id over 2^32, from its name).
        tree.links.new(tree.nodes.new("ShaderNodeObjectInfo").outputs["Random"], combine.inputs["Blue"])
        tree.links.new(fraction.outputs[0], combine.inputs["Red"])
        # Green: a 3D noise of the Generated coordinates (its unlinked Vector), distorted.
        noise = node(tree, "ShaderNodeTexNoise", Scale=4.0, Detail=3.0, Roughness=0.6, Distortion=0.5)
        tree.links.new(noise.outputs["Fac"], combine.inputs["Green"])
        contrast = node(tree, "ShaderNodeBrightContrast", Bright=0.1, Contrast=0.3)
        tree.links.new(combine.outputs["Color"], contrast.inputs["Color"])
        gamma = node(tree, "ShaderNodeGamma", Gamma=1.8)
        tree.links.new(contrast.outputs["Color"], gamma.inputs["Color"])
        invert = node(tree, "ShaderNodeInvert", Fac=0.8)
        tree.links.new(gamma.outputs["Color"], invert.inputs["Color"])
        tree.links.new(invert.outputs["Color"], n.inputs["Color"])
        return n

    def holed_block(tree):  # the toned block with holes: a Mix Shader with Transparent by a Checker's factor
        mix = tree.nodes.new("ShaderNodeMixShader")
        checker = node(tree, "ShaderNodeTexChecker", Scale=2.5)
        coords = tree.nodes.new("ShaderNodeTexCoord")
        tree.links.new(coords.outputs["Object"], checker.inputs["Vector"])
        tree.links.new(next(o for o in checker.outputs if o.identifier == "Fac"), mix.inputs["Fac"])
        tree.links.new(toned_block(tree).outputs[0], mix.inputs[1])
        tree.links.new(tree.nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[2])
        return mix

    def ramp_light(tree):
        # The ceiling light's colour a Color Ramp across it: its Object x (-0.24..0.24) mapped to 0..1 by a
        # Math Multiply Add. (Not Generated: Cycles 3.4 lights a room from a Generated-coordinate emission
        # graph with a gradient ~4% weaker at the walls than Cycles 5.0 and we do; surfaces agree.)
        n = tree.nodes.new("ShaderNodeEmission")
        strength = tree.nodes.new("ShaderNodeMath")  # Strength from nodes: 5 x 2
        strength.operation, strength.inputs[1].default_value = "MULTIPLY", 2.0
        five = tree.nodes.new("ShaderNodeValue")
        five.outputs[0].default_value = 5.0
        tree.links.new(five.outputs[0], strength.inputs[0])
        tree.links.new(strength.outputs[0], n.inputs["Strength"])
        coords = tree.nodes.new("ShaderNodeTexCoord")
        split = tree.nodes.new("ShaderNodeSeparateColor")
        tree.links.new(coords.outputs["Object"], split.inputs["Color"])
        spread = tree.nodes.new("ShaderNodeMath")
        spread.operation = "MULTIPLY_ADD"
        spread.inputs[1].default_value, spread.inputs[2].default_value = 1.0 / 0.48, 0.5
        tree.links.new(split.outputs["Red"], spread.inputs[0])
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = (2.4, 1.4, 0.5, 1.0)
        ramp.color_ramp.elements[1].color = (0.8, 1.0, 2.0, 1.0)
        tree.links.new(spread.outputs[0], ramp.inputs["Fac"])
        tree.links.new(ramp.outputs["Color"], n.inputs["Color"])
        return n

    floor_uvs(bpy.data.objects["floor"])
    assign("floor", material("node_floor", floor_nodes))
    assign("tall_block", material("ramp_block", ramp_block))
    bpy.data.objects["tall_block"].color = (1.0, 0.75, 0.55, 1.0)
    lift("short_block")  # seen through its holes, its bottom face would be coplanar with the floor
    assign("short_block", material("holed_block", holed_block))
    assign("light", material("ramp_light", ramp_light))
elif feature == "sheen" and not MULTI:  # Blender 3.x: Disney's sheen over the Principled diffuse
    def sheened(base, sheen, tint):
        def build(tree):
            n = principled(base, 0.5)(tree)
            n.inputs["Sheen"].default_value, n.inputs["Sheen Tint"].default_value = sheen, tint
            return n
        return build
    def velvet_cloth(tree):  # a Velvet BSDF (Ashikhmin's) mixed half and half with a Diffuse BSDF
        velvet = tree.nodes.new("ShaderNodeBsdfVelvet")
        velvet.inputs["Color"].default_value = (0.9, 0.8, 0.6, 1.0)
        velvet.inputs["Sigma"].default_value = 0.4
        return mix(diffuse((0.5, 0.3, 0.1)), lambda t: velvet, 0.5)(tree)
    assign("tall_block", material("velvet", sheened((0.15, 0.05, 0.3), 1.0, 0.5)))
    assign("short_block", material("velvet_cloth", velvet_cloth))
    assign("floor", material("sheened_floor", sheened((0.3, 0.3, 0.3), 1.0, 1.0)))
elif feature == "sheen":  # Blender 4+: the microfiber sheen, Principled's top layer and the Sheen BSDF
    def sheened(base, weight, roughness, tint, coat=0.0):
        def build(tree):
            n = principled(base, 0.5)(tree)
            n.inputs["Sheen Weight"].default_value = weight
            n.inputs["Sheen Roughness"].default_value = roughness
            n.inputs["Sheen Tint"].default_value = (*tint, 1.0)
            n.inputs["Coat Weight"].default_value = coat
            return n
        return build

    def sheen_bsdf(distribution, roughness):
        def build(tree):
            sheen = tree.nodes.new("ShaderNodeBsdfSheen")
            sheen.distribution = distribution
            sheen.inputs["Color"].default_value = (0.9, 0.8, 0.6, 1.0)
            sheen.inputs["Roughness"].default_value = roughness
            return sheen
        return build

    def cloth(tree):  # Sheen BSDFs (Microfiber, Ashikhmin) mixed with a Diffuse BSDF: 0.35, 0.25, 0.4
        fibres = mix(diffuse((0.5, 0.3, 0.1)), sheen_bsdf("MICROFIBER", 0.3), 0.35 / 0.75)
        return mix(fibres, sheen_bsdf("ASHIKHMIN", 0.4), 0.25)(tree)
    assign("tall_block", material("velvet", sheened((0.15, 0.05, 0.3), 1.0, 0.5, (1.0, 1.0, 1.0))))
    assign("short_block", material("cloth", cloth))
    assign("floor", material("sheened_floor", sheened((0.3, 0.3, 0.3), 1.0, 0.2, (0.6, 0.8, 1.0), coat=0.3)))
elif feature == "anisotropic":
    def tangent_node(tree, user, **settings):
        t = tree.nodes.new("ShaderNodeTangent")
        for name, value in settings.items():
            setattr(t, name, value)
        tree.links.new(t.outputs["Tangent"], user.inputs["Tangent"])

    def brushed_gold(tree):  # 3.x's Anisotropic BSDF became 4.0's Glossy BSDF with an Anisotropy
        n = microfacet("ShaderNodeBsdfGlossy" if MULTI else "ShaderNodeBsdfAnisotropic", (1.0, 0.77, 0.34), 0.45,
                       Anisotropy=0.8, Rotation=0.1)(tree)
        return n  # its Tangent unconnected: Blender's default, radial about Z

    def brushed_copper(tree):
        n = principled((0.95, 0.64, 0.54), 0.5, metallic=1.0)(tree)
        n.inputs["Anisotropic"].default_value, n.inputs["Anisotropic Rotation"].default_value = 0.9, 0.25
        tangent_node(tree, n, direction_type="RADIAL", axis="X")
        return n

    def brushed_floor(tree):  # stretched across the floor along its UV map's u
        n = principled((0.725, 0.71, 0.68), 0.35, metallic=0.6)(tree)
        n.inputs["Anisotropic"].default_value = 1.0
        tangent_node(tree, n, direction_type="UV_MAP")
        return n
    assign("tall_block", material("brushed_gold", brushed_gold))
    assign("short_block", material("brushed_copper", brushed_copper))
    floor_uvs(bpy.data.objects["floor"])
    assign("floor", material("brushed_floor", brushed_floor))
elif feature == "attributes":
    def painted(obj_name):  # a byte colour attribute on the points, by position; made the render colour
        mesh = bpy.data.objects[obj_name].data
        colours = mesh.color_attributes.new("Paint", "BYTE_COLOR", "POINT")
        for vertex, value in zip(mesh.vertices, colours.data):
            x, y, z = vertex.co
            value.color = (0.2 + 0.6 * (x % 1.0), 0.3 + 0.5 * (y % 1.0), 0.15 + 0.3 * min(z, 1.0), 1.0)
        mesh.color_attributes.render_color_index = list(mesh.color_attributes).index(colours)

    def heated(obj_name):  # a float attribute on the faces
        mesh = bpy.data.objects[obj_name].data
        heat = mesh.attributes.new("warmth", "FLOAT", "FACE")  # ("heat": Cycles' volume attribute)
        for face, value in zip(mesh.polygons, heat.data):
            value.value = (face.index % 4) / 3.0

    def painted_block(tree):  # Diffuse coloured by the Color Attribute node (the render colour attribute)
        d = diffuse((0.8, 0.8, 0.8))(tree)
        tree.links.new(tree.nodes.new("ShaderNodeVertexColor").outputs["Color"], d.inputs["Color"])
        return d

    def heated_block(tree):  # Principled: Base Color a Color Ramp of the Attribute node's Fac ("warmth")
        n = principled((0.8, 0.8, 0.8), 0.4)(tree)
        attribute = tree.nodes.new("ShaderNodeAttribute")
        attribute.attribute_name = "warmth"
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = (0.05, 0.1, 0.6, 1.0)
        ramp.color_ramp.elements[1].color = (0.9, 0.3, 0.05, 1.0)
        tree.links.new(attribute.outputs["Fac"], ramp.inputs["Fac"])
        tree.links.new(ramp.outputs["Color"], n.inputs["Base Color"])
        return n

    def detail_floor(tree):  # a Diffuse whose colour is an image read through a second UV map
        d = diffuse((0.8, 0.8, 0.8))(tree)
        uv = tree.nodes.new("ShaderNodeUVMap")
        uv.uv_map = "Detail"
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image, tex.interpolation = checker_roughness(), "Closest"
        tree.links.new(uv.outputs["UV"], tex.inputs["Vector"])
        tree.links.new(tex.outputs["Color"], d.inputs["Color"])
        return d
    for name in ("tall_block", "short_block", "floor"):
        assign(name, bpy.data.materials.new("placeholder"))  # each its own mesh before painting
    painted("tall_block")
    heated("short_block")
    floor = bpy.data.objects["floor"]
    floor_uvs(floor)  # the render UV map, which the image must not read
    detail = floor.data.uv_layers.new(name="Detail")
    for loop in floor.data.loops:
        co = floor.data.vertices[loop.vertex_index].co
        # the render map shifted by one check: the image's checks inverted where the render map would be read
        detail.data[loop.index].uv = ((co.x + 1) / 2 + 0.25, (co.y + 1) / 2)
    assign("tall_block", material("painted", painted_block))
    assign("short_block", material("heated", heated_block))
    assign("floor", material("detail_floor", detail_floor))
elif feature == "coat":
    assign("tall_block", material("coated_plastic", principled((0.7, 0.1, 0.08), 0.5,
                                                               coat=(1.0, 0.05, 1.5, (1.0, 1.0, 1.0)))))
    assign("short_block", material("coated_gold", principled((1.0, 0.77, 0.34), 0.4, metallic=1.0,
                                                             coat=(0.6, 0.2, 1.6, (0.8, 0.5, 0.3)))))
    assign("floor", material("coated_floor", principled((0.725, 0.71, 0.68), 0.6, coat=(0.5, 0.0, 1.5, (1.0,) * 3))))
elif feature == "beckmann":
    # Beckmann's distribution on a Glossy (the tall block), an anisotropic one in 4+ (the short block; 3.x's
    # Anisotropic BSDF there is isotropic: Cycles 3.x draws anisotropic Beckmann normals with alpha_x on both
    # axes yet weighs them by the anisotropic density, so its BSDF-sampled light is not that BSDF's; 4+
    # samples it properly) and a glossy layer over the floor's diffuse.
    assign("tall_block", material("beckmann_gold", microfacet("ShaderNodeBsdfGlossy", (1.0, 0.77, 0.34), 0.35,
                                                              "BECKMANN")))
    aniso = ("ShaderNodeBsdfGlossy", {"Anisotropy": 0.7}) if MULTI else ("ShaderNodeBsdfAnisotropic",
                                                                          {"Anisotropy": 0.0})
    assign("short_block", material("beckmann_brushed", microfacet(aniso[0], (0.9, 0.9, 0.95), 0.4, "BECKMANN",
                                                                  **aniso[1])))
    assign("floor", material("beckmann_floor", mix(diffuse((0.725, 0.71, 0.68)),
                                                   microfacet("ShaderNodeBsdfGlossy", (0.9, 0.9, 0.9), 0.5,
                                                              "BECKMANN"), 0.5)))
elif feature == "rough_glass":
    lift("short_block")
    lift("tall_block")
    assign("short_block", material("frosted", glass((1.0, 1.0, 1.0), 0.3, 1.45)))
    assign("tall_block", material("tinted", principled((0.8, 0.9, 1.0), 0.2, transmission=1.0)))
elif feature == "plastic":
    assign("tall_block", material("red_plastic", principled((0.7, 0.1, 0.08), 0.4)))
    assign("short_block", material("blue_plastic", principled((0.1, 0.2, 0.7), 0.15)))
    floor_uvs(bpy.data.objects["floor"])
    assign("floor", material("checked_floor", principled((0.725, 0.71, 0.68), 0.5,
                                                         roughness_image=checker_roughness())))
elif feature == "smooth":
    lift("short_block")
    assign("tall_block", material("mirror", glossy((0.9, 0.9, 0.9), 0.0)))
    assign("short_block", material("clear_glass", glass((1.0, 1.0, 1.0), 0.0, 1.5)))
else:
    raise SystemExit(f"unknown feature {feature!r}")

render_and_report(scene, renderer, out, samples, max_depth, seed, feature=feature)
