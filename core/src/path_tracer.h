// Unidirectional path tracer: next-event estimation and cosine-weighted BSDF sampling combined by
// multiple importance sampling (power heuristic), with the roulette policy chosen in RenderSettings:
// none, classic (throughput-based), or ADRRS (weight window on the cached adjoint, with splitting).
//
// The tracer is recursive so that splitting is natural (each copy recurses on its own) and so that each
// vertex knows, on the way back, what its continuation brought back: the training passes record exactly
// that value in the radiance cache.
#pragma once

#include <atomic>
#include <limits>
#include <vector>

#include "camera.h"
#include "radiance_cache.h"
#include "render_settings.h"
#include "rng.h"
#include "scene.h"
#include "weight_window.h"

namespace adrrs {

// Per-thread counters, summed into the render's statistics after each pass.
struct PathCounters {
    uint64_t paths = 0, rays = 0, shadow_rays = 0, nonfinite_samples = 0;
    // Light reaching the camera (path weight x radiance, mean RGB) after one bounce off the primary hit
    // (direct lighting) and after more (indirect): what decides whether training is worth its passes.
    double direct_light = 0.0, indirect_light = 0.0;
    // ADRRS decisions
    uint64_t adjoint_decisions = 0;  // vertices where the weight window was applied
    uint64_t coarse_decisions = 0;   // ...of which answered by a coarser cache level
    uint64_t fallbacks = 0;          // vertices past the primary hit where cache or I was not usable
    uint64_t delta_vertices = 0;     // vertices with only delta lobes: classic roulette (the cache cannot say)
    uint64_t rouletted = 0;          // paths ended by roulette (any mode)
    uint64_t window_roulettes = 0;   // adjoint decisions that rouletted (survivors included)
    uint64_t window_kills = 0;       // ...and ended the path
    uint64_t split_events = 0, split_copies = 0;  // vertices that split; extra copies they made
    uint64_t survival_cap_hits = 0, split_cap_hits = 0, tree_cap_hits = 0;
    uint64_t largest_tree = 1;       // most paths in one camera sample's tree
    float min_survival_probability = 1.f;  // over adjoint roulette decisions
    float max_survival_probability = 0.f;
    float max_split_factor = 1.f;

    void operator+=(const PathCounters& o) {
        paths += o.paths;
        rays += o.rays;
        shadow_rays += o.shadow_rays;
        nonfinite_samples += o.nonfinite_samples;
        direct_light += o.direct_light;
        indirect_light += o.indirect_light;
        adjoint_decisions += o.adjoint_decisions;
        coarse_decisions += o.coarse_decisions;
        fallbacks += o.fallbacks;
        delta_vertices += o.delta_vertices;
        rouletted += o.rouletted;
        window_roulettes += o.window_roulettes;
        window_kills += o.window_kills;
        split_events += o.split_events;
        split_copies += o.split_copies;
        survival_cap_hits += o.survival_cap_hits;
        split_cap_hits += o.split_cap_hits;
        tree_cap_hits += o.tree_cap_hits;
        largest_tree = std::max(largest_tree, o.largest_tree);
        min_survival_probability = std::min(min_survival_probability, o.min_survival_probability);
        max_survival_probability = std::max(max_survival_probability, o.max_survival_probability);
        max_split_factor = std::max(max_split_factor, o.max_split_factor);
    }
};

// Benchmark hook: remembers the first `capacity` rays cast (any thread), so their raw Embree cost can be
// timed separately on exactly the same queries.
class RayRecorder {
public:
    explicit RayRecorder(size_t capacity) : capacity_(capacity), rays_(capacity) {}
    struct Ray {
        Vec3 origin, dir;
        float tnear, tfar;
        bool shadow;
    };
    void record(Vec3 o, Vec3 d, float tnear, float tfar, bool shadow) {
        const size_t i = next_.fetch_add(1, std::memory_order_relaxed);
        if (i < capacity_) rays_[i] = {o, d, tnear, tfar, shadow};
    }
    size_t size() const { return std::min(capacity_, next_.load(std::memory_order_relaxed)); }
    const std::vector<Ray>& rays() const { return rays_; }

private:
    size_t capacity_;
    std::atomic<size_t> next_{0};
    std::vector<Ray> rays_;
};

// What one camera sample's ADRRS decisions and training need, and what the sample reports back.
struct SampleContext {
    const RadianceCache* cache = nullptr;      // keys (always in adrrs mode) and, if `decide`, the estimates
    bool decide = false;                       // false in the first training pass: classic roulette
    float pixel = std::numeric_limits<float>::quiet_NaN();  // I for this sample's pixel
    std::vector<CacheRecord>* records = nullptr;  // training passes: where to record L_r samples
    uint32_t tree_paths = 1;                   // paths in this camera sample's tree so far
    bool camera_ray_hit = false;               // set by the tracer: did the camera ray hit a surface?
    bool holdout = false;                      // set by the tracer: the camera ray hit a holdout instance
};

struct PathSample {
    Color radiance;
    float alpha = 0.f;
};

class PathTracer {
public:
    PathTracer(const CompiledScene& scene, const RenderSettings& settings, RayRecorder* recorder)
        : scene_(scene), settings_(settings), recorder_(recorder),
          window_{settings.window_width, settings.min_survival, settings.max_split} {}

    PathSample trace(const CameraRay& ray, Rng& rng, PathCounters& counters, SampleContext& adjoint) const;

private:
    struct Vertex;  // the state a path carries to its next vertex
    Color radiance(const Vertex& from, Rng& rng, PathCounters& c, SampleContext& adj) const;
    float continuation_factor(const Bsdf& bsdf, const CachePoint* where, Color weight, uint32_t depth, Rng& rng,
                              PathCounters& c, SampleContext& adj, uint32_t& copies) const;
    // camera_ray: instances hidden from the camera are passed through.
    bool intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, PathCounters& c, bool camera_ray = false) const;
    bool occluded(Vec3 o, Vec3 d, float tnear, float tfar, PathCounters& c) const;
    Color next_event(const SurfaceHit& s, const Bsdf& bsdf, Rng& rng, PathCounters& c) const;
    Color environment_event(const SurfaceHit& s, const Bsdf& bsdf, float pmf, float u1, float u2,
                            PathCounters& c) const;
    Color lamps_along(const Vertex& v, float tmax) const;
    Color lamp_event(const SurfaceHit& s, const Bsdf& bsdf, const Lamp& lamp, float pmf, float u1, float u2,
                     PathCounters& c) const;

    const CompiledScene& scene_;
    const RenderSettings& settings_;
    RayRecorder* recorder_;
    WeightWindow window_;
};

}  // namespace adrrs
