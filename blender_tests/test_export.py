"""The add-on's export inside both Blenders (the bpy 5.0 module and Debian's `blender -b` 3.4): materials to
closures and emission, instances, modifiers and visibility, normals and UVs, the world, the camera, and
what a re-render with Persistent Data reuses. The facts are gathered by scripts/export_checks.py."""
import numpy as np
import pytest

from blender_helpers import BLENDERS



@pytest.fixture(params=sorted(BLENDERS))
def blender(request, tmp_path):
    def run(check):
        return BLENDERS[request.param]("export_checks.py", check, tmp_path)
    return run


def test_particles_and_custom_normals(blender):
    r = blender("particles_and_custom_normals")
    assert r["error"] is None
    # + the particle cube (also visible itself), the emitter plane and the sphere: 3 meshes;
    # + 25 particle instances of the one cube mesh + those 3 objects.
    assert r["export"]["meshes"] == r["base"]["meshes"] + 3
    assert r["export"]["instances"] == r["base"]["instances"] + 25 + 3
    assert r["custom_min_z"] > 0.999  # custom normals (all +Z) are exported as set


def test_materials_reduce_to_closures_and_emission(blender):
    r = blender("materials")
    m = r["materials"]

    def close(a, b):
        return a == pytest.approx(b, abs=1e-6)

    def only(name):
        closures = m[name]["closures"]
        assert len(closures) == 1, closures
        return closures[0]

    principled = only("principled")
    # Blender 4+ has the layered Principled (Specular IOR Level); 3.x the v1 model.
    assert principled["type"] == ("principled" if r["blender_version"][0] >= 4 else "principled_v1")
    assert close(principled["color"], [0.2, 0.4, 0.6]) and close(m["principled"]["emission"], [0, 0, 0])
    assert close(principled["params"]["ior"], 1.5 if r["blender_version"][0] >= 4 else 1.45)
    assert close(m["principled_emit"]["emission"], [4.0, 2.0, 1.0])  # colour x strength, either socket naming
    assert only("principled_metal")["params"]["metallic"] == 1.0
    assert close(only("diffuse")["color"], [0.1, 0.2, 0.3]) and only("diffuse")["type"] == "diffuse"
    assert m["emission"]["kind"] == "emission" and close(m["emission"]["emission"], [3.0, 3.0, 1.5])
    assert m["emission"]["closures"] == []
    mix = only("mix")  # Mix 0.25: diffuse weighted 0.75, emission 0.25
    assert close(mix["weight"], [0.75] * 3) and close(mix["color"], [0.1, 0.2, 0.3])
    assert close(m["mix"]["emission"], [0.75, 0.75, 0.375])
    assert close(only("add")["weight"], [1.0] * 3) and close(m["add"]["emission"], [3.0, 3.0, 1.5])
    glossy = only("glossy")
    assert glossy["type"] == "glossy" and close(glossy["roughness"], 0.3)
    glass = only("glass")
    assert glass["type"] == "glass" and close(glass["params"]["ior"], 1.33) and close(glass["roughness"], 0.1)
    rough = only("rough_image")
    assert rough["roughness_texture"]["name"] == "roughness_image" and rough["roughness_texture"]["srgb"] is False
    # Its object-space normal map reads the same image (the same texture: one image, one lookup setting).
    assert m["rough_image"]["normal_map"] == {"space": "object", "strength": 1.0, "graph": None,
                                              "texture": rough["roughness_texture"]}
    assert m["glossy"]["normal_map"] is None and m["glossy"]["bump"] is None
    # The Bump over a Normal Map: both, Invert as a negative distance.
    bumped = m["bumped"]
    assert bumped["normal_map"]["space"] == "tangent" and bumped["normal_map"]["texture"]["name"] == "height_image"
    assert bumped["bump"]["texture"] == bumped["normal_map"]["texture"]
    assert close(bumped["bump"]["strength"], 0.8) and close(bumped["bump"]["distance"], -0.5)
    # Nodes on a Bump's Height and a Normal Map's Color: shader graphs the core differences / reads.
    noisy = m["noise_bump"]
    assert noisy["bump"]["graph"][0] == "coordinates" and noisy["bump"]["graph"][-1] == "noise"
    assert noisy["bump"]["texture"] is None and noisy["normal_map"]["texture"] is None
    assert noisy["normal_map"]["graph"][-1] == "mix" and "image:normal_image" in noisy["normal_map"]["graph"]
    assert {"bump_graph", "normal_map_graph"} <= set(noisy["arguments"]), noisy["arguments"]
    assert "bump" not in noisy["arguments"] and "normal_map" not in noisy["arguments"]
    assert "bump" in bumped["arguments"] and "bump_graph" not in bumped["arguments"]
    assert m["attribute_bump"]["bump"] is None and "attribute_bump" in m
    # Alpha: an image's Alpha output covers the Principled and uncovers a white Transparent; a constant
    # Alpha weights the two; a Mix by an image's Color weights its first shader by 1 - a, its second by a.
    cutout = m["cutout"]
    assert [(c["type"], c["coverage"]) for c in cutout["closures"]] == [
        (principled["type"], "alpha"), ("transparent", "inverse_alpha")]
    assert cutout["alpha"]["name"] == "leaf_image" and cutout["alpha"]["shape"] == [2, 4, 1]
    assert cutout["alpha"]["srgb"] is False and cutout["alpha"]["dtype"] == "uint8"
    ghost = m["ghost"]["closures"]
    assert [c["type"] for c in ghost] == [principled["type"], "transparent"] and m["ghost"]["alpha"] is None
    assert close(ghost[0]["weight"], [0.4] * 3) and close(ghost[1]["weight"], [0.6] * 3)
    fence = m["fence"]
    assert [(c["type"], c["coverage"]) for c in fence["closures"]] == [
        ("transparent", "inverse_alpha"), ("diffuse", "alpha")]
    assert close(fence["closures"][0]["color"], [0.5, 0.6, 0.7]) and fence["alpha"]["shape"] == [2, 4, 3]
    # An image on an Emission colour: the material emits its strength times the image.
    glowing = m["glowing"]
    assert glowing["kind"] == "emission" and close(glowing["emission"], [4.0] * 3) and glowing["closures"] == []
    assert glowing["emission_texture"]["name"] == "glow_image"
    crowded = m["crowded"]["closures"]
    assert [c["type"] for c in crowded] == ["principled"] * 2 or [c["type"] for c in crowded] == ["principled_v1"] * 2
    assert sorted(round(c["weight"][0], 6) for c in crowded) == [0.1, 0.8]  # one of the two 0.1s is left out
    warnings = " ".join(r["warnings"])
    assert "'unsupported'" in warnings and "WaxyNode" in warnings
    assert "'glossy'" not in warnings and "'glass'" not in warnings and "'principled_metal'" not in warnings
    assert "MyNormalMap" not in warnings and "'crowded'" in warnings and "left out" in warnings
    assert "'bumped'" not in warnings and "'noise_bump'" not in warnings
    assert "AttributeBump" in warnings and "ShaderNodeTexIES" in warnings
    assert not any(f"'{name}'" in warnings for name in ("cutout", "ghost", "fence", "glowing"))
    assert "Object 'bare': mesh 'm_bare' has no UV map" in warnings and "'o_principled_image'" not in warnings
    # Texture and colour nodes become a shader graph (shader_graphs.py): a Checker of Generated coordinates;
    # a node it does not know leaves the colour's own value, named in the warning.
    assert "'textured'" not in warnings and only("textured")["graph"] == [
        "coordinates", "constant", "constant", "constant", "checker"]
    assert "'noisy'" in warnings and "MyAttribute" in warnings and only("noisy")["graph"] is None
    assert close(only("noisy")["color"], [0.1, 0.2, 0.3])
    assert sum("'unsupported'" in w for w in r["warnings"]) == 1  # one warning per material
    # Anisotropy as the core's ratio and rotation (Glossy's negative anisotropy: alpha_x = alpha / (1 + a)),
    # Principled's aspect sqrt(1 - 0.9 a); their tangents, a UV map's needing the mesh's tangents.
    brushed, odd = only("brushed"), only("brushed_odd")
    assert close(brushed["params"]["anisotropy_ratio"], 2.0) and close(brushed["params"]["anisotropic_rotation"], 0.2)
    assert m["brushed"]["tangent"] == "uv_map" and m["brushed"]["needs_tangents"]
    assert "'OtherUVs' is rendered with the render UV map" in warnings
    assert close(odd["params"]["anisotropy_ratio"], 1 / (1 - 0.45) ** 0.5)
    assert m["brushed_odd"]["tangent"] == "radial_z" and not m["brushed_odd"]["needs_tangents"]
    assert "OddTangent" in warnings and "default radial tangent" in warnings
    assert m["glossy"]["tangent"] is None and "anisotropy_ratio" not in only("glossy")["params"]
    # Mesh attributes: one the mesh lacks reads 0 (warned with the mesh), an object's is not supported.
    assert only("attribute_missing")["graph"] == ["attribute"]
    assert "mesh 'm_attribute_missing' has no attribute 'nonexistent'" in warnings
    assert only("attribute_object")["graph"] is None and "Object attributes are not supported" in warnings
    # Image textures: Principled base colour, Diffuse colour (through a Mapping node, noted), mixed.
    tex = only("principled_image")["texture"]
    assert tex == {"name": "base_image", "shape": [2, 4, 3], "dtype": "uint8", "srgb": True, "wrap": "repeat",
                   "filter": "linear"}
    assert only("principled_image")["color"] == [1.0, 1.0, 1.0]
    # Through a Mapping node (its Vector unlinked: (0, 0, 0), as in Cycles): a graph reading the image at the
    # mapped point (Cubic as Cycles renders it, its Box projection as Box).
    mapped = only("mapped_image")
    assert mapped["texture"] is None and mapped["graph"] == [
        "constant", "constant", "constant", "constant", "mapping", "image:mapped_image:box"]
    assert "MyMapping" not in warnings and "Cubic interpolation" not in warnings and "projection" not in warnings
    assert only("missing_image")["texture"] is None and "has no image" in warnings
    mixed = only("mixed_image")
    assert mixed["texture"]["name"] == "mixed_image" and close(mixed["weight"], [0.5] * 3)
    assert close(m["mixed_image"]["emission"], [1.5, 1.5, 0.75])


