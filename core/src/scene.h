// Scene data as the core sees it: meshes (object space), instances (mesh + transform + visibility flags),
// a material table, textures, lamps (lamp.h), the world (a constant or an environment map), and, after
// compile(), the acceleration structure and the light list (emissive triangles, lamps and the
// environment, chosen by power for next-event estimation).
//
// Materials are a table indexed per triangle: a kind (surface or pure emitter), a weighted list of
// closures (bsdf.h) and an emitted radiance. Geometry (meshes, instances, BVH) is compiled separately from
// shading and shared between compiled scenes, so a material or lamp edit keeps the BVH.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "embree_adapter.h"
#include "bsdf.h"
#include "environment.h"
#include "lamp.h"
#include "math.h"
#include "radiance_cache.h"
#include "ray_offset.h"
#include "sampling.h"
#include "texture.h"

namespace adrrs {

enum class MaterialKind : uint8_t {
    Surface,  // closures (bsdf.h) plus optional `emission`
    Emission,  // pure emitter: radiance `emission`, reflects nothing
};

// Blender's Normal Map node's spaces: the texel's 2t - 1 read in the UV tangent frame, in object space or
// in world space; the Blender variants flip its y and z first (the convention of Blender's own bakes).
enum class NormalMapSpace : uint8_t { Tangent, Object, World, BlenderObject, BlenderWorld };

// Where a material's anisotropic closures take their tangent, as Blender's Tangent node (unconnected
// Tangent inputs read Radial Z): around an axis through the Generated coordinates' centre (0.5, 0.5, 0.5),
// or the UV map's tangent (the mesh's corner tangents; without them the closures render isotropic).
enum class TangentSource : uint8_t { RadialX, RadialY, RadialZ, UVMap };

// Blender's Normal Map node on a material's Normal inputs: in tangent space the texel t gives the shading
// normal normalize((2t - 1) . (T, B, N)) in the mesh's UV tangent frame (B = sign N x T), in the other
// spaces 2t - 1 is the normal itself; blended with the surface normal by `strength` (0: none, 1: the
// map's; above 1 exaggerated).
struct NormalMap {
    int32_t texture = -1;  // index into the scene's textures; -1: no normal map
    int32_t graph = -1;  // instead: a shader graph's colour is the texel (any coordinates, no UVs needed)
    NormalMapSpace space = NormalMapSpace::Tangent;
    float strength = 1.f;
};

// Blender's Bump node on a material's Normal inputs (after its Normal Map, when the map feeds the
// Bump's Normal): the texture's luminance is a height field h over the surface and the normal N becomes
// normalize(N - distance grad h), grad h the surface gradient of h (through the triangle's UV
// parametrisation), blended with N by `strength` in [0, 1]. Cycles takes finite differences of h over the
// pixel's footprint instead, which for a height field smooth at that scale is the same gradient. A shader
// graph's height (procedural, or an image at other coordinates) is differenced over a step far below a
// pixel (CompiledScene::graph_bump).
struct BumpMap {
    int32_t texture = -1;  // index into the scene's textures; -1: no bump
    int32_t graph = -1;  // instead: a shader graph's first channel is the height (no UVs needed)
    float strength = 1.f;
    float distance = 1.f;  // negative: Blender's Invert
};

struct Material {
    std::string name;
    MaterialKind kind = MaterialKind::Surface;
    std::vector<ClosureSpec> closures;  // what it reflects and transmits; empty: black
    // A texture needs the mesh's UVs, tangent space its tangents (else the surface normal is used).
    NormalMap normal_map;
    BumpMap bump;  // a texture needs the mesh's UVs (else no bump)
    // Coverage::Alpha closures' a(u, v): this texture's luminance (the add-on gives an image's alpha); -1: 1.
    int32_t alpha_texture = -1;
    int32_t alpha_graph = -1;  // instead: a shader graph's first channel (the add-on converts to a float)
    // Where a map or bump tilts the normal, Cycles 3.x bends it for every closure (choosing its bend as 3.x
    // did, normal_map.h), 4+ for glossy and glass ones alone (the add-on sets this for a 3.x Blender).
    bool bend_every_lobe = false;
    TangentSource tangent = TangentSource::RadialZ;  // for closures with an anisotropy_ratio other than 1
    Color emission{0.f};  // emitted radiance (W sr^-1 m^-2 in scene units), both sides of the surface
    int32_t emission_texture = -1;  // multiplies `emission` by its colour at the hit (needs UVs; -1: none)
    int32_t emission_graph = -1;  // instead: a shader graph's colour multiplies it (-1: none)
    bool emits() const { return !emission.is_black(); }
    bool emission_varies() const { return emission_texture >= 0 || emission_graph >= 0; }
    bool alpha_varies() const { return alpha_texture >= 0 || alpha_graph >= 0; }
    bool has_normal_map() const { return normal_map.texture >= 0 || normal_map.graph >= 0; }
    bool has_bump() const { return bump.texture >= 0 || bump.graph >= 0; }
    bool reflects() const {
        for (const ClosureSpec& c : closures)
            if (!c.weight.is_black() && c.type != ClosureType::Transparent &&
                (c.type != ClosureType::Diffuse || !c.color.is_black()))
                return true;
        return false;
    }
    bool diffuse_only() const {
        for (const ClosureSpec& c : closures)
            if (c.type != ClosureType::Diffuse && c.type != ClosureType::Transparent) return false;
        return true;
    }
    bool transparent() const {
        for (const ClosureSpec& c : closures)
            if (c.type == ClosureType::Transparent && !c.weight.is_black() && !c.color.is_black()) return true;
        return false;
    }
    // What goes straight through where the alpha is `alpha`: the Transparent closures' weight x colour.
    Color transparency(float alpha) const {
        Color t(0.f);
        for (const ClosureSpec& c : closures)
            if (c.type == ClosureType::Transparent) t += c.weight_at(alpha) * c.color;
        return t;
    }
    bool anisotropic() const {
        for (const ClosureSpec& c : closures)
            if (c.anisotropy_ratio != 1.f) return true;
        return false;
    }
    size_t max_lobes() const {
        size_t n = 0;
        for (const ClosureSpec& c : closures) n += size_t(c.max_lobes());
        return n;
    }
};

struct Mesh {
    std::string name;
    std::vector<Vec3> positions;
    std::vector<uint32_t> indices;  // 3 per triangle
    std::vector<uint32_t> material_ids;  // 1 per triangle
    std::vector<Vec3> corner_normals;  // 3 per triangle, or empty (flat shading)
    std::vector<float> corner_uvs;  // 6 per triangle, or empty (kept for textures)
    // Per corner the UV map's tangent (object space) and the bitangent's sign, 12 per triangle, or empty
    // (kept for normal maps).
    std::vector<float> corner_tangents;
    std::vector<MeshAttribute> attributes;  // what shader graphs' Attribute nodes read, by name
    size_t num_triangles() const { return material_ids.size(); }
};

// How an instance shows to the rays that meet it (Blender's Object > Visibility, as Cycles reads it).
enum InstanceFlags : uint8_t {
    kInstanceHoldout = 1,  // camera rays that hit it leave the pixel black and transparent (alpha 0)
    kInstanceCameraHidden = 2,  // camera rays pass through it
    kInstanceShadowHidden = 4,  // shadow rays pass through it (it casts no shadow)
    // Rays scattered by a diffuse lobe, by a glossy lobe (reflection), or through the surface (refraction)
    // pass through it. Only for instances that emit nothing: light sampling cannot leave such a light out
    // for one kind of lobe, so the add-on keeps emitters visible (and warns).
    kInstanceDiffuseHidden = 8,
    kInstanceGlossyHidden = 16,
    kInstanceTransmissionHidden = 32,
};

struct Instance {
    uint32_t mesh = 0;
    Transform to_world;
    Transform normal_to_world;
    uint8_t flags = 0;  // InstanceFlags
    ObjectInfo info;  // what its materials' Object Info nodes read
};

// An emissive triangle in world space, sampled for next-event estimation.
struct Emitter {
    uint32_t instance = 0, triangle = 0;
    Vec3 p0, e1, e2;  // p0 and edges to p1, p2
    Vec3 normal;  // unit; emission is two-sided, so its sign does not matter
    float area = 0.f;
    float ray_epsilon = 0.f;  // see ray_offset.h
    Color radiance;  // its emission; textured: what light sampling picks it by (emitter_radiance)
    bool textured = false;  // the material has an emission texture or graph: the radiance varies over it
};

// Everything the integrator needs to know about a ray's hit point.
struct SurfaceHit {
    Vec3 p;  // world position
    Vec3 ng;  // unit geometric normal, flipped to the side the ray came from
    Vec3 ns;  // unit shading normal, on the same side as ng
    // The glossy and glass lobes' normal: ns, or with a normal map ns bent until the view's mirror
    // direction leaves the surface (normal_map.h; Cycles 4+ bends it for those lobes alone).
    Vec3 ns_specular;
    Vec3 ns_smooth;  // the interpolated surface normal a normal map tilted (ns without a map)
    Vec3 tangent;  // for anisotropic materials: Material::tangent in ns_smooth's plane (unit, or zero)
    bool legacy_bump = false;  // Blender 3.x's normal-map conventions (Material::bend_every_lobe)
    float area = 0.f;
    float ray_epsilon = 0.f;  // origin offset for rays leaving this point (ray_offset.h)
    float u = 0.f, v = 0.f;  // texture coordinates (0 without a UV map)
    bool front = true;  // the ray hit the side the triangle's winding normal faces
    const Material* material = nullptr;
};

struct SceneCounts {
    size_t meshes = 0, instances = 0, triangles = 0, instanced_triangles = 0;
    size_t degenerate_triangles = 0;  // zero-area triangles (never hit; excluded from light sampling)
    size_t emitters = 0;  // emissive triangles used for light sampling
    size_t zero_area_emitters = 0;  // emissive triangles dropped from light sampling (no area)
    size_t lamps = 0;  // lamps used for light sampling
    size_t dark_lamps = 0;  // lamps left out: they emit nothing
    size_t baked_instances = 0, shared_meshes = 0;
};

class CompiledScene;

// Meshes, their placements and the acceleration structure over them: the part of a compiled scene that
// costs time to build. Shared by every CompiledScene compiled from the same geometry, so an edit of
// materials, lamps or the world (Scene::clear_shading) compiles without rebuilding the BVH.
struct SceneGeometry {
    SceneGeometry(std::vector<Mesh> meshes, std::vector<Instance> instances);
    std::vector<Mesh> meshes;
    std::vector<Instance> instances;
    std::unique_ptr<Accelerator> accel;
    Bounds bounds;  // world bounds of all instanced geometry
    SceneCounts counts;  // the geometric counts (meshes, instances, triangles, degenerate, baked, shared)
    // Per mesh, the material ids its triangles use (sorted, unique): a shading-only compile checks and
    // finds emitters per mesh instead of per triangle.
    std::vector<std::vector<uint32_t>> mesh_materials;
    // Per mesh, Blender's automatic texture space (its bounding box, each half-extent at least 1e-5 and 1
    // where it is zero): Generated coordinates are (p - texspace_min) / texspace_extent.
    std::vector<Vec3> texspace_min, texspace_extent;
    uint8_t any_flags = 0;  // the union of the instances' InstanceFlags (tracers skip the checks without them)
};

// The builder Python fills. Arrays are validated on the way in (bindings.cpp); cross references
// (material ids, mesh ids) are validated by compile().
class Scene {
public:
    uint32_t add_mesh(Mesh mesh);
    uint32_t add_instance(uint32_t mesh, const Transform& to_world, uint8_t flags = 0, ObjectInfo info = {});
    uint32_t add_material(Material material);
    uint32_t add_lamp(Lamp lamp);  // validates it (std::invalid_argument)
    uint32_t add_texture(Texture texture);
    // A shader graph over the textures added so far (its texture ids are checked against them).
    uint32_t add_graph(std::vector<GraphNode> nodes);
    void set_background(Color radiance);
    void set_environment(std::shared_ptr<const EnvironmentMap> environment);  // replaces the constant
    // Forgets materials, lamps, textures, graphs and the world, keeping meshes and instances: the next compile()
    // reuses the last one's geometry and BVH (mesh material ids must then fit the new material table).
    void clear_shading();

