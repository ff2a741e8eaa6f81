// Unidirectional path tracer: next-event estimation (emissive triangles, lamps, the environment) and BSDF
// sampling (bsdf.h: each closure's lobes) combined by multiple importance sampling (power heuristic), with
// the roulette policy chosen in RenderSettings:
// none, classic (throughput-based), ADRRS (weight window on the cached adjoint, with splitting) or EARS
// (the efficiency-optimal splitting factor from the cache's second moments and costs).
//
// trace() is recursive so that splitting is natural (each copy recurses on its own) and so that each
// vertex knows, on the way back, what its continuation brought back: the training passes record exactly
// that value in the radiance cache. Passes that record nothing use trace_batch(), the same vertex
// pieces breadth first over many samples, with rays in packets.
#pragma once

#include <algorithm>
#include <atomic>
#include <limits>
#include <optional>
#include <vector>

#include "camera.h"
#include "data_passes.h"
#include "efficiency_aware.h"
#include "guiding_field.h"
#include "radiance_cache.h"
#include "render_settings.h"
#include "sample_sequence.h"
#include "scene.h"
#include "weight_window.h"

namespace adrrs {

// Per-thread counters, summed into the render's statistics after each pass.
// Every counter the tracer keeps, once: X(type, field, initial value, how per-thread counts combine
// (sum | max | min), the statistics dict it appears in ("" = top level, "adrrs"), its key there). The
// struct, its merge and RenderSession.stats() in Python are all generated from this list.
#define ADRRS_PATH_COUNTERS(X)                                                                                \
    X(uint64_t, paths, 0, sum, "", "paths")                                                                   \
    X(uint64_t, rays, 0, sum, "", "rays")                                                                     \
    X(uint64_t, shadow_rays, 0, sum, "", "shadow_rays")                                                       \
    X(uint64_t, nonfinite_samples, 0, sum, "", "nonfinite_samples")                                           \
    /* Light reaching the camera (path weight x radiance, mean RGB) after one bounce off the primary  */      \
    /* hit (direct) and after more (indirect): what decides whether training is worth its passes.     */      \
    X(double, direct_light, 0.0, sum, "", "direct_light")                                                     \
    X(double, indirect_light, 0.0, sum, "", "indirect_light")                                                 \
    X(uint64_t, rouletted, 0, sum, "", "rouletted") /* paths ended by roulette (any mode) */                  \
    X(uint64_t, adjoint_decisions, 0, sum, "adrrs", "decisions") /* vertices the window decided at */         \
    X(uint64_t, coarse_decisions, 0, sum, "adrrs", "coarse_decisions") /* ...by a coarser cache level */      \
    X(uint64_t, fallbacks, 0, sum, "adrrs", "fallbacks") /* past the primary hit, cache or I unusable */      \
    X(uint64_t, delta_vertices, 0, sum, "adrrs", "delta_vertices") /* delta lobes only: classic RR */         \
    X(uint64_t, window_roulettes, 0, sum, "adrrs", "window_roulettes") /* decisions that rouletted */         \
    X(uint64_t, window_kills, 0, sum, "adrrs", "window_kills") /* ...and ended the path */                    \
    X(uint64_t, split_events, 0, sum, "adrrs", "split_events") /* vertices that split */                      \
    X(uint64_t, split_copies, 0, sum, "adrrs", "split_copies") /* extra copies they made */                   \
    X(uint64_t, survival_cap_hits, 0, sum, "adrrs", "survival_cap_hits")                                      \
    X(uint64_t, split_cap_hits, 0, sum, "adrrs", "split_cap_hits")                                            \
    X(uint64_t, tree_cap_hits, 0, sum, "adrrs", "tree_cap_hits")                                              \
    X(uint64_t, largest_tree, 1, max, "adrrs", "largest_tree") /* most paths in one sample's tree */          \
    X(float, min_survival_probability, 1.f, min, "adrrs", "min_survival_probability")                         \
    X(float, max_survival_probability, 0.f, max, "adrrs", "max_survival_probability")                         \
    X(float, max_split_factor, 1.f, max, "adrrs", "max_split_factor")                                         \
    X(uint64_t, guide_decisions, 0, sum, "adrrs", "guide_decisions") /* ...the guide's estimate the larger */ \
    X(uint64_t, guided_vertices, 0, sum, "", "guided_vertices") /* vertices with a guiding distribution */    \
    X(uint64_t, guided_samples, 0, sum, "", "guided_samples") /* directions drawn from it */                  \
    X(uint64_t, scattered, 0, sum, "", "scattered_directions") /* continuation directions drawn, any way */   \
    X(uint64_t, transparent_passes, 0, sum, "", "transparent_passes") /* on through a hit */                  \
    X(uint64_t, shadow_transparent_hits, 0, sum, "", "shadow_transparent_hits")

struct PathCounters {
#define ADRRS_DECLARE_COUNTER(type, field, initial, combine, group, key) type field = initial;
    ADRRS_PATH_COUNTERS(ADRRS_DECLARE_COUNTER)
#undef ADRRS_DECLARE_COUNTER

