#include "scene.h"

#include "normal_map.h"

#include <algorithm>
#include <stdexcept>

namespace adrrs {

uint32_t Scene::add_mesh(Mesh mesh) {
    meshes_.push_back(std::move(mesh));
    compiled_.reset();
    geometry_.reset();
    return uint32_t(meshes_.size() - 1);
}

uint32_t Scene::add_instance(uint32_t mesh, const Transform& to_world, uint8_t flags, ObjectInfo info) {
    if (mesh >= meshes_.size())
        throw std::invalid_argument("add_instance: mesh " + std::to_string(mesh) + " does not exist (the scene has " +
                                    std::to_string(meshes_.size()) + " meshes)");
    const float det = to_world.determinant();
    if (!std::isfinite(det) || std::fabs(det) < 1e-30f)
        throw std::invalid_argument("add_instance: transform is singular (determinant " + std::to_string(det) +
                                    "); a zero scale flattens the object");
    if (flags & ~uint8_t(kInstanceHoldout | kInstanceCameraHidden | kInstanceShadowHidden | kInstanceDiffuseHidden |
                         kInstanceGlossyHidden | kInstanceTransmissionHidden))
        throw std::invalid_argument("add_instance: unknown flags " + std::to_string(flags));
    info.location = to_world.point(Vec3(0.f, 0.f, 0.f));
    instances_.push_back({mesh, to_world, to_world.normal_matrix(), flags, info});
    compiled_.reset();
    geometry_.reset();
    return uint32_t(instances_.size() - 1);
}

uint32_t Scene::add_material(Material material) {
    materials_.push_back(std::move(material));
    compiled_.reset();
    return uint32_t(materials_.size() - 1);
}

uint32_t Scene::add_lamp(Lamp lamp) {
    lamp.validate();
    lamps_.push_back(lamp);
    compiled_.reset();
    return uint32_t(lamps_.size() - 1);
}

uint32_t Scene::add_texture(Texture texture) {
    textures_.push_back(std::move(texture));
    compiled_.reset();
    return uint32_t(textures_.size() - 1);
}

uint32_t Scene::add_graph(std::vector<GraphNode> nodes) {
    graphs_.emplace_back(std::move(nodes), textures_.size());
    compiled_.reset();
    return uint32_t(graphs_.size() - 1);
}

void Scene::set_background(Color radiance) {
    background_ = radiance;
    environment_.reset();
    compiled_.reset();
}

void Scene::set_environment(std::shared_ptr<const EnvironmentMap> environment) {
    environment_ = std::move(environment);
    compiled_.reset();
}

void Scene::clear_shading() {
    materials_.clear();
    lamps_.clear();
    textures_.clear();
    graphs_.clear();
    background_ = Color(0.f);
    environment_.reset();
    compiled_.reset();
}

std::shared_ptr<const CompiledScene> Scene::compile() const {
    if (compiled_) return compiled_;
    if (!geometry_) {
        geometry_ = std::make_shared<const SceneGeometry>(meshes_, instances_);
        ++geometry_builds_;
    }
    for (size_t i = 0; i < meshes_.size(); ++i) {
        const std::vector<uint32_t>& used = geometry_->mesh_materials[i];
        if (used.empty() || used.back() < materials_.size()) continue;
        const Mesh& mesh = meshes_[i];
        for (size_t t = 0; t < mesh.material_ids.size(); ++t)
            if (mesh.material_ids[t] >= materials_.size())
                throw std::invalid_argument("mesh '" + mesh.name + "': triangle " + std::to_string(t) +
                                            " uses material " + std::to_string(mesh.material_ids[t]) +
                                            " but the scene has " + std::to_string(materials_.size()) + " materials");
    }
    for (const Material& m : materials_) {
        for (const auto& [what, texture] : {std::pair{"normal map", m.normal_map.texture},
                                            {"bump", m.bump.texture},
                                            {"alpha", m.alpha_texture},
                                            {"emission", m.emission_texture}})
            if (texture >= int32_t(textures_.size()))
                throw std::invalid_argument("material '" + m.name + "': " + what + " texture " +
                                            std::to_string(texture) + " but the scene has " +
                                            std::to_string(textures_.size()) + " textures");
        for (const auto& [what, graph] : {std::pair{"alpha", m.alpha_graph},
                                          {"emission", m.emission_graph},
                                          {"normal map", m.normal_map.graph},
                                          {"bump", m.bump.graph}})
            if (graph < -1 || graph >= int32_t(graphs_.size()))
                throw std::invalid_argument("material '" + m.name + "': " + what + " graph " + std::to_string(graph) +
                                            " but the scene has " + std::to_string(graphs_.size()) + " graphs");
        for (const ClosureSpec& c : m.closures) {
            try {
                validate_closure(c, textures_.size(), graphs_.size());
            } catch (const std::invalid_argument& e) {
                throw std::invalid_argument("material '" + m.name + "': " + e.what());
            }
        }
        if (m.max_lobes() > size_t(Bsdf::kMaxLobes))
            throw std::invalid_argument("material '" + m.name + "' combines more than " +
                                        std::to_string(Bsdf::kMaxLobes) + " BSDF lobes (a Principled BSDF counts 4)");
    }
    compiled_ =
        std::make_shared<CompiledScene>(geometry_, materials_, lamps_, textures_, graphs_, background_, environment_);
    return compiled_;
}

SceneGeometry::SceneGeometry(std::vector<Mesh> meshes_in, std::vector<Instance> instances_in)
    : meshes(std::move(meshes_in)), instances(std::move(instances_in)) {
    counts.meshes = meshes.size();
    counts.instances = instances.size();
    std::vector<AccelMesh> accel_meshes;
    accel_meshes.reserve(meshes.size());
    for (const Mesh& m : meshes) {
        std::vector<uint32_t> used(m.material_ids);
        std::sort(used.begin(), used.end());
        used.erase(std::unique(used.begin(), used.end()), used.end());
        mesh_materials.push_back(std::move(used));
        accel_meshes.push_back({m.positions.data(), m.positions.size(), m.indices.data(), m.num_triangles()});
        Bounds box;
        for (const Vec3& p : m.positions) box.extend(p);
        Vec3 centre, half(1.f, 1.f, 1.f);  // Blender's texture space of a mesh without vertices
        if (!m.positions.empty()) {
            centre = (box.lo + box.hi) * 0.5f;
            half = (box.hi - box.lo) * 0.5f;
        }
        for (int k = 0; k < 3; ++k) half[k] = half[k] == 0.f ? 1.f : std::max(half[k], 1e-5f);
        texspace_min.push_back(centre - half);
        texspace_extent.push_back(half * 2.f);
        counts.triangles += m.num_triangles();
        for (size_t t = 0; t < m.num_triangles(); ++t) {
            const Vec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                       c = m.positions[m.indices[3 * t + 2]];
            if (!(length(cross(b - a, c - a)) > 0.f)) ++counts.degenerate_triangles;
        }
    }
    std::vector<AccelInstance> accel_instances;
    accel_instances.reserve(instances.size());
    for (const Instance& inst : instances) {
        any_flags |= inst.flags;
        accel_instances.push_back({inst.mesh, inst.to_world});
        for (const Vec3& p : meshes[inst.mesh].positions) bounds.extend(inst.to_world.point(p));
        counts.instanced_triangles += meshes[inst.mesh].num_triangles();
    }
    accel = std::make_unique<Accelerator>(accel_meshes, accel_instances);
    counts.baked_instances = accel->baked_instances();
    counts.shared_meshes = accel->shared_meshes();
}

CompiledScene::CompiledScene(std::shared_ptr<const SceneGeometry> geometry, std::vector<Material> materials,
                             std::vector<Lamp> lamps, std::vector<Texture> textures, std::vector<ShaderGraph> graphs,
                             Color background, std::shared_ptr<const EnvironmentMap> environment)
    : geometry_(std::move(geometry)),
      materials_(std::move(materials)),
      background_(background),
      environment_(std::move(environment)),
      textures_(std::move(textures)),
      graphs_(std::move(graphs)) {
    counts_ = geometry_->counts;
    for (const Material& m : materials_) {
        diffuse_materials_.push_back(m.diffuse_only());
        if (!m.diffuse_only()) diffuse_only_ = false;
        if (m.reflects()) reflective_ = true;
        transparent_materials_.push_back(m.transparent());
        anisotropic_materials_.push_back(m.anisotropic());
        if (m.transparent()) transparent_ = true;
        uint8_t use = 0;
        auto uses = [&](int32_t g) {
            if (g < 0) return;
            const ShaderGraph& graph = graphs_[size_t(g)];
            use = std::max<uint8_t>(use, graph.needs_object_normal() ? 3 : graph.needs_positions() ? 2 : 1);
        };
        for (const ClosureSpec& c : m.closures) {
            uses(c.color_graph);
            uses(c.roughness_graph);
        }
        uses(m.alpha_graph);
        uses(m.emission_graph);
        uses(m.normal_map.graph);
        uses(m.bump.graph);
        graph_use_.push_back(use);
    }
    const std::vector<Mesh>& meshes = geometry_->meshes;
    const std::vector<Instance>& instances = geometry_->instances;
    const Bounds& bounds = geometry_->bounds;

    // Emitters live in world space: an instanced lamp is one emitter per instance.
    std::vector<double> power;
    for (uint32_t i = 0; i < instances.size(); ++i) {
        const Instance& inst = instances[i];
        const Mesh& m = meshes[inst.mesh];
        bool emissive = false;
        for (uint32_t id : geometry_->mesh_materials[inst.mesh]) emissive = emissive || materials_[id].emits();
        if (!emissive) continue;
        for (uint32_t t = 0; t < m.num_triangles(); ++t) {
            const Material& mat = materials_[m.material_ids[t]];
            if (!mat.emits()) continue;
            Emitter e;
            e.instance = i;
            e.triangle = t;
            e.p0 = inst.to_world.point(m.positions[m.indices[3 * t]]);
            e.e1 = inst.to_world.point(m.positions[m.indices[3 * t + 1]]) - e.p0;
            e.e2 = inst.to_world.point(m.positions[m.indices[3 * t + 2]]) - e.p0;
            const Vec3 n = cross(e.e1, e.e2);
            e.area = 0.5f * length(n);
            e.radiance = emitter_radiance(i, t, mat);
            e.textured = mat.emission_varies();
            if (!(e.area > 0.f) || !std::isfinite(e.area)) {
                ++counts_.zero_area_emitters;
                continue;
            }
            e.normal = n / (2.f * e.area);
            e.ray_epsilon = ray_offset_epsilon(e.p0, e.p0 + e.e1, e.p0 + e.e2);
            emitters_.push_back(e);
            power.push_back(double(kPi) * double(e.area) * double(e.radiance.mean()));
        }
    }
    counts_.emitters = emitters_.size();
    // Lamps after the triangles. A sun's power depends on how much of the scene it lights.
    const float scene_radius = bounds.empty() ? 1.f : std::max(1e-6f, 0.5f * length(bounds.hi - bounds.lo));
    for (const Lamp& l : lamps) {
        const float p = l.power(scene_radius);
        if (!(p > 0.f) || !std::isfinite(p)) {
            ++counts_.dark_lamps;
            continue;
        }
        if (lamp_has_area(l)) hittable_lamps_.push_back(uint32_t(lamps_.size()));
        lamps_.push_back(l);
        power.push_back(double(p));
    }
    counts_.lamps = lamps_.size();
    environment_light_ = power.size();
    if (environment_ && !environment_->black()) {
        const double p = environment_->power(scene_radius);
        power.push_back(p > 0.0 && std::isfinite(p) ? p : 1.0);
    }
    light_dist_ = Distribution1D(power);
    if (environment_light_ < light_dist_.size()) environment_pick_ = light_dist_.pmf(environment_light_);
    if (light_dist_.total() > 0.0) inv_total_power_ = float(1.0 / light_dist_.total());
}

SurfaceHit CompiledScene::surface(const RayHit& hit, Vec3 ray_dir) const {
    const Instance& inst = geometry_->instances[hit.instance];
    const Mesh& mesh = geometry_->meshes[inst.mesh];
    const uint32_t t = hit.triangle;
    const Vec3 p0 = inst.to_world.point(mesh.positions[mesh.indices[3 * t]]);
    const Vec3 p1 = inst.to_world.point(mesh.positions[mesh.indices[3 * t + 1]]);
    const Vec3 p2 = inst.to_world.point(mesh.positions[mesh.indices[3 * t + 2]]);
    const float b0 = 1.f - hit.u - hit.v;

    SurfaceHit s;
    // Interpolating the triangle (rather than marching origin + t*dir) keeps the point on the surface
    // to within rounding of the vertex coordinates, which is what ray_offset.h's bound assumes.
    s.p = p0 * b0 + p1 * hit.u + p2 * hit.v;
    const Vec3 n = cross(p1 - p0, p2 - p0);
    const float len = length(n);
    s.area = 0.5f * len;
    s.ray_epsilon = ray_offset_epsilon(p0, p1, p2);
    s.ng = len > 0.f ? n / len : Vec3(0.f, 0.f, 1.f);
    const bool flip = dot(s.ng, ray_dir) > 0.f;
    s.front = !flip;
    if (flip) s.ng = -s.ng;
    s.ns = s.ng;
    if (!mesh.corner_normals.empty()) {
        const Vec3 n0 = mesh.corner_normals[3 * t], n1 = mesh.corner_normals[3 * t + 1],
                   n2 = mesh.corner_normals[3 * t + 2];
        Vec3 ns = inst.normal_to_world.vector(n0 * b0 + n1 * hit.u + n2 * hit.v);
        const float l = length(ns);
        if (l > 0.f && std::isfinite(l)) {
            ns = ns / l;
            if (dot(ns, s.ng) < 0.f) ns = -ns;  // keep shading and geometric normal on one side
            s.ns = ns;
        }
    }
    s.material = &materials_[mesh.material_ids[t]];
    uv_at(mesh, t, hit.u, hit.v, s.u, s.v);
    s.ns_specular = s.ns_smooth = s.ns;
    const Material& m = *s.material;
    if (m.normal_map.graph >= 0 || m.bump.graph >= 0 ||
        (!mesh.corner_uvs.empty() && (m.normal_map.texture >= 0 || m.bump.texture >= 0)))
        perturb_normal(inst, mesh, hit, b0, ray_dir, flip, s);
    if (anisotropic_materials_[material_slot(m)]) s.tangent = surface_tangent(inst, mesh, hit, b0, m, s.ns_smooth);
    return s;
}

Vec3 CompiledScene::generated(uint32_t mesh_index, Vec3 object) const {
    const Vec3 offset = object - geometry_->texspace_min[mesh_index], extent = geometry_->texspace_extent[mesh_index];
    return {offset.x / extent.x, offset.y / extent.y, offset.z / extent.z};
}

Vec3 CompiledScene::surface_tangent(const Instance& inst, const Mesh& mesh, const RayHit& hit, float b0,
                                    const Material& m, Vec3 n) const {
    const uint32_t t = hit.triangle;
    Vec3 tangent;
    if (m.tangent == TangentSource::UVMap) {
        if (mesh.corner_tangents.empty()) return {};
        const float* tc = &mesh.corner_tangents[12 * size_t(t)];
        tangent =
            Vec3(tc[0], tc[1], tc[2]) * b0 + Vec3(tc[4], tc[5], tc[6]) * hit.u + Vec3(tc[8], tc[9], tc[10]) * hit.v;
    } else {
        const uint32_t* index = &mesh.indices[3 * size_t(t)];
        const Vec3 object =
            mesh.positions[index[0]] * b0 + mesh.positions[index[1]] * hit.u + mesh.positions[index[2]] * hit.v;
        const Vec3 g = generated(inst.mesh, object) - Vec3(0.5f, 0.5f, 0.5f);
        tangent = m.tangent == TangentSource::RadialX   ? Vec3(0.f, -g.z, g.y)
                  : m.tangent == TangentSource::RadialY ? Vec3(-g.z, 0.f, g.x)
                                                        : Vec3(-g.y, g.x, 0.f);
    }
    // Transformed as a normal and reduced to its part in the shading plane, as Cycles does.
    const Vec3 across = cross(inst.normal_to_world.vector(tangent), n);
    const float len = length(across);
    if (!(len > 0.f) || !std::isfinite(len)) return {};
    return cross(n, across / len);
}

// Out of line: most hits have no map, and keeping this apart keeps surface()'s registers for them.
[[gnu::noinline]] void CompiledScene::perturb_normal(const Instance& inst, const Mesh& mesh, const RayHit& hit,
                                                     float b0, Vec3 ray_dir, bool flip, SurfaceHit& s) const {
    const Material& m = *s.material;
    const uint32_t t = hit.triangle;
    Vec3 shading = s.ns;
    const bool uvs = !mesh.corner_uvs.empty();
    bool tilted = (m.normal_map.graph >= 0 || (uvs && m.normal_map.texture >= 0)) &&
                  mapped_normal(hit, inst, mesh, b0, flip, s, shading);
    if (tilted && m.bend_every_lobe && m.has_bump())
        shading =
            valid_shading_normal(s.ng, -ray_dir, shading, true);  // Cycles 3.x bends the map's output, then the bump's
    if (m.bump.graph >= 0) tilted |= graph_bump(inst, mesh, hit, m, shading);
    if (uvs && m.bump.texture >= 0) {
        const uint32_t* index = &mesh.indices[3 * t];
        const Vec3 p0 = inst.to_world.point(mesh.positions[index[0]]),
                   p1 = inst.to_world.point(mesh.positions[index[1]]),
                   p2 = inst.to_world.point(mesh.positions[index[2]]);
        Vec3 dpdu, dpdv;
        if (position_derivatives(p0, p1, p2, &mesh.corner_uvs[6 * size_t(t)], dpdu, dpdv)) {
            Color d_du, d_dv;
            textures_[size_t(m.bump.texture)].lookup_gradient(s.u, s.v, d_du, d_dv);
            tilted |= bumped_normal(shading, dpdu, dpdv, luminance(d_du), luminance(d_dv), m.bump.distance,
                                    m.bump.strength, shading);
        }
    }
    if (!tilted) return;
    s.legacy_bump = m.bend_every_lobe;
    s.ns_specular = valid_shading_normal(s.ng, -ray_dir, shading, m.bend_every_lobe);
    s.ns = m.bend_every_lobe ? s.ns_specular : shading;
}

// Blender's Bump node fed by nodes: its height differenced, as Cycles does, but over a step far below any
// pixel's footprint (the exact gradient, as for image heights; Cycles 4+ steps a tenth of a pixel): one
// ten-thousandth of the mesh's size in object space, at least that of the point's distance from the
// object's origin (float32 keeps the difference of two nearby coordinates to ~1e-3 of that step). The
// steps run along the triangle's edges in its barycentric coordinates, where the object point, UVs and
// Generated coordinates all move linearly, so the world tangents are the edges themselves.
bool CompiledScene::graph_bump(const Instance& inst, const Mesh& mesh, const RayHit& hit, const Material& m,
                               Vec3& n) const {
    const ShaderGraph& graph = graphs_[size_t(m.bump.graph)];
    const uint32_t* index = &mesh.indices[3 * size_t(hit.triangle)];
    const Vec3 o0 = mesh.positions[index[0]], o1 = mesh.positions[index[1]], o2 = mesh.positions[index[2]];
    const float b1 = hit.u, b2 = hit.v;
    const Vec3 at = o0 * (1.f - b1 - b2) + o1 * b1 + o2 * b2;
    const Vec3 extent = geometry_->texspace_extent[inst.mesh];
    const float size = std::max({extent.x, extent.y, extent.z, std::fabs(at.x), std::fabs(at.y), std::fabs(at.z)});
    const float step = 1e-4f * size;
    const float len1 = length(o1 - o0), len2 = length(o2 - o0);
    if (!(len1 > 0.f && len2 > 0.f && step > 0.f) || !std::isfinite(step)) return false;
    const float e1 = step / len1, e2 = step / len2;  // barycentric steps along the two edges
    auto height = [&](float c1, float c2) {
        return graph.eval(point_at(hit.instance, hit.triangle, c1, c2, m), textures_).r;
    };
    const float h = height(b1, b2);
    const float h1 = (height(b1 + e1, b2) - h) / e1, h2 = (height(b1, b2 + e2) - h) / e2;
    if (!std::isfinite(h1) || !std::isfinite(h2)) return false;
    const Vec3 w0 = inst.to_world.point(o0);
    return bumped_normal(n, inst.to_world.point(o1) - w0, inst.to_world.point(o2) - w0, h1, h2, m.bump.distance,
                         m.bump.strength, n);
}

ShadingPoint CompiledScene::point_at(uint32_t instance, uint32_t t, float b1, float b2, const Material& m,
                                     Vec3 facing) const {
    const uint32_t mesh_index = geometry_->instances[instance].mesh;
    const Mesh& mesh = geometry_->meshes[mesh_index];
    ShadingPoint p;
    uv_at(mesh, t, b1, b2, p.u, p.v);
    if (graph_use_[material_slot(m)] < 2) return p;
    // The object-space point from the mesh's own vertices (exact on the surface, no inverse transform).
    const uint32_t* index = &mesh.indices[3 * size_t(t)];
    p.object =
        mesh.positions[index[0]] * (1.f - b1 - b2) + mesh.positions[index[1]] * b1 + mesh.positions[index[2]] * b2;
    p.object_info = &geometry_->instances[instance].info;
    p.attributes = {&mesh.attributes, t, b1, b2};
    p.generated = generated(mesh_index, p.object);
    if (graph_use_[material_slot(m)] < 3) return p;
    // The smooth normal where the mesh has one, else the winding normal, in object space.
    const Vec3 normal = mesh.corner_normals.empty() ? cross(mesh.positions[index[1]] - mesh.positions[index[0]],
                                                            mesh.positions[index[2]] - mesh.positions[index[0]])
                                                    : mesh.corner_normals[3 * size_t(t)] * (1.f - b1 - b2) +
                                                          mesh.corner_normals[3 * size_t(t) + 1] * b1 +
                                                          mesh.corner_normals[3 * size_t(t) + 2] * b2;
    const float len = length(normal);
    if (len > 0.f && std::isfinite(len)) {
        p.object_normal = normal / len;
        if (dot(geometry_->instances[instance].normal_to_world.vector(p.object_normal), facing) < 0.f)
            p.object_normal = -p.object_normal;
    }
    return p;
}

float CompiledScene::varying_alpha(const Material& m, const ShadingPoint& p) const {
    const float a = m.alpha_graph >= 0 ? graphs_[size_t(m.alpha_graph)].eval(p, textures_).r
                                       : luminance(textures_[size_t(m.alpha_texture)].lookup(p.u, p.v));
    return std::isfinite(a) ? std::clamp(a, 0.f, 1.f) : 1.f;
}

Color CompiledScene::emission_factor(const Material& m, const ShadingPoint& p) const {
    const Color c = m.emission_graph >= 0 ? graphs_[size_t(m.emission_graph)].eval(p, textures_)
                                          : textures_[size_t(m.emission_texture)].lookup(p.u, p.v);
    Color out;
    for (int k = 0; k < 3; ++k) out[k] = std::isfinite(c[k]) ? std::max(c[k], 0.f) : 0.f;  // light is never negative
    return out;
}

Color CompiledScene::emitter_radiance(uint32_t instance, uint32_t t, const Material& m) const {
    if (!m.emission_varies()) return m.emission;
    // The centroid and six points around it, halfway to the corners and to the edges' midpoints.
    static constexpr float kPoints[7][2] = {{1.f / 3, 1.f / 3}, {1.f / 6, 1.f / 6},  {2.f / 3, 1.f / 6},
                                            {1.f / 6, 2.f / 3}, {5.f / 12, 1.f / 6}, {5.f / 12, 5.f / 12},
                                            {1.f / 6, 5.f / 12}};
    Color sum(0.f);
    for (const auto& p : kPoints) sum += emission_factor(m, point_at(instance, t, p[0], p[1], m));
    const Color mean = sum * (1.f / 7.f);
    return m.emission * Color(std::max(mean.r, 1e-3f), std::max(mean.g, 1e-3f), std::max(mean.b, 1e-3f));
}

Color CompiledScene::transparency(const RayHit& hit) const {
    const Mesh& mesh = geometry_->meshes[geometry_->instances[hit.instance].mesh];
    const Material& m = materials_[mesh.material_ids[hit.triangle]];
    if (!is_transparent(m)) return Color(0.f);
    if (!m.alpha_varies()) return m.transparency(1.f);
    return m.transparency(alpha(m, point_at(hit.instance, hit.triangle, hit.u, hit.v, m)));
}

bool CompiledScene::mapped_normal(const RayHit& hit, const Instance& inst, const Mesh& mesh, float b0, bool flip,
                                  const SurfaceHit& s, Vec3& out) const {
    const NormalMap& map = s.material->normal_map;
    const bool tangent_space = map.space == NormalMapSpace::Tangent;
    if (tangent_space && mesh.corner_tangents.empty()) return false;
    const uint32_t t = hit.triangle;
    const float b1 = hit.u, b2 = hit.v;
    const Color texel = map.graph >= 0
                            ? graphs_[size_t(map.graph)].eval(point_at(hit.instance, t, b1, b2, *s.material), textures_)
                            : textures_[size_t(map.texture)].lookup(s.u, s.v);
    Vec3 n;
    if (tangent_space) {
        // As Blender's node: in object space, from the unnormalised interpolated normal and tangent.
        const float* tc = &mesh.corner_tangents[12 * size_t(t)];
        const Vec3 tangent =
            Vec3(tc[0], tc[1], tc[2]) * b0 + Vec3(tc[4], tc[5], tc[6]) * b1 + Vec3(tc[8], tc[9], tc[10]) * b2;
        const Vec3* corner = &mesh.positions[0];
        const uint32_t* index = &mesh.indices[3 * t];
        const Vec3 normal =
            mesh.corner_normals.empty()
                ? normalize(cross(corner[index[1]] - corner[index[0]], corner[index[2]] - corner[index[0]]))
                : mesh.corner_normals[3 * t] * b0 + mesh.corner_normals[3 * t + 1] * b1 +
                      mesh.corner_normals[3 * t + 2] * b2;
        n = inst.normal_to_world.vector(tangent_space_normal(normal, tangent, tc[3], texel));
    } else {
        n = Vec3(2.f * texel.r - 1.f, 2.f * texel.g - 1.f, 2.f * texel.b - 1.f);
        if (map.space == NormalMapSpace::BlenderObject || map.space == NormalMapSpace::BlenderWorld)
            n = Vec3(n.x, -n.y, -n.z);
        if (map.space == NormalMapSpace::Object || map.space == NormalMapSpace::BlenderObject)
            n = inst.normal_to_world.vector(n);
    }
    const float len = length(n);
    if (!(len > 0.f) || !std::isfinite(len)) return false;
    n = n / len;
    if (flip) n = -n;  // drawn on the front: seen from behind, the map's normal turns with the surface
    if (map.strength != 1.f) {
        const Vec3 blended = s.ns + (n - s.ns) * std::max(map.strength, 0.f);
        const float l = length(blended);
        n = l > 0.f && std::isfinite(l) ? blended / l : s.ns;
    }
    out = n;
    return true;
}

}  // namespace adrrs
