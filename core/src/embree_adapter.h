// The one place that knows Embree. Everything else sees geometry as plain arrays and hits as
// (instance, triangle, barycentrics, distance).
//
// Embree 4 is loaded at run time with dlopen(RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND) from the library
// bundled in the embreex wheel. Blender processes already hold an Embree with the same symbol names
// (bpy 5.0 ships libembree4, Blender 3.4 links libembree3); linking ours normally would bind our calls to
// theirs. Local + deep binding keeps both apart.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "math.h"

namespace adrrs {

struct EmbreeApi;  // function table, defined in embree_adapter.cpp

// Loads the library once per process (later calls with any path return the already loaded one) and
// checks its version. Throws std::runtime_error with a message naming the path and the problem.
// Returns a description such as "Embree 4.4.0 (/path/libembree4.so.4)".
std::string load_embree(const std::string& library_path);

struct AccelMesh {
    const Vec3* positions = nullptr;
    size_t num_vertices = 0;
    const uint32_t* indices = nullptr;  // 3 per triangle
    size_t num_triangles = 0;
};

struct AccelInstance {
    uint32_t mesh = 0;
    Transform object_to_world;
};

struct RayHit {
    float t = kInfinity;
    float u = 0.f, v = 0.f;  // barycentrics of vertices 1 and 2
    uint32_t instance = ~0u;
    uint32_t triangle = ~0u;
};

// A two-level acceleration structure over instanced meshes. A mesh used by exactly one instance is
// baked into world space in the top level (one BVH traversal instead of two); a mesh used by several
// instances is built once and referenced through Embree instances, so instanced geometry is never
// duplicated. Safe to query from many threads at once.
class Accelerator {
public:
    Accelerator(const std::vector<AccelMesh>& meshes, const std::vector<AccelInstance>& instances);
    ~Accelerator();
    Accelerator(const Accelerator&) = delete;
    Accelerator& operator=(const Accelerator&) = delete;

    // Closest hit along origin + t * dir for t in (tnear, tfar). dir need not be normalised; t is in its units.
    bool intersect(Vec3 origin, Vec3 dir, float tnear, float tfar, RayHit& hit) const;
    // Any hit in (tnear, tfar).
    bool occluded(Vec3 origin, Vec3 dir, float tnear, float tfar) const;

    // Packets: up to kPacketWidth rays traced together (Embree's rtcIntersect8 / rtcOccluded8), with
    // the same answers as the single-ray calls; `count` rays from queries[0].
    static constexpr int kPacketWidth = 8;
    struct Query {
        Vec3 origin, dir;
        float tnear, tfar;
    };
    // hits[i] for queries[i]; false in found[i] for a miss.
    void intersect_packet(const Query* queries, int count, RayHit* hits, bool* found) const;
    void occluded_packet(const Query* queries, int count, bool* blocked) const;

    size_t baked_instances() const { return baked_; }
    size_t shared_meshes() const { return shared_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    size_t baked_ = 0, shared_ = 0;
};

}  // namespace adrrs