    size_t num_meshes() const { return meshes_.size(); }
    size_t num_instances() const { return instances_.size(); }
    size_t num_materials() const { return materials_.size(); }
    size_t num_lamps() const { return lamps_.size(); }
    const Lamp& lamp(size_t i) const { return lamps_.at(i); }
    // How many times compile() built the acceleration structure (the rest reused it).
    size_t geometry_builds() const { return geometry_builds_; }

    // Builds (or returns the cached) immutable render-ready scene. Throws std::invalid_argument naming the
    // bad reference. Renders keep their CompiledScene alive, so editing the builder mid-render is safe.
    std::shared_ptr<const CompiledScene> compile() const;

private:
    std::vector<Mesh> meshes_;
    std::vector<Instance> instances_;
    std::vector<Material> materials_;
    std::vector<Lamp> lamps_;
    std::vector<Texture> textures_;
    std::vector<ShaderGraph> graphs_;
    Color background_{0.f};
    std::shared_ptr<const EnvironmentMap> environment_;
    mutable std::shared_ptr<const CompiledScene> compiled_;
    mutable std::shared_ptr<const SceneGeometry> geometry_;  // of the last compile; reset by geometry edits
    mutable size_t geometry_builds_ = 0;
};

class CompiledScene {
public:
    CompiledScene(std::shared_ptr<const SceneGeometry> geometry, std::vector<Material> materials,
                  std::vector<Lamp> lamps, std::vector<Texture> textures, std::vector<ShaderGraph> graphs,
                  Color background, std::shared_ptr<const EnvironmentMap> environment);

