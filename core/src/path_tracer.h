// Unidirectional path tracer: next-event estimation and cosine-weighted BSDF sampling combined by
// multiple importance sampling (power heuristic), with the roulette policy chosen in RenderSettings.
#pragma once

#include <atomic>
#include <vector>

#include "camera.h"
#include "render_settings.h"
#include "rng.h"
#include "scene.h"

namespace adrrs {

// Per-thread counters, summed into the render's statistics after each pass.
struct PathCounters {
    uint64_t paths = 0, rays = 0, shadow_rays = 0, nonfinite_samples = 0;
    void operator+=(const PathCounters& o) {
        paths += o.paths;
        rays += o.rays;
        shadow_rays += o.shadow_rays;
        nonfinite_samples += o.nonfinite_samples;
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
    bool full() const { return next_.load(std::memory_order_relaxed) >= capacity_; }
    size_t size() const { return std::min(capacity_, next_.load(std::memory_order_relaxed)); }
    const std::vector<Ray>& rays() const { return rays_; }

private:
    size_t capacity_;
    std::atomic<size_t> next_{0};
    std::vector<Ray> rays_;
};

struct PathSample {
    Color radiance;
    float alpha = 0.f;
};

class PathTracer {
public:
    PathTracer(const CompiledScene& scene, const RenderSettings& settings, RayRecorder* recorder)
        : scene_(scene), settings_(settings), recorder_(recorder) {}

    PathSample trace(const CameraRay& ray, Rng& rng, PathCounters& counters) const;

private:
    bool intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, PathCounters& c) const;
    bool occluded(Vec3 o, Vec3 d, float tnear, float tfar, PathCounters& c) const;
    Color next_event(const SurfaceHit& s, Color beta, Rng& rng, PathCounters& c) const;

    const CompiledScene& scene_;
    const RenderSettings& settings_;
    RayRecorder* recorder_;
};

}  // namespace adrrs