def test_instances_modifiers_and_visibility(blender):
    r = blender("instances")
    base, export, scene = r["base_export"], r["export"], r["scene"]
    # +1 subdivided cube (render levels 2: 6 x 16 quads) shared by 3 collection instances,
    # +1 triangle shared by 2 linked duplicates and the holdout (it is a hole in the image, placed like
    # any instance); the render-hidden object is left out.
    assert export["meshes"] == base["meshes"] + 2
    assert export["instances"] == base["instances"] + 3 + 2 + 1
    assert export["triangles"] == 24 + 6 * 16 * 2 + 1
    assert scene["instances"] == export["instances"] and r["error"] is None
    # Object Info: the collection's instances keep Blender's random ids (three different ones); a real
    # object gets Cycles' hash of its name ('Cube' hashes to 1344934367, as Cycles renders 0.3131 for it),
    # its Color and Pass Index.
    assert r["cube_ids"] == r["blender_cube_ids"] and len(set(r["cube_ids"])) == 3, r["cube_ids"]
    dup_a, dup_b = r["info"]["dup_a"], r["info"]["dup_b"]
    assert dup_a["random_id"] == r["dup_a_hash"] != dup_b["random_id"] and r["cube_hash"] == 1344934367
    assert dup_a["color"] == pytest.approx((0.2, 0.4, 0.6, 0.8)) and dup_a["pass_index"] == 7
    assert dup_b["color"] == pytest.approx((1.0, 1.0, 1.0, 1.0)) and dup_b["pass_index"] == 0


