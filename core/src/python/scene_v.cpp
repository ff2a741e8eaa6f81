// adrrs_core.Scene: meshes, instances, materials, textures, lamps and the world, as arrays and dicts.
#include "convert.h"

namespace adrrs::python {

namespace {
// Rays given as two (R, 3) float32 arrays, with one interval for all.
std::vector<Accelerator::Query> read_queries(nb::handle origins, nb::handle directions, float tnear, float tfar) {
    const auto o = read_array<float>(origins, "origins", {-1, 3}, "a float32 array of shape (R, 3)");
    const auto d = read_array<float>(directions, "directions", {-1, 3}, "a float32 array of shape (R, 3)");
    if (o.size() != d.size()) throw nb::value_error("origins and directions differ in length");
    std::vector<Accelerator::Query> q(o.size() / 3);
    for (size_t i = 0; i < q.size(); ++i)
        q[i] = {{o[3 * i], o[3 * i + 1], o[3 * i + 2]}, {d[3 * i], d[3 * i + 1], d[3 * i + 2]}, tnear, tfar};
    return q;
}

// Calls trace(first, count) over rays [0, n): packets of Accelerator::kPacketWidth, or one at a time.
template <typename Fn>
void in_batches(size_t n, bool packets, Fn&& trace) {
    const size_t width = packets ? size_t(Accelerator::kPacketWidth) : 1;
    for (size_t i = 0; i < n; i += width) trace(i, int(std::min(n - i, width)));
}
}  // namespace

void bind_scene(nb::module_& m) {
    nb::class_<Scene>(m, "Scene")
        .def(nb::init<>())
        .def(
            "add_mesh",
            [](Scene& s, nb::handle positions, nb::handle triangles, nb::handle material_ids, nb::handle normals,
               nb::handle uvs, const std::string& name, nb::handle tangents, nb::handle attributes) {
                Mesh mesh;
                mesh.name = name;
                auto pos = read_array<float>(positions, "positions", {-1, 3}, "a float32 array of shape (N, 3)");
                require_finite(pos, 3, "positions");
                mesh.positions = to_vec3(pos);
                mesh.indices = read_array<uint32_t>(triangles, "triangles", {-1, 3}, "a uint32 array of shape (M, 3)");
                const size_t num_tris = mesh.indices.size() / 3;
                for (size_t i = 0; i < mesh.indices.size(); ++i)
                    if (mesh.indices[i] >= mesh.positions.size())
                        throw nb::value_error(("triangles[" + std::to_string(i / 3) + "] references vertex " +
                                               std::to_string(mesh.indices[i]) + " but positions has " +
                                               std::to_string(mesh.positions.size()) + " rows")
                                                  .c_str());
                mesh.material_ids =
                    read_array<uint32_t>(material_ids, "material_ids", {-1}, "a uint32 array of shape (M,)");
                if (mesh.material_ids.size() != num_tris)
                    throw nb::value_error(("material_ids: has " + std::to_string(mesh.material_ids.size()) +
                                           " entries for " + std::to_string(num_tris) + " triangles")
                                              .c_str());
                if (!normals.is_none()) {
                    auto n = read_array<float>(normals, "normals", {int64_t(num_tris), 3, 3},
                                               "a float32 array of shape (M, 3, 3) (one normal per triangle corner)");
                    require_finite(n, 9, "normals");
                    mesh.corner_normals = to_vec3(n);
                }
                if (!uvs.is_none()) {
                    mesh.corner_uvs =
                        read_array<float>(uvs, "uvs", {int64_t(num_tris), 3, 2},
                                          "a float32 array of shape (M, 3, 2) (one uv per triangle corner)");
                    require_finite(mesh.corner_uvs, 6, "uvs");
                }
                if (!tangents.is_none()) {
                    if (uvs.is_none()) throw nb::value_error("tangents: need the uvs they were computed from");
                    mesh.corner_tangents = read_array<float>(
                        tangents, "tangents", {int64_t(num_tris), 3, 4},
                        "a float32 array of shape (M, 3, 4) (per triangle corner: tangent xyz, bitangent sign)");
                    require_finite(mesh.corner_tangents, 12, "tangents");
                }
                if (!attributes.is_none()) {
                    if (!nb::isinstance<nb::dict>(attributes))
                        throw nb::type_error("attributes: must be a dict of name -> float32 array (M, 3, C)");
                    for (auto [key, value] : nb::borrow<nb::dict>(attributes)) {
                        MeshAttribute a;
                        a.name = nb::cast<std::string>(key);
                        const std::string what = "attributes['" + a.name + "']";
                        const auto data = read_array<float>(value, what.c_str(), {int64_t(num_tris), 3, -1},
                                                            "a float32 array of shape (M, 3, C), C from 1 to 4");
                        a.components = num_tris > 0 ? int(data.size() / (3 * num_tris)) : 4;
                        if (a.components < 1 || a.components > 4)
                            throw nb::value_error((what + ": 1 to 4 components per corner").c_str());
                        require_finite(data, size_t(a.components), what.c_str());
                        a.corners.assign(12 * num_tris, 0.f);
                        for (size_t c = 0; c < 3 * num_tris; ++c)
                            for (int k = 0; k < a.components; ++k)
                                a.corners[4 * c + size_t(k)] = data[size_t(a.components) * c + size_t(k)];
                        mesh.attributes.push_back(std::move(a));
                    }
                }
                return s.add_mesh(std::move(mesh));
            },
            nb::arg("positions"), nb::arg("triangles"), nb::arg("material_ids"), nb::arg("normals") = nb::none(),
            nb::arg("uvs") = nb::none(), nb::arg("name") = "", nb::arg("tangents") = nb::none(),
            nb::arg("attributes") = nb::none(),
            "Add a mesh in object space; returns its id. It is not visible until instanced. tangents: the UV "
            "map's tangent frame per corner (Blender's MeshLoop.tangent and bitangent_sign), for normal maps. "
            "attributes: {name: float32 (M, 3, C)} per corner, C 1 to 4 (a value, a UV map, a vector, a colour "
            "with alpha), what shader graphs' 'attribute' nodes read by name.")
        .def(
            "add_instance",
            [](Scene& s, uint32_t mesh, nb::handle transform, bool holdout, bool camera, bool shadow, bool diffuse,
               bool glossy, bool transmission, uint32_t random_id, std::tuple<float, float, float, float> color,
               int32_t pass_index) {
                const uint8_t flags = (holdout ? kInstanceHoldout : 0) | (camera ? 0 : kInstanceCameraHidden) |
                                      (shadow ? 0 : kInstanceShadowHidden) | (diffuse ? 0 : kInstanceDiffuseHidden) |
                                      (glossy ? 0 : kInstanceGlossyHidden) |
                                      (transmission ? 0 : kInstanceTransmissionHidden);
                ObjectInfo info;
                info.random = float(random_id) * (1.f / 4294967296.f);  // as Cycles: float(id) / float(2^32 - 1)
                const auto [r, g, b, a] = color;
                if (!std::isfinite(r) || !std::isfinite(g) || !std::isfinite(b) || !std::isfinite(a))
                    throw nb::value_error("add_instance: color must be finite");
                info.color = Color(r, g, b);
                info.alpha = a;
                info.pass_index = float(pass_index);
                return s.add_instance(mesh, read_matrix(transform, "transform"), flags, info);
            },
            nb::arg("mesh"), nb::arg("transform"), nb::arg("holdout") = false, nb::arg("camera") = true,
            nb::arg("shadow") = true, nb::arg("diffuse") = true, nb::arg("glossy") = true,
            nb::arg("transmission") = true, nb::arg("random_id") = 0u,
            nb::arg("color") = std::make_tuple(1.f, 1.f, 1.f, 1.f), nb::arg("pass_index") = 0,
            "Place mesh `mesh` with a 4x4 object-to-world matrix; returns its id. holdout: camera rays that hit "
            "it leave the pixel black with alpha 0; camera/shadow False: those rays pass through it; "
            "diffuse/glossy/transmission False: rays scattered by a diffuse lobe, a glossy reflection or a "
            "refraction pass through it (for instances that emit nothing). random_id, color (RGBA), pass_index: "
            "what Object Info nodes read (Blender's DepsgraphObjectInstance.random_id, Object.color, pass_index).")
        .def(
            "add_material",
            [](Scene& s, const std::string& kind, std::tuple<float, float, float> albedo,
               std::tuple<float, float, float> emission, const std::string& name, int32_t albedo_texture,
               nb::handle closures, int32_t normal_map, const std::string& normal_space, float normal_strength,
               bool normal_bend_every_lobe, int32_t bump, float bump_strength, float bump_distance,
               int32_t alpha_texture, int32_t emission_texture, int32_t alpha_graph, int32_t emission_graph,
               int32_t normal_map_graph, int32_t bump_graph, const std::string& tangent) {
                Material mat;
                mat.name = name;
                mat.tangent = parse_enum(tangent, "tangent", kTangentSources);
                if (normal_map < -1) throw nb::value_error("normal_map must be a texture index or -1");
                if (!std::isfinite(normal_strength)) throw nb::value_error("normal_strength must be finite");
                mat.normal_map.texture = normal_map;
                mat.normal_map.space = parse_enum(normal_space, "normal_space", kNormalMapSpaces);
                mat.normal_map.strength = normal_strength;
                mat.bend_every_lobe = normal_bend_every_lobe;
                if (bump < -1) throw nb::value_error("bump must be a texture index or -1");
                if (!std::isfinite(bump_strength) || !std::isfinite(bump_distance))
                    throw nb::value_error("bump_strength and bump_distance must be finite");
                mat.bump = {bump, -1, bump_strength, bump_distance};
                if (normal_map_graph < -1 || bump_graph < -1)
                    throw nb::value_error("normal_map_graph and bump_graph must be graph indices or -1");
                if ((normal_map_graph >= 0 && normal_map >= 0) || (bump_graph >= 0 && bump >= 0))
                    throw nb::value_error("give a texture or a graph for the normal map (the bump), not both");
                mat.normal_map.graph = normal_map_graph;
                mat.bump.graph = bump_graph;
                if (alpha_texture < -1) throw nb::value_error("alpha_texture must be a texture index or -1");
                mat.alpha_texture = alpha_texture;
                if (emission_texture < -1) throw nb::value_error("emission_texture must be a texture index or -1");
                mat.emission_texture = emission_texture;
                if (alpha_graph < -1 || emission_graph < -1)
                    throw nb::value_error("alpha_graph and emission_graph must be graph indices or -1");
                if ((alpha_graph >= 0 && alpha_texture >= 0) || (emission_graph >= 0 && emission_texture >= 0))
                    throw nb::value_error("give a texture or a graph for the alpha (the emission), not both");
                mat.alpha_graph = alpha_graph;
                mat.emission_graph = emission_graph;
                mat.kind = parse_enum(kind, "kind", kMaterialKinds);
                mat.emission = read_color(emission, "emission", false);
                if (albedo_texture < -1) throw nb::value_error("albedo_texture must be a texture index or -1");
                if (!closures.is_none()) {
                    if (kind != "surface")
                        throw nb::value_error(
                            "closures need kind='surface' (albedo and albedo_texture then do not apply)");
                    if (!nb::isinstance<nb::sequence>(closures) || nb::isinstance<nb::str>(closures))
                        throw nb::type_error("closures must be a list of dicts");
                    size_t i = 0;
                    for (nb::handle item : closures) mat.closures.push_back(read_closure(item, i++));
                } else if (mat.kind == MaterialKind::Surface) {
                    ClosureSpec diffuse;  // the plain albedo form: one Lambertian closure
                    diffuse.type = ClosureType::Diffuse;
                    diffuse.color = read_color(albedo, "albedo", true);
                    diffuse.color_texture = albedo_texture;
                    mat.closures.push_back(diffuse);
                }
                return s.add_material(std::move(mat));
            },
            nb::arg("kind") = "diffuse", nb::arg("albedo") = std::make_tuple(0.8f, 0.8f, 0.8f),
            nb::arg("emission") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("name") = "", nb::arg("albedo_texture") = -1,
            nb::arg("closures") = nb::none(), nb::arg("normal_map") = -1, nb::arg("normal_space") = "tangent",
            nb::arg("normal_strength") = 1.f, nb::arg("normal_bend_every_lobe") = false, nb::arg("bump") = -1,
            nb::arg("bump_strength") = 1.f, nb::arg("bump_distance") = 1.f, nb::arg("alpha_texture") = -1,
            nb::arg("emission_texture") = -1, nb::arg("alpha_graph") = -1, nb::arg("emission_graph") = -1,
            nb::arg("normal_map_graph") = -1, nb::arg("bump_graph") = -1, nb::arg("tangent") = "radial_z",
            "Append a material; returns its index for material_ids. normal_map: a texture (add_texture, linear) "
            "read as a normal map in normal_space ('tangent': on meshes with tangents; 'object', 'world', and "
            "Blender's 'blender_object', 'blender_world' with y and z flipped) on meshes with UVs, blended by "
            "normal_strength; bump: a texture whose luminance is a height field (Blender's Bump node, after "
            "the normal map): the normal becomes normalize(N - bump_distance grad h), blended by bump_strength. "
            "Where a map or bump tilts the normal away from the view, glossy and glass lobes (with "
            "normal_bend_every_lobe, as Cycles 3.x, all lobes) take it bent back towards the surface's. "
            "alpha_texture: a texture whose luminance a(u, v) scales the closures with 'coverage': 'alpha' "
            "(by a) or 'inverse_alpha' (by 1 - a), for cut-outs. emission_texture: a texture whose colour "
            "multiplies `emission` (on meshes with UVs). alpha_graph, emission_graph: a shader graph (add_graph) "
            "instead of "
            "the alpha texture (its first channel) or the emission texture; normal_map_graph, bump_graph: "
            "instead of the normal map's texture (the graph's colour) or the bump's (its first channel: the "
            "height), at any coordinates. tangent: what closures with an anisotropy_ratio align with, as "
            "Blender's Tangent node: 'radial_x', 'radial_y', 'radial_z' (around that axis of the Generated "
            "coordinates; Blender's default) or 'uv_map' (the mesh's tangents: add_mesh(tangents=...)). "
            "kind='diffuse': "
            "Lambertian with `albedo` "
            "(times the texture albedo_texture from add_texture, if given). kind='surface' with `closures`: a "
            "list of dicts, each {'type': "
            "'diffuse'|'glossy'|'glass'|'principled'|'principled_v1'|'sheen'|'velvet'|'translucent', "
            "'weight': "
            "rgb, "
            "'color': rgb, "
            "'roughness', 'ior', 'metallic', 'specular_level', 'specular_tint': rgb, 'transmission', 'coat', "
            "'coat_roughness', 'coat_ior', 'coat_tint': rgb, 'sheen', 'sheen_roughness', 'sheen_color': rgb, "
            "'color_texture', 'roughness_texture', 'energy_compensation', 'separable_shadowing', 'beckmann', "
            "'coverage'} "
            "('transparent': Blender's Transparent BSDF, weight x color going straight through; Blender's shader "
            "nodes; Mix/Add "
            "folded into the weights). kind='emission': emits only.")
        .def(
            "add_texture",
            [](Scene& s, nb::handle pixels, bool srgb, const std::string& wrap, const std::string& filter) {
                return s.add_texture(read_texture(pixels, srgb, parse_enum(wrap, "wrap", kTextureWraps), filter));
            },
            nb::arg("pixels"), nb::arg("srgb") = true, nb::arg("wrap") = "repeat", nb::arg("filter") = "linear",
            "Add an image texture (rows bottom to top, as Blender stores them): uint8 texels are decoded with the "
            "sRGB transfer function when srgb (else as linear), float32 texels are linear. wrap: repeat, extend, "
            "clip or mirror; filter: linear, closest or cubic (the cubic B-spline). Returns its index.")
        .def(
            "add_graph",
            [](Scene& s, nb::handle nodes) {
                try {
                    return s.add_graph(read_graph(nodes));
                } catch (const std::invalid_argument& e) {
                    throw nb::value_error(e.what());
                }
            },
            nb::arg("nodes"),
            "Add a shader graph (texture and colour nodes, shader_graph.h) over the textures added so far; "
            "returns its index for a closure's 'color_graph' or 'roughness_graph'. nodes: dicts in evaluation "
            "order, {'op', 'mode', 'inputs': [earlier node indices], 'value', 'texture', 'table', 'clamp', "
            "'clamp_factor'}; the last node's value is the graph's.")
        .def(
            "add_udim_texture",
            [](Scene& s, nb::list tiles, const std::string& wrap, const std::string& filter) {
                const TextureWrap w = parse_enum(wrap, "wrap", kTextureWraps);
                std::vector<std::pair<uint32_t, Texture>> read;
                for (nb::handle item : tiles) {
                    nb::tuple t;
                    if (!nb::try_cast(item, t) || t.size() != 3)
                        throw nb::value_error("tiles: expected a list of (number, pixels, srgb) tuples");
                    uint32_t number = 0;
                    bool srgb = false;
                    if (!nb::try_cast(t[0], number) || !nb::try_cast(t[2], srgb))
                        throw nb::value_error("tiles: expected a list of (number, pixels, srgb) tuples");
                    read.emplace_back(number, read_texture(t[1], srgb, w, filter));
                }
                return s.add_texture(Texture::udim(std::move(read)));
            },
            nb::arg("tiles"), nb::arg("wrap") = "repeat", nb::arg("filter") = "linear",
            "Add a UDIM (tiled) image texture from (number, pixels, srgb) tiles, numbers 1001..1999, pixels as "
            "for add_texture; UVs with no tile read magenta, as in Cycles. Returns its index.")
        .def(
            "add_lamp",
            [](Scene& s, const std::string& kind, std::tuple<float, float, float> position,
               std::tuple<float, float, float> direction, std::tuple<float, float, float> intensity,
               std::tuple<float, float, float> radiance, std::tuple<float, float, float> irradiance, float radius,
               bool sphere, nb::handle spot_frame, float spot_cos_half, float spot_smooth, bool spot_cosine,
               float half_angle, bool tangent_disk, std::tuple<float, float, float> axis_u,
               std::tuple<float, float, float> axis_v, bool ellipse, float spread) {
                auto vec = [](const std::tuple<float, float, float>& t) {
                    return Vec3(std::get<0>(t), std::get<1>(t), std::get<2>(t));
                };
                Lamp l;
                if (kind == "point" || kind == "spot") {
                    l.kind = LampKind::Point;
                    l.spot = kind == "spot";
                } else if (kind == "sun") {
                    l.kind = LampKind::Sun;
                } else if (kind == "area") {
                    l.kind = LampKind::Area;
                } else {
                    throw nb::value_error(
                        ("kind: unknown value '" + kind + "' (choose from 'point', 'spot', 'sun', 'area')").c_str());
                }
                l.position = vec(position);
                l.direction = vec(direction);
                l.intensity = read_signed_color(intensity, "intensity");
                l.radiance = read_signed_color(radiance, "radiance");
                l.irradiance = read_signed_color(irradiance, "irradiance");
                l.radius = radius;
                l.sphere = sphere;
                if (!spot_frame.is_none()) {
                    const auto m =
                        read_array<float>(spot_frame, "spot_frame", {3, 3}, "a float32 array of shape (3, 3)");
                    for (int r = 0; r < 3; ++r) l.spot_frame[r] = {m[3 * r], m[3 * r + 1], m[3 * r + 2]};
                }
                l.spot_cos_half = spot_cos_half;
                l.spot_smooth = spot_smooth;
                l.spot_cosine = spot_cosine;
                l.half_angle = half_angle;
                l.tangent_disk = tangent_disk;
                l.axis_u = vec(axis_u);
                l.axis_v = vec(axis_v);
                l.ellipse = ellipse;
                l.spread = spread;
                try {
                    return s.add_lamp(l);
                } catch (const std::invalid_argument& e) {
                    throw nb::value_error(e.what());
                }
            },
            nb::arg("kind"), nb::arg("position") = std::make_tuple(0.f, 0.f, 0.f),
            nb::arg("direction") = std::make_tuple(0.f, 0.f, 1.f),
            nb::arg("intensity") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("radiance") = std::make_tuple(0.f, 0.f, 0.f),
            nb::arg("irradiance") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("radius") = 0.f, nb::arg("sphere") = false,
            nb::arg("spot_frame") = nb::none(), nb::arg("spot_cos_half") = -1.f, nb::arg("spot_smooth") = 0.f,
            nb::arg("spot_cosine") = false, nb::arg("half_angle") = 0.f, nb::arg("tangent_disk") = false,
            nb::arg("axis_u") = std::make_tuple(0.5f, 0.f, 0.f), nb::arg("axis_v") = std::make_tuple(0.f, 0.5f, 0.f),
            nb::arg("ellipse") = false, nb::arg("spread") = kPi,
            "Add a lamp (see core/src/lamp.h for the units): 'point' / 'spot' (position, intensity W/sr, radius, "
            "sphere, spot_frame, spot_cos_half, spot_smooth, spot_cosine), 'sun' (direction towards the sun, "
            "half_angle, irradiance or radiance, tangent_disk), 'area' (position, axis_u, axis_v half extents, "
            "direction of "
            "emission, radiance, ellipse, spread). Returns its index.")
        .def_prop_ro("num_lamps", &Scene::num_lamps)
        .def(
            "set_environment",
            [](Scene& s, nb::handle pixels, bool srgb, std::tuple<float, float, float> strength, nb::handle rotation,
               const std::string& filter) {
                Texture texture = read_texture(pixels, srgb, TextureWrap::Equirect, filter);
                Vec3 rows[3] = {{1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, {0.f, 0.f, 1.f}};
                if (!rotation.is_none()) {
                    const auto m = read_array<float>(rotation, "rotation", {3, 3}, "a float32 array of shape (3, 3)");
                    require_finite(m, 9, "rotation");
                    for (int r = 0; r < 3; ++r) rows[r] = {m[3 * r], m[3 * r + 1], m[3 * r + 2]};
                }
                const Color k = read_color(strength, "strength", false);
                std::shared_ptr<const EnvironmentMap> env;
                {
                    nb::gil_scoped_release release;  // building the sampling distribution reads every texel
                    env = std::make_shared<const EnvironmentMap>(std::move(texture), k, rows);
                }
                s.set_environment(std::move(env));
            },
            nb::arg("pixels"), nb::arg("srgb") = false, nb::arg("strength") = std::make_tuple(1.f, 1.f, 1.f),
            nb::arg("rotation") = nb::none(), nb::arg("filter") = "linear",
            "World radiance from an equirectangular image (rows bottom to top; see environment.h for the mapping) "
            "times strength; rotation (3x3, rows) takes world directions into the map's frame. Replaces the "
            "constant background; set_background() replaces it again.")
        .def(
            "set_background",
            [](Scene& s, std::tuple<float, float, float> rgb) {
                s.set_background(read_color(rgb, "background", false));
            },
            nb::arg("radiance"))
        .def("clear_shading", &Scene::clear_shading,
             "Forget materials, lamps, textures and the world but keep meshes and instances: the next render "
             "reuses the acceleration structure (add the new materials, lamps and world first).")
        .def_prop_ro("geometry_builds", &Scene::geometry_builds,
                     "How many times this scene built its acceleration structure.")
        .def_prop_ro("num_meshes", &Scene::num_meshes)
        .def_prop_ro("num_instances", &Scene::num_instances)
        .def_prop_ro("num_materials", &Scene::num_materials)
        .def(
            "commit",
            [](const Scene& s) {
                std::shared_ptr<const CompiledScene> c;
                {
                    nb::gil_scoped_release release;
                    c = s.compile();
                }
                return counts_dict(c->counts());
            },
            "Validate and build the acceleration structure now (renders do it on demand); returns counts.")
        .def(
            "intersect",
            [](const Scene& s, nb::handle origins, nb::handle directions, float tnear, float tfar, bool packets) {
                const std::vector<Accelerator::Query> q = read_queries(origins, directions, tnear, tfar);
                const size_t n = q.size();
                std::vector<RayHit> hits(n);
                std::unique_ptr<bool[]> found(new bool[n]);
                {
                    nb::gil_scoped_release release;
                    const auto compiled = s.compile();
                    const Accelerator& accel = compiled->accel();
                    in_batches(n, packets, [&](size_t i, int count) {
                        if (packets) return accel.intersect_packet(&q[i], count, &hits[i], &found[i]);
                        found[i] = accel.intersect(q[i].origin, q[i].dir, q[i].tnear, q[i].tfar, hits[i]);
                    });
                }
                std::vector<float> t(n), u(n), v(n);
                std::vector<int64_t> tri(n), inst(n);
                for (size_t i = 0; i < n; ++i) {
                    t[i] = found[i] ? hits[i].t : kInfinity;
                    u[i] = found[i] ? hits[i].u : 0.f;
                    v[i] = found[i] ? hits[i].v : 0.f;
                    tri[i] = found[i] ? int64_t(hits[i].triangle) : -1;
                    inst[i] = found[i] ? int64_t(hits[i].instance) : -1;
                }
                nb::dict r;
                r["t"] = to_numpy(std::move(t), {n});
                r["u"] = to_numpy(std::move(u), {n});
                r["v"] = to_numpy(std::move(v), {n});
                r["triangle"] = to_numpy(std::move(tri), {n});
                r["instance"] = to_numpy(std::move(inst), {n});
                return r;
            },
            nb::arg("origins"), nb::arg("directions"), nb::arg("tnear") = 0.f, nb::arg("tfar") = kInfinity,
            nb::arg("packets") = false,
            "Closest hits of rays (one per row); misses have t = inf and ids -1. packets: traced 8 at a time "
            "(the adapter's packet path), else one by one.")
        .def(
            "occluded",
            [](const Scene& s, nb::handle origins, nb::handle directions, float tnear, float tfar, bool packets) {
                const std::vector<Accelerator::Query> q = read_queries(origins, directions, tnear, tfar);
                const size_t n = q.size();
                std::unique_ptr<bool[]> blocked(new bool[n]);
                {
                    nb::gil_scoped_release release;
                    const auto compiled = s.compile();
                    const Accelerator& accel = compiled->accel();
                    in_batches(n, packets, [&](size_t i, int count) {
                        if (packets) return accel.occluded_packet(&q[i], count, &blocked[i]);
                        blocked[i] = accel.occluded(q[i].origin, q[i].dir, q[i].tnear, q[i].tfar);
                    });
                }
                return to_numpy(std::vector<uint8_t>(blocked.get(), blocked.get() + n), {n});
            },
            nb::arg("origins"), nb::arg("directions"), nb::arg("tnear") = 0.f, nb::arg("tfar") = kInfinity,
            nb::arg("packets") = false,
            "1 where something lies on the ray within (tnear, tfar), one per row; packets as for intersect().");
}

}  // namespace adrrs::python