    const Accelerator& accel() const { return *geometry_->accel; }
    const SceneGeometry& geometry() const { return *geometry_; }
    const SceneCounts& counts() const { return counts_; }
    Color background() const { return background_; }
    const EnvironmentMap* environment() const { return environment_.get(); }
    // Radiance from the world in direction dir: the environment map, or the constant background.
    Color world(Vec3 dir) const { return environment_ ? environment_->eval(dir) : background_; }
    // Index of the environment map in light_distribution() (== its size when there is none) and the
    // probability next-event estimation picks it.
    size_t environment_light() const { return environment_light_; }
    float environment_pick() const { return environment_pick_; }
    const std::vector<Emitter>& emitters() const { return emitters_; }
    const std::vector<Lamp>& lamps() const { return lamps_; }  // the ones that emit
    // Indices into lamps() of the lamps BSDF rays can hit (they have a size; lamp.h).
    const std::vector<uint32_t>& hittable_lamps() const { return hittable_lamps_; }
    // Probability next-event estimation picks lamps()[i].
    float lamp_pick(size_t i) const { return light_dist_.pmf(emitters_.size() + i); }
    const std::vector<Texture>& textures() const { return textures_; }
    const std::vector<ShaderGraph>& graphs() const { return graphs_; }
    // Whether material m reads shader graphs (in its closures, alpha or emission).
    bool uses_graphs(const Material& m) const { return graph_use_[material_slot(m)] != 0; }
    // Where hit's textures and graphs are read: s's UVs, and for graphs that ask, the object-space point
    // and Generated.
    ShadingPoint shading_point(const RayHit& hit, const SurfaceHit& s) const {
        if (graph_use_[material_slot(*s.material)] < 2) return ShadingPoint{s.u, s.v, {}, {}};
        return point_at(hit.instance, hit.triangle, hit.u, hit.v, *s.material, s.ng);
    }
    // The same at barycentrics (b1, b2) of triangle t of an instance, for its material m; the object-space
    // normal is turned to the side of the world direction `facing` (the hit's geometric normal, which
    // faces the ray).
    ShadingPoint point_at(uint32_t instance, uint32_t t, float b1, float b2, const Material& m,
                          Vec3 facing = Vec3(0.f, 0.f, 0.f)) const;
    // Over all lights: emissive triangles first (indices into emitters()), then lamps (index - emitters),
    // then the environment map.
    const Distribution1D& light_distribution() const { return light_dist_; }
    bool has_lights() const { return light_dist_.total() > 0.0; }
    const Bounds& bounds() const { return geometry_->bounds; }  // world bounds of all instanced geometry
    // No glossy or specular material: the radiance cache then needs no directional bins.
    bool diffuse_only() const { return diffuse_only_; }
    // Some material reflects light (else no path ever continues past its first surface).
    bool reflective() const { return reflective_; }
    // Some material lets light straight through (a Transparent closure): shadow rays must look at what they hit.
    bool transparent() const { return transparent_; }
    // Whether material m (one of this scene's) has Transparent closures: Material::transparent(), looked up.
    bool is_transparent(const Material& m) const { return transparent_ && transparent_materials_[material_slot(m)]; }
    // Whether material m reflects the same whichever way it is seen from: Material::diffuse_only(), looked
    // up (the radiance cache asks at every vertex).
    bool is_diffuse(const Material& m) const { return diffuse_only_ || diffuse_materials_[material_slot(m)]; }
    // Material m's alpha at p (Coverage; 1 without an alpha texture or graph).
    float alpha(const Material& m, const ShadingPoint& p) const { return m.alpha_varies() ? varying_alpha(m, p) : 1.f; }
    // What of the light along a ray gets through the surface it hit (0: opaque), as a shadow ray sees it.
    Color transparency(const RayHit& hit) const;
    // The radiance a surface point emits: its material's emission, times its emission texture or graph there.
    Color emitted(const Material& m, const ShadingPoint& p) const {
        return m.emission_varies() ? m.emission * emission_factor(m, p) : m.emission;
    }
    // What light sampling picks triangle t of an instance of `mesh` by (its power over pi and area), and
    // what it weighs BSDF rays that hit it with: the emission, for a textured one times the texture's mean
    // at fixed points of the triangle, at least 1e-3 of it so that no triangle that may emit is never picked.
    Color emitter_radiance(uint32_t instance, uint32_t t, const Material& m) const;
    Color emitter_radiance(const RayHit& hit) const {
        const Mesh& mesh = mesh_of(hit.instance);
        return emitter_radiance(hit.instance, hit.triangle, materials_[mesh.material_ids[hit.triangle]]);
    }
    const Mesh& mesh_of(uint32_t instance) const { return geometry_->meshes[geometry_->instances[instance].mesh]; }
    const Material& material(uint32_t id) const { return materials_[id]; }
    // The texture coordinates of barycentrics (b1, b2) of triangle t (0 without a UV map).
    static void uv_at(const Mesh& mesh, uint32_t t, float b1, float b2, float& u, float& v) {
        u = v = 0.f;
        if (mesh.corner_uvs.empty()) return;
        const float* uv = &mesh.corner_uvs[6 * size_t(t)];
        const float b0 = 1.f - b1 - b2;
        u = uv[0] * b0 + uv[2] * b1 + uv[4] * b2;
        v = uv[1] * b0 + uv[3] * b1 + uv[5] * b2;
    }