def test_smooth_normals_and_uvs(blender):
    r = blender("normals_and_uvs")
    assert r["has_normals"] and r["min_cos_normal_radial"] > 0.999  # a smooth sphere's normals are radial
    assert r["has_uvs"] and 0.0 <= r["uv_range"][0] < r["uv_range"][1] <= 1.0
    assert not r["untextured_has_uvs"]  # skipped: no texture reads them
    # With a normal map: Blender's tangents per corner, unit and across the (smooth) normals.
    assert r["tangent_shape"] == [r["triangles"], 3, 4] and r["mapped_warnings"] == []
    assert r["tangent_lengths"][0] > 0.999 and r["tangent_lengths"][1] < 1.001
    assert r["max_tangent_normal_cos"] < 1e-3 and set(r["signs"]) <= {-1.0, 1.0}
    assert not r["ngon_tangents"] and any("'ngon'" in w and "tangents" in w for w in r["ngon_warnings"])
    assert not r["flat_has_normals"]


def test_world_environment_export(blender):
    r = blender("world_environment")
    assert r["has_environment"] and r["has_light"]
    assert r["strength"] == pytest.approx([1.5, 1.5, 1.5])
    assert r["shape"] == [4, 8, 3] and r["dtype"] == "float32" and r["filter"] == "linear"
    # Mapping rotation 90 degrees about Z: world +x goes to the map's +y (rows of the rotation).
    assert np.allclose(r["rotation"], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)
    assert any("SkyMapping" in w and "location" in w for w in r["warnings"])