    void operator+=(const PathCounters& o) {
#define ADRRS_MERGE_COUNTER(type, field, initial, combine, group, key) field = merge_##combine(field, o.field);
        ADRRS_PATH_COUNTERS(ADRRS_MERGE_COUNTER)
#undef ADRRS_MERGE_COUNTER
    }

private:
    template <typename T>
    static T merge_sum(T a, T b) {
        return a + b;
    }
    template <typename T>
    static T merge_max(T a, T b) {
        return std::max(a, b);
    }
    template <typename T>
    static T merge_min(T a, T b) {
        return std::min(a, b);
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

// The density a vertex's continuation draws directions with: the BSDF's, or with path guiding the
// one-sample mixture fraction * guide + (1 - fraction) * BSDF. Light sampling's MIS weights use the same
// density, so the two strategies' weights still sum to one. Never zero where the BSDF is not.
struct ScatterDensity {
    GuideDistribution guide;
    float fraction = 0.f;
    bool mirrored = false;  // test hook (guiding_poison): the guide's distribution turned inside out
    uint8_t side = 0;  // guiding_side() of the surface
    // The one-sample mixture of a guide density and the BSDF's.
    float mixture(float guide_pdf, float bsdf_pdf) const { return fraction * guide_pdf + (1.f - fraction) * bsdf_pdf; }
    // The guide's own density at wi (0 without a guide).
    float guide_pdf(Vec3 wi) const { return guide ? guide.pdf(mirrored ? -wi : wi) : 0.f; }
    // The same, given wi's square coordinates (u, v) (direction_to_square: what a record also needs).
    float guide_pdf(Vec3 wi, float u, float v) const {
        return !guide ? 0.f : mirrored ? guide.pdf(-wi) : guide.pdf_at_square(u, v);
    }
    // The density at wi, given the BSDF's there.
    float operator()(Vec3 wi, float bsdf_pdf) const { return guide ? mixture(guide_pdf(wi), bsdf_pdf) : bsdf_pdf; }
    // The guide's estimate of the radiance arriving from wi, where it has density guide_pdf (mean RGB;
    // negative: no estimate). The guide learned radiance times side_cosine: divided out, but never by
    // less than 0.05 (grazing directions, where both are near zero, would be noise over noise).
    float incident(float guide_pdf, Vec3 wi) const {
        return guide ? guide_pdf * guide.mean_energy() / std::max(0.05f, side_cosine(wi, side)) : -1.f;
    }
    // A direction from the guide for the point (u, v) of the square, and the guide's density there.
    Vec3 sample_guide(float u, float v, float& guide_pdf) const {
        const Vec3 w = guide.sample(u, v, guide_pdf);
        return mirrored ? -w : w;
    }
};

// What one camera sample's ADRRS decisions and training need, and what the sample reports back.
struct SampleContext {
    const RadianceCache* cache = nullptr;  // keys (always in adrrs mode) and, if `decide`, the estimates
    bool decide = false;  // false in the first training pass: classic roulette
    float pixel = std::numeric_limits<float>::quiet_NaN();  // I for this sample's pixel
    float image_factor = std::numeric_limits<float>::quiet_NaN();  // EARS: sqrt(C / V) of the image
    // Training passes: where to record L_r samples (adrrs), or one copy's contribution and cost (ears).
    std::vector<CacheRecord>* records = nullptr;
    const GuidingField* guide = nullptr;  // path guiding: where directions are sampled from (null: BSDF only)
    std::vector<GuidingRecord>* guide_records = nullptr;  // training passes: incident radiance samples
    const GuidingField* guide_learner = nullptr;  // with guide_records: the field they go to (its leaves)
    uint32_t tree_paths = 1;  // paths in this camera sample's tree so far
    float escaped = 0.f;  // set by the tracer: the camera ray's weight that reached the background (alpha)
    bool holdout = false;  // set by the tracer: the camera ray hit a holdout instance
    PrimaryHit* primary = nullptr;  // data passes: filled with what the camera ray hit (null: not asked)
    DecisionTally* decisions = nullptr;  // ADRRS views: added to at every decision (null: not asked)
    LightSplit* light = nullptr;  // light passes: this sample's radiance split (null: not asked)
};

struct PathSample {
    Color radiance;
    float alpha = 0.f;
};

// One camera sample for PathTracer::trace_batch: its ray, the numbers it draws and its pixel's I (or
// EARS's relative error scale).
struct BatchSample {
    CameraRay ray;
    Sampler sampler;
    float pixel = std::numeric_limits<float>::quiet_NaN();
};

// What trace_batch gives back per sample: trace()'s result and the per-sample SampleContext fields.
struct BatchResult {
    PathSample sample;
    PrimaryHit primary;  // when the SampleContext asked for it
    DecisionTally decisions;  // likewise
    uint32_t tree_paths = 1;
};

class PathTracer {
public:
    PathTracer(const CompiledScene& scene, const RenderSettings& settings, RayRecorder* recorder)
        : scene_(scene),
          settings_(settings),
          recorder_(recorder),
          window_{settings.window_width, settings.survival_floor(), settings.max_split},
          efficiency_{settings.survival_floor(), settings.max_split} {}

    PathSample trace(const CameraRay& ray, Sampler& sampler, PathCounters& counters, SampleContext& adjoint) const;
    // The same estimator for many camera samples at once, breadth first: every path of the batch takes
    // one vertex per step, so each step's rays and shadow rays go to Embree in packets. Each path (and
    // each split copy: Sampler::later_copy) draws the numbers it would draw in trace(), so both cast the
    // same rays and their images differ by float rounding. Only for passes that record nothing on a
    // path's way back (batchable): `adj` gives the shared fields, its per-sample ones (pixel, primary,
    // decisions) come from the samples and go to `out`.
    void trace_batch(BatchSample* samples, size_t count, PathCounters& counters, const SampleContext& adj,
                     BatchResult* out) const;
    // No training records, guide records or light passes: what trace_batch cannot give.
    static bool batchable(const SampleContext& adj) { return !adj.records && !adj.guide_records && !adj.light; }
    // What a camera ray hits first (the data passes' centre ray): position and normal, no shading.
    PrimaryHit first_surface(const CameraRay& ray, PathCounters& counters) const;

private:
    struct Vertex;  // the state a path carries to its next vertex
    Color radiance(const Vertex& from, Sampler& sampler, PathCounters& c, SampleContext& adj) const;
    // What a ray found (path_tracer.cpp, arrive): the light it brings and whether the path goes on from
    // the surface it hit.
    struct Arrival {
        Color light{0.f};  // not yet times the ray's weight
        bool goes_on = false;  // false: the path ends with this light
        float alpha = 1.f;
        Color through{0.f};  // the surface's transparency
        bool mostly_opaque = true;  // at most half transparent: the data passes' surface
        bool primary = false;  // the data passes are taken here
        bool scatters = false;  // it reflects and the path may still scatter
    };
    Color lamps_before(const Vertex& v, bool found, const RayHit& hit) const;
    static void tally(const Vertex& v, Color light, PathCounters& c);
    bool ends_without_surface(const Vertex& v, bool found, const RayHit& hit, Color lamps, PathCounters& c,
                              SampleContext& adj, Color& light) const;
    Arrival arrive(const Vertex& v, const RayHit& hit, const SurfaceHit& s, const ShadingPoint& point, Color lamps,
                   Sampler& sampler, PathCounters& c, SampleContext& adj) const;
    Bsdf surface_bsdf(const Vertex& v, const SurfaceHit& s, const ShadingPoint& point, const Arrival& a,
                      std::optional<GraphInputs>& graph_inputs, SampleContext& adj) const;
    bool passes(const Arrival& a, const Bsdf& bsdf, Sampler& sampler, Color& through, float& scale) const;
    static Vertex passed_on(const Vertex& v, float hit_t, Color through, bool opaque_alpha);
    // A continuation direction and the two densities its mixture weight came from.
    struct Direction {
        BsdfSample bs;
        float pdf_guide = 0.f, pdf_bsdf = 0.f;
        float square_u = 0.f, square_v = 0.f;  // bs.wi on the guide's square, if on_square
        bool on_square = false;
    };
    ScatterDensity guide_density(const SurfaceHit& s, const Bsdf& bsdf, bool learns_guiding, uint8_t side,
                                 PathCounters& c, const SampleContext& adj, uint32_t& leaf) const;
    bool draw_direction(const SurfaceHit& s, const Bsdf& bsdf, const ScatterDensity& density, Sampler& sampler,
                        PathCounters& c, Direction& d) const;
    Vertex continued(const Vertex& v, const SurfaceHit& s, const Direction& d, const ScatterDensity& density,
                     float q_scaled) const;
    CachePoint cache_point(const Vertex& v, const SurfaceHit& s, const Bsdf& bsdf, const SampleContext& adj) const;
    static float guide_reflected(const Vertex& v, const SurfaceHit& s);
    struct InFlight;  // trace_batch: a path waiting for its next ray's hit
    struct PendingLight;  // trace_batch: a light sample waiting for its shadow ray
    // trace_batch's vertex: what radiance() and scatter() do, with the continuations and the light
    // sample pushed for the next step instead of followed.
    void shade_in_batch(const InFlight& p, const RayHit& hit, bool found, PathCounters& c, SampleContext& adj,
                        Color& radiance, std::vector<InFlight>& next, std::vector<PendingLight>& lights) const;
    // The light s reflects back along v.dir through `bsdf` (next-event estimation and the continuation),
    // for a path that chose to scatter there with probability 1 / scale (else passed through).
    Color scatter(const Vertex& v, const SurfaceHit& s, const Bsdf& bsdf, float scale, Sampler& sampler,
                  PathCounters& c, SampleContext& adj) const;
    // The path going on straight through a transparent surface it hit at hit_t, weighted by `through`
    // (the transparency over the probability of passing); `opaque_alpha`: the surface counts as the
    // camera ray's first hit for the data passes (its alpha is at least one half, as Cycles decides).
    Color pass_through(const Vertex& v, float hit_t, Color through, bool opaque_alpha, Sampler& sampler,
                       PathCounters& c, SampleContext& adj) const;
    float continuation_factor(const Bsdf& bsdf, const CachePoint* where, float guide_reflected, Color weight,
                              uint32_t depth, Sampler& sampler, PathCounters& c, SampleContext& adj,
                              uint32_t& copies) const;
    // Instances with flag `hidden_by` (kInstanceCameraHidden for camera rays, the lobe's flag for
    // scattered rays) are passed through; emitting surfaces never are for scattered rays (the kinds of
    // ray they hide from would still meet their light through light sampling).
    bool intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, PathCounters& c, uint8_t hidden_by) const;
    bool intersect_passing(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, uint8_t hidden_by) const;
    // What of the light along a shadow ray arrives: 0 behind an opaque surface, else the product of the
    // transparent surfaces' transparency it passes (Cycles' transparent shadows; blocked after
    // max_transparent_bounces of them); shadow-hidden instances are passed through.
    // `passed`: transparent surfaces the path went through before (the cap counts the path's, as Cycles).
    Color transmittance(Vec3 o, Vec3 d, float tnear, float tfar, uint32_t passed, PathCounters& c) const;
    Color transmittance_through(Vec3 o, Vec3 d, float tnear, float tfar, uint32_t passed, PathCounters& c) const;
    // wi: the direction towards the light point it sampled (light passes split its value by it); passed:
    // the transparent surfaces the path went through (transmittance).
    Color next_event(const SurfaceHit& s, const Bsdf& bsdf, const ScatterDensity& density, uint32_t passed,
                     Sampler& sampler, PathCounters& c, Vec3& wi) const;
    // Next-event estimation in two halves, so a batch can trace its shadow rays together: the light point
    // and what it would bring, then (arrived) that times the shadow ray's transmittance and the MIS weight.
    struct LightSample {
        bool traced = false;  // false: nothing to trace (no light point, or it brings nothing)
        Color unweighted{0.f};  // f * Le / pdf, without the MIS weight
        Vec3 origin, dir;  // the shadow ray, t in (0, tfar)
        float tfar = 0.f;
        Vec3 wi;  // towards the light point
        float pdf_light = 0.f, pdf_bsdf = 0.f;
        bool mis = true;  // false: BSDF rays cannot meet this light (delta lamps), weight 1
    };
    LightSample sample_light(const SurfaceHit& s, const Bsdf& bsdf, Sampler& sampler) const;
    LightSample environment_sample(const SurfaceHit& s, const Bsdf& bsdf, float pmf, float u1, float u2) const;
    LightSample lamp_sample(const SurfaceHit& s, const Bsdf& bsdf, const Lamp& lamp, float pmf, float u1,
                            float u2) const;
    Color arrived(const LightSample& l, Color through, const ScatterDensity& density) const;
    Color lamps_along(const Vertex& v, float tmax) const;
    Color lamp_event(const SurfaceHit& s, const Bsdf& bsdf, const ScatterDensity& density, const Lamp& lamp, float pmf,
                     float u1, float u2, uint32_t passed, PathCounters& c, Vec3& wi) const;
    // Light passes: adds `value`, light that left the first hit towards wi, to the split by lobe kind.
    void split_first_bounce(const Bsdf& bsdf, Vec3 wi, bool delta, bool transmitted, Color direct, Color indirect,
                            LightSplit& out) const;

    const CompiledScene& scene_;
    const RenderSettings& settings_;
    RayRecorder* recorder_;
    WeightWindow window_;
    EfficiencyAwareRule efficiency_;
};

}  // namespace adrrs