    uint8_t instance_flags(uint32_t instance) const { return geometry_->instances[instance].flags; }
    // The index (add_material's) of the material of the triangle a ray hit.
    uint32_t material_index(const RayHit& hit) const {
        return geometry_->meshes[geometry_->instances[hit.instance].mesh].material_ids[hit.triangle];
    }
    // Whether the triangle a ray hit has an emitting material.
    bool hit_emits(const RayHit& hit) const {
        const Mesh& mesh = geometry_->meshes[geometry_->instances[hit.instance].mesh];
        return materials_[mesh.material_ids[hit.triangle]].emits();
    }
    uint8_t any_instance_flags() const { return geometry_->any_flags; }

    // World-space hit record for `hit`; `ray_dir` orients the normals towards the ray's origin.
    SurfaceHit surface(const RayHit& hit, Vec3 ray_dir) const;

    // Solid-angle density with which next-event estimation picks a point of an emissive triangle of
    // radiance `le` seen at distance^2 `dist2` under |cos| `cos_light`. Lights are chosen with
    // probability proportional to their power (a triangle's: pi * area * mean(radiance)) and then a
    // triangle's point uniformly by area, so the area cancels.
    float light_pdf(Color le, float dist2, float cos_light) const {
        if (!(inv_total_power_ > 0.f) || !(cos_light > 0.f)) return 0.f;
        return kPi * le.mean() * inv_total_power_ * dist2 / cos_light;
    }

private:
    // The normal s.material's normal map gives at barycentrics (b0, b1, b2) of triangle t, flipped with the
    // surface; false where the mesh lacks the tangents it needs or the texel is no direction.
    bool mapped_normal(const RayHit& hit, const Instance& inst, const Mesh& mesh, float b0, bool flip,
                       const SurfaceHit& s, Vec3& out) const;
    // s's shading normals through its material's normal map and bump (surface() for mapped materials).
    // Material m's tangent at the hit, as Cycles' Tangent node: its part in the plane of n, normalised (zero
    // where it has none).
    Vec3 surface_tangent(const Instance& inst, const Mesh& mesh, const RayHit& hit, float b0, const Material& m,
                         Vec3 n) const;
    // Generated coordinates of an object-space point of mesh `mesh_index` (its texture space maps to [0, 1]^3).
    Vec3 generated(uint32_t mesh_index, Vec3 object) const;
    void perturb_normal(const Instance& inst, const Mesh& mesh, const RayHit& hit, float b0, Vec3 ray_dir, bool flip,
                        SurfaceHit& s) const;
    // The normal n bumped by the material's height graph at the hit (false: no gradient there).
    bool graph_bump(const Instance& inst, const Mesh& mesh, const RayHit& hit, const Material& m, Vec3& n) const;
    float varying_alpha(const Material& m, const ShadingPoint& p) const;
    Color emission_factor(const Material& m, const ShadingPoint& p) const;  // the texture's or graph's colour
    size_t material_slot(const Material& m) const { return size_t(&m - materials_.data()); }

    std::shared_ptr<const SceneGeometry> geometry_;
    std::vector<Material> materials_;
    Color background_;
    std::shared_ptr<const EnvironmentMap> environment_;
    size_t environment_light_ = 0;
    float environment_pick_ = 0.f;
    std::vector<Emitter> emitters_;
    std::vector<Lamp> lamps_;
    std::vector<uint32_t> hittable_lamps_;
    std::vector<Texture> textures_;
    Distribution1D light_dist_;
    float inv_total_power_ = 0.f;
    SceneCounts counts_;
    bool diffuse_only_ = true;
    bool reflective_ = false;
    bool transparent_ = false;
    std::vector<uint8_t> transparent_materials_;  // per material: Material::transparent()
    std::vector<uint8_t> diffuse_materials_;  // per material: Material::diffuse_only()
    std::vector<uint8_t> anisotropic_materials_;  // per material: Material::anisotropic()
    std::vector<ShaderGraph> graphs_;
    // Per material: 0 no graph, 1 graphs of UVs only, 2 graphs of positions, 3 also of the object-space
    // normal (Box projection).
    std::vector<uint8_t> graph_use_;
};

}  // namespace adrrs