def test_camera_export(blender):
    r = blender("camera")
    assert r["projection"] == "perspective" and r["fit"] == "vertical"
    assert r["fov"] == pytest.approx(r["expected_fov"], rel=1e-6)
    assert r["shift"] == pytest.approx([0.1, -0.05]) and r["clip"] == pytest.approx([0.5, 50.0])
    assert r["size"] == [20, 15]  # 40 x 30 at 50 %
    # Border x 0.25-0.75, y 0-0.5 (y up) of 20 x 15, truncated like Blender: rows 8-15 from the top.
    assert r["border"] == [5, 8, 15, 15]
    assert r["matrix_column_norms"] == pytest.approx([1.0, 1.0, 1.0])
    assert r["pixel_aspect"] == pytest.approx(1.5) and r["warnings"] == []  # pixel aspect Y / X


def test_panoramic_camera_export(blender):
    r = blender("panorama")
    assert sorted(r["types"]) == sorted(r["blender_types"])  # every type this Blender offers is mapped
    for kind, c in r["types"].items():
        assert c["projection"] == "panoramic" and c["panorama_type"] == kind.lower()
        assert c["longitude_min"] == pytest.approx(-1.25) and c["latitude_max"] == pytest.approx(0.75)
        assert c["fisheye_lens"] == pytest.approx(8.0) and c["fisheye_fov"] == pytest.approx(3.0)
        assert c["fisheye_polynomial"][1] == pytest.approx(-0.02)
        # 40 x 30, Auto fit: the 30 mm sensor across the width, the height in proportion.
        assert c["sensor_width"] == pytest.approx(30.0) and c["sensor_height"] == pytest.approx(22.5)
    if "CENTRAL_CYLINDRICAL" in r["types"]:  # Blender 4.5+: its heights over the cylinder's radius (2)
        c = r["types"]["CENTRAL_CYLINDRICAL"]
        assert c["longitude_max"] == pytest.approx(1.0)
        assert [c["cylinder_height_min"], c["cylinder_height_max"]] == pytest.approx([-0.25, 0.75])


def test_depth_of_field_export(blender):
    r = blender("depth_of_field")
    assert r["off"] is None
    # Radius = focal length / (2 f-stop), the lens's mm in metres; blades 0 is a disc.
    assert r["distance"] == pytest.approx({"aperture_radius": 0.035 / 2.8, "focus_distance": 2.5,
                                           "aperture_blades": 0, "aperture_rotation": 0.3, "aperture_ratio": 1.6})
    assert r["object"]["focus_distance"] == pytest.approx(3.0, rel=1e-5)  # 3 along the axis, 1.5 aside
    assert r["object"]["aperture_blades"] == 6
    assert r["ortho"]["aperture_radius"] == pytest.approx(1.0 / 2.8)  # orthographic: 1 / (2 f-stop)


def test_rerenders_reuse_what_did_not_change(blender):
    """Persistent Data on: the second of two renders skips what the edit in between did not touch, and
    renders exactly (bit for bit) what a fresh render of the edited scene renders, except when it reuses
    training (only the window width changed): then its image is another unbiased estimate (mean within 5%
    at 16 spp on 24x24, a loose bound on noise; core/tests/test_reuse.py tests the unbiasedness)."""
    result = blender("reuse")
    # The signature sees a value inside a node graph and a normal map's strength (it once held neither: a
    # viewport kept its scene unchanged after such an edit), and nothing where nothing changed.
    assert result["signature_sees"] == {"none": False, "graph_value": True, "map_strength": True}
    r = {name: step for name, step in result.items() if isinstance(step, dict) and name != "signature_sees"}
    joined = {name: " | ".join(step["skipped"]) for name, step in r.items()}
    for step in r.values():
        assert step["fresh_skipped"] == [] or all("export" not in s and "BVH" not in s for s in step["fresh_skipped"])
    u = r["unchanged"]
    assert "7 of 7 meshes unchanged" in joined["unchanged"] and "BVH" in joined["unchanged"] and u["reused_training"]
    assert abs(u["mean"] / u["fresh_mean"] - 1) < 0.05
    w = r["window_width"]
    assert w["reused_training"] and "BVH" in joined["window_width"]
    assert abs(w["mean"] / w["fresh_mean"] - 1) < 0.05
    c = r["cache_resolution"]  # training must be redone, the scene is the same
    assert not c["reused_training"] and "BVH" in joined["cache_resolution"] and c["identical_to_fresh"]
    m = r["moved"]  # a transform: every mesh reused, the BVH rebuilt
    assert "7 of 7 meshes unchanged" in joined["moved"] and "BVH" not in joined["moved"] and m["identical_to_fresh"]
    e = r["edited"]  # the edited wall re-read, the 6 other meshes reused
    assert "6 of 7 meshes unchanged" in joined["edited"] and "BVH" not in joined["edited"] and e["identical_to_fresh"]
    assert not e["reused_training"]
    mat = r["material"]
    # A material edit: the meshes and the BVH stay, only the shading is swapped (and renders what a fresh
    # scene renders, bit for bit); the training is redone.
    assert "BVH: only materials, lamps or the world changed" in joined["material"]
    assert mat["identical_to_fresh"] and not mat["reused_training"]
    # A normal map added to the white material: only a node tree changed, but the four meshes wearing it
    # (floor, ceiling, back wall, block) are read again for their UV tangents (the floor has UVs) and the
    # scene is rebuilt with them, rendering what a fresh scene renders; the red, green and light stay.
    nm = r["normal_map"]
    assert "3 of 7 meshes unchanged" in joined["normal_map"] and nm["identical_to_fresh"]
    # The map shows: 98% of the pixels changed (measured); a stale floor without tangents would leave the
    # map out and render the image before the edit bit for bit (the same seed), 0% changed.
    assert nm["changed_pixels"] > 0.2
    # Edits inside node graphs and of a normal map's strength are shading edits too: each renders what a
    # fresh scene renders and shows (a scene kept as "unchanged" would render the image before the edit).
    for name in ("noise", "noise_scale", "normal_strength"):
        assert r[name]["identical_to_fresh"] and r[name]["changed_pixels"] > 0.01, (name, r[name])
        assert "BVH: the scene is unchanged" not in joined[name], joined[name]
