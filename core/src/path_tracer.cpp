#include "path_tracer.h"

#include <algorithm>
#include <optional>

#include "ray_offset.h"
#include "sampling.h"

namespace adrrs {

struct PathTracer::Vertex {
    Vec3 origin, dir;
    float tnear = 0.f, tfar = kInfinity;
    uint32_t depth = 0;  // scatterings before this ray
    Color weight{1.f};  // nu: the path weight of this ray (f cos / pdf products over RR/split factors)
    float bsdf_pdf = 0.f;  // solid-angle pdf this ray was sampled with (for MIS at emitters it hits)
    Vec3 prev_p;  // the scattering point it left (not the offset origin: MIS needs NEE's geometry)
    bool specular = false;  // sampled from a delta lobe: emitters it hits get no MIS weight (NEE cannot)
    uint8_t hidden_by = kInstanceCameraHidden;  // the InstanceFlags bit of instances this ray passes through
    float guide_incident = -1.f;  // the previous vertex's guide: radiance arriving along dir (< 0: none)
    // After passing through transparent surfaces (the same ray, tnear beyond them; depth unchanged):
    uint32_t transparent_bounces = 0;
    float lamps_from = 0.f;  // lamps nearer than this along the ray were counted before
    bool primary_done = false;  // a camera ray's data passes were taken at a surface before
};

namespace {
// Hidden instances are passed through by continuing the same ray just beyond the hit (the same origin,
// so nothing drifts); a relative step of 1e-6 is above the hit distance's float error. Bounded: a ray
// through more hidden surfaces than this counts as ending at the last one.
constexpr int kMaxPassThrough = 64;
float beyond(float t) { return t + std::max(1e-6f * t, 1e-30f); }
// Cycles writes the data passes at the first surface whose transparency is at most this (its pass alpha
// threshold, 0.5 by default: alpha at least one half).
constexpr float kPassAlphaThreshold = 0.5f;
}  // namespace

// The common case inline (no instance hidden from this ray): out of line, the call alone cost ~20
// instructions a ray (bench instructions).
[[gnu::always_inline]] inline bool PathTracer::intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit,
                                                         PathCounters& c, uint8_t hidden_by) const {
    ++c.rays;
    if (recorder_) recorder_->record(o, d, tnear, tfar, false);
    if (!(scene_.any_instance_flags() & hidden_by)) return scene_.accel().intersect(o, d, tnear, tfar, hit);
    return intersect_passing(o, d, tnear, tfar, hit, hidden_by);
}

bool PathTracer::intersect_passing(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, uint8_t hidden_by) const {
    const bool emitters_stay = hidden_by != kInstanceCameraHidden;
    for (int i = 0; i < kMaxPassThrough; ++i) {
        hit = RayHit();
        if (!scene_.accel().intersect(o, d, tnear, tfar, hit)) return false;
        if (!(scene_.instance_flags(hit.instance) & hidden_by)) return true;
        if (emitters_stay && scene_.hit_emits(hit)) return true;
        tnear = beyond(hit.t);
    }
    return false;
}

[[gnu::always_inline]] inline Color PathTracer::transmittance(Vec3 o, Vec3 d, float tnear, float tfar, uint32_t passed,
                                                              PathCounters& c) const {
    ++c.rays;
    ++c.shadow_rays;
    if (recorder_) recorder_->record(o, d, tnear, tfar, true);
    const bool hidden = scene_.any_instance_flags() & kInstanceShadowHidden;
    if (!hidden && !scene_.transparent()) return scene_.accel().occluded(o, d, tnear, tfar) ? Color(0.f) : Color(1.f);
    return transmittance_through(o, d, tnear, tfar, passed, c);
}

Color PathTracer::transmittance_through(Vec3 o, Vec3 d, float tnear, float tfar, uint32_t passed,
                                        PathCounters& c) const {
    Color through(1.f);
    uint32_t transparent_hits = passed;
    for (int i = 0; i < kMaxPassThrough; ++i) {
        RayHit hit;
        if (!scene_.accel().intersect(o, d, tnear, tfar, hit)) return through;
        tnear = beyond(hit.t);
        if (scene_.instance_flags(hit.instance) & kInstanceShadowHidden) continue;
        if (++transparent_hits > settings_.max_transparent_bounces) return Color(0.f);
        through *= scene_.transparency(hit);
        if (through.is_black()) return Color(0.f);
        ++c.shadow_transparent_hits;
    }
    return Color(0.f);
}

// ---- Next-event estimation: one light point, weighted against BSDF sampling by MIS ---------------
// Returns the reflected radiance estimate (not yet multiplied by the path weight). Only non-delta lobes
// can be reached this way: the caller skips NEE when the BSDF has none.
namespace {
// Shadow rays leave on the side of the surface wi points to (reflection or transmission).
Vec3 leave(const SurfaceHit& s, Vec3 wi) {
    return offset_ray_origin(s.p, dot(s.ng, wi) > 0.f ? s.ng : -s.ng, s.ray_epsilon);
}
}  // namespace

Color PathTracer::next_event(const SurfaceHit& s, const Bsdf& bsdf, const ScatterDensity& density, uint32_t passed,
                             Sampler& sampler, PathCounters& c, Vec3& wi) const {
    const LightSample l = sample_light(s, bsdf, sampler);
    wi = l.wi;
    if (!l.traced) return Color(0.f);
    const Color through = transmittance(l.origin, l.dir, 0.f, l.tfar, passed, c);
    if (through.is_black()) return Color(0.f);
    return arrived(l, through, density);
}

// The MIS weight only for light that arrives: with guiding it costs a tree walk.
[[gnu::always_inline]] inline Color PathTracer::arrived(const LightSample& l, Color through,
                                                        const ScatterDensity& density) const {
    return l.unweighted * through * (l.mis ? power_heuristic(l.pdf_light, density(l.wi, l.pdf_bsdf)) : 1.f);
}

[[gnu::always_inline]] inline PathTracer::LightSample PathTracer::sample_light(const SurfaceHit& s, const Bsdf& bsdf,
                                                                               Sampler& sampler) const {
    LightSample out;
    float pmf = 0.f;
    const float u_pick = sampler.uniform();
    float u1, u2;
    sampler.vertex(VertexPair::LightPoint, u1, u2);
    const size_t pick = scene_.light_distribution().sample(u_pick, pmf);
    if (!(pmf > 0.f)) return out;
    if (pick == scene_.environment_light()) return environment_sample(s, bsdf, pmf, u1, u2);
    if (pick >= scene_.emitters().size())
        return lamp_sample(s, bsdf, scene_.lamps()[pick - scene_.emitters().size()], pmf, u1, u2);
    const Emitter& e = scene_.emitters()[pick];
    float b1, b2;
    sample_uniform_triangle(u1, u2, b1, b2);
    const Vec3 pl = e.p0 + e.e1 * b1 + e.e2 * b2;

    const Vec3 to_light = pl - s.p;
    const float dist2 = dot(to_light, to_light);
    if (!(dist2 > 0.f)) return out;
    const Vec3 wi = to_light / std::sqrt(dist2);
    out.wi = wi;
    const float cos_light = std::fabs(dot(e.normal, wi));
    if (cos_light <= 0.f) return out;
    const Color f = bsdf.eval(wi, out.pdf_bsdf);
    if (f.is_black()) return out;
    out.pdf_light = scene_.light_pdf(e.radiance, dist2, cos_light);
    Color le = e.radiance;
    if (e.textured) {  // the texture or graph here; e.radiance only weighed the pick
        const Material& mat = scene_.material(scene_.mesh_of(e.instance).material_ids[e.triangle]);
        le = scene_.emitted(mat, scene_.point_at(e.instance, e.triangle, b1, b2, mat));
    }
    out.unweighted = f * le * (1.f / out.pdf_light);
    if (out.unweighted.is_black()) return out;

    // Offset both ends off their surfaces; the segment [origin, target] then excludes both triangles.
    out.origin = leave(s, wi);
    const Vec3 target = offset_ray_origin(pl, dot(e.normal, wi) < 0.f ? e.normal : -e.normal, e.ray_epsilon);
    out.dir = target - out.origin;
    out.tfar = 1.f;
    out.traced = true;
    return out;
}

// Lamps with a size are also hit by BSDF rays (lamps_along): MIS between the two; delta lamps (and the
// inside of a sphere lamp, which BSDF rays do not see) are NEE's alone.
PathTracer::LightSample PathTracer::lamp_sample(const SurfaceHit& s, const Bsdf& bsdf, const Lamp& lamp, float pmf,
                                                float u1, float u2) const {
    LightSample out;
    const LampSample ls = sample_lamp(lamp, s.p, s.ns, u1, u2);
    if (!ls.valid()) return out;
    out.wi = ls.wi;
    const Color f = bsdf.eval(ls.wi, out.pdf_bsdf);
    out.unweighted = f * ls.value * (1.f / pmf);
    if (out.unweighted.is_zero()) return out;  // not is_black: a negative lamp's light counts
    // The lamp point is not on any surface: the shadow ray may run all the way to it.
    out.origin = leave(s, ls.wi);
    out.dir = ls.wi;
    out.tfar = std::isfinite(ls.distance) ? length(s.p + ls.wi * ls.distance - out.origin) : kInfinity;
    out.mis = lamp_has_area(lamp) && std::isfinite(ls.pdf) &&
              !(lamp.kind == LampKind::Point && lamp.sphere && length(lamp.position - s.p) <= lamp.radius);
    out.pdf_light = pmf * ls.pdf;
    out.traced = true;
    return out;
}

// The environment map is sampled by next-event estimation and reached by BSDF rays: MIS between them.
PathTracer::LightSample PathTracer::environment_sample(const SurfaceHit& s, const Bsdf& bsdf, float pmf, float u1,
                                                       float u2) const {
    LightSample out;
    Color li;
    float pdf_env = 0.f;
    if (!scene_.environment()->sample(u1, u2, out.wi, li, pdf_env)) return out;
    if (li.is_black()) return out;
    const Color f = bsdf.eval(out.wi, out.pdf_bsdf);
    out.pdf_light = pmf * pdf_env;
    out.unweighted = f * li * (1.f / out.pdf_light);
    if (out.unweighted.is_black()) return out;
    out.origin = leave(s, out.wi);
    out.dir = out.wi;
    out.tfar = kInfinity;
    out.traced = true;
    return out;
}

// Radiance from the lamps a BSDF ray meets before `tmax` (lamps are transparent: the ray goes on).
Color PathTracer::lamps_along(const Vertex& v, float tmax) const {
    Color sum(0.f);
    for (uint32_t i : scene_.hittable_lamps()) {
        LampHit h;
        if (!lamp_hit(scene_.lamps()[i], v.prev_p, v.dir, tmax, h) || h.distance <= v.lamps_from) continue;
        const float w = v.specular ? 1.f : power_heuristic(v.bsdf_pdf, scene_.lamp_pick(i) * h.pdf);
        sum += h.radiance * w;
    }
    return sum;
}

void PathTracer::split_first_bounce(const Bsdf& bsdf, Vec3 wi, bool delta, bool transmitted, Color direct,
                                    Color indirect, LightSplit& out) const {
    if (delta) {  // a mirror or smooth glass: one lobe's, and never diffuse
        const int k = int(transmitted ? ScatterKind::Transmission : ScatterKind::Glossy);
        out.direct[k] += direct;
        out.indirect[k] += indirect;
        return;
    }
    // Each kind's share of f cos at wi, per channel (Cycles' pass weights): the shares sum to one.
    Color parts[kScatterKinds];
    bsdf.eval_by_kind(wi, parts);
    const Color total = parts[0] + parts[1] + parts[2];
    for (int k = 0; k < kScatterKinds; ++k) {
        Color share;
        for (int ch = 0; ch < 3; ++ch) share[ch] = total[ch] != 0.f ? parts[k][ch] / total[ch] : 0.f;
        out.direct[k] += share * direct;
        out.indirect[k] += share * indirect;
    }
}

// ---- Roulette and splitting -----------------------------------------------------------------------
// Decides how the path continues from s: returns q (> 0) and sets `copies` (0 = path ends); each copy
// then carries weight * (f cos / pdf) / q. `weight` is the path weight arriving at s; `where` the cache
// point of s (adrrs and ears modes only); `guide_reflected` the guide's estimate (at the previous vertex,
// along the ray) of the radiance s reflects back (< 0: none). A vertex whose BSDF is all delta lobes (a
// mirror, smooth glass) skips the learned decision: the cache's bins cannot resolve where one exact
// direction leads, so classic().
float PathTracer::continuation_factor(const Bsdf& bsdf, const CachePoint* where, float guide_reflected, Color weight,
                                      uint32_t depth, Sampler& sampler, PathCounters& c, SampleContext& adj,
                                      uint32_t& copies) const {
    const Color albedo = bsdf.albedo_estimate();  // roughly the mean f cos / pdf of a sample
    copies = 1;
    const bool classic_eligible = depth + 1 >= settings_.rr_min_depth;
    auto classic = [&]() -> float {
        if (!classic_eligible) return 1.f;
        const float q = std::min(1.f, (weight * albedo).max_component());
        if (!(sampler.uniform() < q)) {
            copies = 0;
            ++c.rouletted;
        }
        return q > 0.f ? q : 1.f;
    };

    switch (settings_.roulette) {
        case RouletteMode::None:
            return 1.f;
        case RouletteMode::Classic:
            return classic();
        case RouletteMode::Adrrs:
        case RouletteMode::Ears:
            break;
    }
    const bool ears = settings_.roulette == RouletteMode::Ears;
    // Never at the primary hit: the first decision is at the second vertex (the cache's resolution is
    // coarser than what a pixel sees directly). EARS could split there (its authors do); measured
    // (`bench error`-style, 10 s, 2 seeds) it lost on every bench scene: Cornell box 152 vs 172,
    // two rooms 1.22 vs 1.44, glossy box 4.7 vs 7.9 efficiency, with the shared camera ray's saving
    // outweighed by splitting on cache cells that see the whole pixel footprint at once. Measured again
    // with cache resolution 16 (3 seeds, interleaved): 226 vs 287, 2.28 vs 2.52, 13.3 vs 16.0.
    if (depth == 0) return 1.f;
    if (!adj.decide) return classic();
    if (bsdf.all_delta()) {
        ++c.delta_vertices;
        return classic();
    }

    const RadianceCache::Estimate est = ears ? adj.cache->lookup(*where) : adj.cache->lookup_mean(*where);
    WindowDecision d;
    if (ears) {
        // Unreliable cells (too few samples, no light seen) fall back to classic roulette: what the
        // render would do without training, so an unlearned region costs efficiency, never correctness.
        const bool usable =
            est.efficiency.reliable && adj.pixel > 0.f && std::isfinite(adj.pixel) && adj.image_factor > 0.f;
        if (usable) d = efficiency_.decide(weight, adj.pixel, est.efficiency, adj.image_factor);
        if (!usable || !(d.factor > 0.f)) {
            ++c.fallbacks;
            if (adj.decisions) adj.decisions->fallbacks += 1.f;
            return classic();
        }
        ++c.adjoint_decisions;
        if (est.efficiency.level > 0) ++c.coarse_decisions;
    } else {
        // Expected contribution of the continuation: mean over RGB of nu (*) L_r, L_r the cache's; with
        // the guide's estimate the larger of the two (the guide resolves the direction the ray came along,
        // the cache only the cell it reached). Where the cache is unreliable the guide's alone decides.
        float expected = est.reliable ? (weight * est.mean).mean() : 0.f;
        if (!std::isfinite(expected)) expected = 0.f;
        const float from_guide = guide_reflected > 0.f ? weight.mean() * guide_reflected : 0.f;
        const bool guide_decides = std::isfinite(from_guide) && from_guide > expected;
        if (guide_decides) expected = from_guide;
        if (!(expected > 0.f) || !(adj.pixel > 0.f) || !std::isfinite(adj.pixel)) {
            ++c.fallbacks;  // an unreliable, zero, missing or NaN estimate never decides: that would be bias
            if (adj.decisions) adj.decisions->fallbacks += 1.f;
            return classic();
        }
        ++c.adjoint_decisions;
        if (guide_decides) ++c.guide_decisions;
        if (est.level > 0 && !guide_decides) ++c.coarse_decisions;
        d = window_.decide(expected, adj.pixel);
    }
    if (d.kind == WindowDecision::Kind::Split) {
        const uint32_t most = uint32_t(std::ceil(d.factor));
        if ((adj.tree_paths - 1) + (most - 1) > settings_.max_tree_copies) {
            ++c.tree_cap_hits;  // tree full: pass instead (q = 1 keeps the weights exact)
            if (adj.decisions) adj.decisions->decided(1.f);
            return 1.f;
        }
        if (d.capped) ++c.split_cap_hits;
        copies = uint32_t(std::floor(d.factor + sampler.uniform()));
        c.max_split_factor = std::max(c.max_split_factor, d.factor);
        if (copies > 1) {
            ++c.split_events;
            c.split_copies += copies - 1;
            adj.tree_paths += copies - 1;
            c.largest_tree = std::max<uint64_t>(c.largest_tree, adj.tree_paths);
        }
        if (adj.decisions) adj.decisions->decided(d.factor);
        return d.factor;
    }
    if (d.kind == WindowDecision::Kind::Roulette) {
        if (d.capped) ++c.survival_cap_hits;
        ++c.window_roulettes;
        c.min_survival_probability = std::min(c.min_survival_probability, d.factor);
        c.max_survival_probability = std::max(c.max_survival_probability, d.factor);
        if (!(sampler.uniform() < d.factor)) {
            copies = 0;
            ++c.rouletted;
            ++c.window_kills;
        }
        if (adj.decisions) adj.decisions->decided(d.factor);
        return d.factor;
    }
    if (adj.decisions) adj.decisions->decided(1.f);
    return 1.f;
}

// ---- What a ray brings, and what its path can do where it ends --------------------------------------
// Lamps are invisible to camera rays (as in Cycles by default) and seen by every later ray.
[[gnu::always_inline]] inline Color PathTracer::lamps_before(const Vertex& v, bool found, const RayHit& hit) const {
    return (v.depth > 0 && !scene_.hittable_lamps().empty()) ? lamps_along(v, found ? hit.t : kInfinity) : Color(0.f);
}

// Light a ray brings (weighted by the path) counts as direct when the ray left the primary hit.
[[gnu::always_inline]] inline void PathTracer::tally(const Vertex& v, Color light, PathCounters& c) {
    if (v.depth == 0) return;
    const double e = double((v.weight * light).mean());
    if (!std::isfinite(e)) return;
    (v.depth == 1 ? c.direct_light : c.indirect_light) += e;
}

// A ray that meets no surface to shade: it missed (the background and the lamps it passed) or hit a
// holdout. True with the light it brings (not yet times v.weight); false: it reached a surface.
[[gnu::always_inline]] inline bool PathTracer::ends_without_surface(const Vertex& v, bool found, const RayHit& hit,
                                                                    Color lamps, PathCounters& c, SampleContext& adj,
                                                                    Color& light) const {
    if (!found) {
        const bool primary = v.depth == 0 && adj.primary && !v.primary_done;
        if (primary) *adj.primary = PrimaryHit{};
        if (v.depth == 0 && adj.light) adj.light->environment = scene_.world(v.dir);  // also when transparent
        if (v.depth == 0) adj.escaped += v.weight.mean();
        if (v.depth == 0 && settings_.transparent_background) {
            light = Color(0.f);
            return true;
        }
        // A constant background is reached by BSDF sampling only (cosine sampling is already ideal for it
        // on diffuse surfaces), so its MIS weight is 1; an environment map is also sampled by NEE.
        const EnvironmentMap* env = scene_.environment();
        Color le = scene_.world(v.dir);
        if (env && v.depth > 0 && !v.specular)
            le = le * power_heuristic(v.bsdf_pdf, scene_.environment_pick() * env->pdf(v.dir));
        if (primary) adj.primary->albedo = clamp_unit(le);
        if (v.depth == 1 && adj.light) adj.light->second_emitted = le + lamps;
        tally(v, le + lamps, c);
        light = le + lamps;
        return true;
    }
    if (v.depth == 0 && (scene_.instance_flags(hit.instance) & kInstanceHoldout)) {
        adj.holdout = true;  // a hole in the image: black and transparent, as Cycles' holdout
        if (adj.primary) *adj.primary = PrimaryHit{};  // Cycles writes no data passes for it either
        light = Color(0.f);
        return true;
    }
    return false;
}

// At the surface s the ray hit: its emission (MIS-weighted), the data passes and light passes' share,
// and whether the path goes on from it.
[[gnu::always_inline]] inline PathTracer::Arrival PathTracer::arrive(const Vertex& v, const RayHit& hit,
                                                                     const SurfaceHit& s, const ShadingPoint& point,
                                                                     Color lamps, Sampler& sampler, PathCounters& c,
                                                                     SampleContext& adj) const {
    Arrival a;
    sampler.begin_vertex(v.depth);
    const Material& m = *s.material;
    a.alpha = scene_.alpha(m, point);
    a.through = scene_.is_transparent(m) ? m.transparency(a.alpha) : Color(0.f);
    // The data passes are the first surface at least half opaque (Cycles' pass alpha threshold): a
    // sample that scatters on a more transparent one writes none, as in Cycles.
    a.mostly_opaque = a.through.mean() <= kPassAlphaThreshold;
    a.primary = v.depth == 0 && adj.primary && !v.primary_done && a.mostly_opaque;
    const Color emitted = m.emits() ? scene_.emitted(m, point) : Color(0.f);
    if (a.primary) *adj.primary = PrimaryHit{true, s.p, s.ns, emitted, hit.instance, scene_.material_index(hit)};
    Color out = lamps;

    // ---- Emission ----
    if (m.emits()) {
        float w = 1.f;
        if (v.depth > 0 && !v.specular) {
            const Vec3 seg = s.p - v.prev_p;
            const Color picked = m.emission_varies() ? scene_.emitter_radiance(hit) : m.emission;
            w = power_heuristic(v.bsdf_pdf, scene_.light_pdf(picked, dot(seg, seg), -dot(s.ng, v.dir)));
        }
        out += emitted * w;
    }
    if (adj.light && v.depth <= 1) (v.depth == 0 ? adj.light->emission : adj.light->second_emitted) = out;
    tally(v, out, c);
    a.light = out;
    // Cycles ends a path at the surface after its last allowed transparent pass (at least one), emission
    // aside: what it would have reflected or let through is lost.
    if (v.transparent_bounces >= std::max(settings_.max_transparent_bounces, 1u)) return a;
    a.scatters = v.depth < settings_.max_depth && m.reflects();
    a.goes_on = a.scatters || !a.through.is_black();
    return a;
}

// The BSDF the path scatters with at a surface it goes on from (empty when it only passes through).
[[gnu::always_inline]] inline Bsdf PathTracer::surface_bsdf(const Vertex& v, const SurfaceHit& s,
                                                            const ShadingPoint& point, const Arrival& a,
                                                            std::optional<GraphInputs>& graph_inputs,
                                                            SampleContext& adj) const {
    static const std::vector<ClosureSpec> kNothing;
    const Material& m = *s.material;
    // Only for materials whose closures read shader graphs (built only then: a ShadingPoint is ~100 bytes).
    if (scene_.uses_graphs(m)) graph_inputs.emplace(GraphInputs{&scene_.graphs(), &scene_.textures(), point});
    Bsdf bsdf(a.scatters ? m.closures : kNothing, scene_.textures(), s.u, s.v,
              ShadingNormals{s.ns, s.ns_specular, s.ns_smooth, s.legacy_bump, s.tangent}, s.ng, -v.dir, s.front,
              a.alpha, graph_inputs ? &*graph_inputs : nullptr);
    if (a.primary && !bsdf.empty()) adj.primary->albedo = clamp_unit(bsdf.albedo_estimate());
    return bsdf;
}

// ---- Transparency: the path goes on through or scatters, in proportion to what each carries ----
// True: it passes, carrying `through` (the transparency over the probability of passing); false: it
// scatters, its weight times `scale` (1 over the probability of scattering).
[[gnu::always_inline]] inline bool PathTracer::passes(const Arrival& a, const Bsdf& bsdf, Sampler& sampler,
                                                      Color& through, float& scale) const {
    scale = 1.f;
    if (a.through.is_black()) return false;
    const float t = a.through.mean(), opaque = bsdf.empty() ? 0.f : bsdf.albedo_estimate().mean();
    const float p_pass = t > 0.f ? t / (t + std::max(opaque, 0.f)) : 0.f;
    if (p_pass >= 1.f || (p_pass > 0.f && sampler.uniform() < p_pass)) {
        through = a.through / p_pass;
        return true;
    }
    scale = 1.f / (1.f - p_pass);
    return false;
}

// ---- One path segment and everything after it ------------------------------------------------------
// Returns the radiance arriving along v.dir (not multiplied by v.weight).
Color PathTracer::radiance(const Vertex& v, Sampler& sampler, PathCounters& c, SampleContext& adj) const {
    RayHit hit;
    const bool found = intersect(v.origin, v.dir, v.tnear, v.tfar, hit, c, v.hidden_by);
    const Color lamps = lamps_before(v, found, hit);
    Color light;
    if (ends_without_surface(v, found, hit, lamps, c, adj, light)) return light;
    const SurfaceHit s = scene_.surface(hit, v.dir);
    const ShadingPoint point = scene_.shading_point(hit, s);
    const Arrival a = arrive(v, hit, s, point, lamps, sampler, c, adj);
    if (!a.goes_on) return a.light;
    std::optional<GraphInputs> graph_inputs;
    const Bsdf bsdf = surface_bsdf(v, s, point, a, graph_inputs, adj);
    Color through;
    float scale;
    if (passes(a, bsdf, sampler, through, scale))
        return a.light + pass_through(v, hit.t, through, a.mostly_opaque, sampler, c, adj);
    if (bsdf.empty()) return a.light;
    return a.light + scatter(v, s, bsdf, scale, sampler, c, adj);
}

[[gnu::always_inline]] inline PathTracer::Vertex PathTracer::passed_on(const Vertex& v, float hit_t, Color through,
                                                                       bool opaque_alpha) {
    Vertex next = v;  // the same ray, beyond this surface: nothing drifts
    next.tnear = beyond(hit_t);
    next.lamps_from = hit_t;
    next.weight = v.weight * through;
    ++next.transparent_bounces;
    next.primary_done = v.primary_done || (v.depth == 0 && opaque_alpha);
    return next;
}

Color PathTracer::pass_through(const Vertex& v, float hit_t, Color through, bool opaque_alpha, Sampler& sampler,
                               PathCounters& c, SampleContext& adj) const {
    ++c.transparent_passes;
    const Vertex next = passed_on(v, hit_t, through, opaque_alpha);
    // The light passes hold what arrives per unit weight: what lies behind adds in, times `through`.
    LightSplit* const split = v.depth <= 1 ? adj.light : nullptr;
    if (!split) return through * radiance(next, sampler, c, adj);
    const LightSplit before = *split;
    *split = LightSplit{};
    const Color incident = radiance(next, sampler, c, adj);
    LightSplit behind = *split;
    *split = before;
    if (v.depth == 1) {
        split->second_emitted += through * behind.second_emitted;
        return through * incident;
    }
    split->emission += through * behind.emission;
    split->environment += through * behind.environment;
    for (int k = 0; k < LightSplit::kKinds; ++k) {
        split->direct[k] += through * behind.direct[k];
        split->indirect[k] += through * behind.indirect[k];
        split->colour[k] = behind.colour[k];  // this surface did not scatter: the colour is the next one's
    }
    return through * incident;
}

// Path guiding at vertices whose every lobe has a density (a delta lobe has none to mix with). `leaf`:
// of s.p in the guide that is looked up.
[[gnu::always_inline]] inline ScatterDensity PathTracer::guide_density(const SurfaceHit& s, const Bsdf& bsdf,
                                                                       bool learns_guiding, uint8_t side,
                                                                       PathCounters& c, const SampleContext& adj,
                                                                       uint32_t& leaf) const {
    ScatterDensity density;
    if (!adj.guide || !bsdf.no_delta()) return density;
    density.side = side;
    leaf = adj.guide->leaf_of(s.p);
    density.guide = adj.guide->sampling_in(leaf, side);
    density.mirrored = settings_.guiding_poison;
    if (density.guide) {
        const float learned = density.guide.fraction();
        density.fraction = learned >= 0.f ? learned : settings_.guiding_fraction;
        // A region that learned to sample the BSDF alone skips the guide's lookups, except while
        // learning: its records still need the guide's density to weigh the fractions again.
        if (density.fraction == 0.f && !learns_guiding) density.guide = GuideDistribution();
    }
    if (density.guide) ++c.guided_vertices;
    return density;
}

// A continuation direction: from the guide with probability density.fraction, else from the BSDF, weighted
// by f cos over the mixture density. False: it sends nothing (below the surface, or a lobe that sends
// nothing there).
[[gnu::always_inline]] inline bool PathTracer::draw_direction(const SurfaceHit& s, const Bsdf& bsdf,
                                                              const ScatterDensity& density, Sampler& sampler,
                                                              PathCounters& c, Direction& d) const {
    const float u_lobe = sampler.uniform();
    float u1, u2;
    sampler.vertex(VertexPair::BsdfDirection, u1, u2);
    ++c.scattered;
    BsdfSample& bs = d.bs;
    if (density.guide && sampler.uniform() < density.fraction) {
        // A direction from the guide; its weight is f cos over the mixture density.
        ++c.guided_samples;
        bs.wi = density.sample_guide(u1, u2, d.pdf_guide);  // the copy's direction pair, either way
        const Color f = bsdf.eval(bs.wi, d.pdf_bsdf);
        bs.pdf = density.mixture(d.pdf_guide, d.pdf_bsdf);
        if (f.is_black() || !(bs.pdf > 0.f)) return false;  // not where the BSDF sends nothing
        bs.weight = f / bs.pdf;
        bs.transmitted = dot(bs.wi, s.ng) < 0.f;
        bs.diffuse = bsdf.has_diffuse();
        return true;
    }
    bs = bsdf.sample(u_lobe, u1, u2);
    if (!bs.valid()) return false;
    if (density.guide) {  // the same direction under the mixture density
        d.pdf_bsdf = bs.pdf;
        direction_to_square(bs.wi, d.square_u, d.square_v);
        d.on_square = true;
        d.pdf_guide = density.guide_pdf(bs.wi, d.square_u, d.square_v);
        const float pdf = density.mixture(d.pdf_guide, bs.pdf);
        bs.weight = bs.weight * (bs.pdf / pdf);
        bs.pdf = pdf;
    }
    return true;
}

// The ray a copy continues along from s in direction d, its weight divided by q_scaled.
[[gnu::always_inline]] inline PathTracer::Vertex PathTracer::continued(const Vertex& v, const SurfaceHit& s,
                                                                       const Direction& d,
                                                                       const ScatterDensity& density,
                                                                       float q_scaled) const {
    const BsdfSample& bs = d.bs;
    Vertex next;
    next.origin = offset_ray_origin(s.p, bs.transmitted ? -s.ng : s.ng, s.ray_epsilon);
    next.dir = bs.wi;
    next.depth = v.depth + 1;
    next.weight = v.weight * bs.weight / q_scaled;
    next.bsdf_pdf = bs.pdf;
    next.specular = bs.delta;
    next.prev_p = s.p;
    next.transparent_bounces = v.transparent_bounces;  // a path's count, as Cycles keeps it
    if (settings_.roulette == RouletteMode::Adrrs && settings_.guiding_adjoint)
        next.guide_incident = density.incident(d.pdf_guide, bs.wi);
    next.hidden_by = bs.transmitted ? kInstanceTransmissionHidden
                     : bs.diffuse   ? kInstanceDiffuseHidden
                                    : kInstanceGlossyHidden;
    return next;
}

// The cache point a decision or a training record at s needs (adrrs and ears modes; all-delta vertices
// have neither: they take classic roulette and are not recorded).
[[gnu::always_inline]] inline CachePoint PathTracer::cache_point(const Vertex& v, const SurfaceHit& s, const Bsdf& bsdf,
                                                                 const SampleContext& adj) const {
    CachePoint where;
    if (trains_cache(settings_.roulette) && (v.depth > 0 || adj.records) && !bsdf.all_delta())
        where = adj.cache->point(s.p, s.ng, -v.dir, !scene_.is_diffuse(*s.material));
    return where;
}

// The guide at the previous vertex saw light arriving from s: what of it is not s's own emission is what
// s reflects (< 0: no estimate).
[[gnu::always_inline]] inline float PathTracer::guide_reflected(const Vertex& v, const SurfaceHit& s) {
    return v.guide_incident > 0.f ? std::max(0.f, v.guide_incident - s.material->emission.mean()) : -1.f;
}

Color PathTracer::scatter(const Vertex& v, const SurfaceHit& s, const Bsdf& bsdf, float scale, Sampler& sampler,
                          PathCounters& c, SampleContext& adj) const {
    const Color weight = v.weight * scale;  // the path's weight, given that it scatters here
    Color out(0.f);
    LightSplit* const split = v.depth == 0 ? adj.light : nullptr;  // light passes split at the first hit
    if (split) bsdf.colours_by_kind(split->colour);

    const bool learns_guiding = adj.guide_records && bsdf.no_delta();
    const uint8_t side = adj.guide || adj.guide_records ? guiding_side(s.ng) : 0;  // only guiding needs it
    uint32_t leaf = 0;
    const ScatterDensity density = guide_density(s, bsdf, learns_guiding, side, c, adj, leaf);
    // Where records go: the looked-up guide's leaf when it is the learning one (it is, from the second
    // learning pass on).
    if (learns_guiding && adj.guide != adj.guide_learner) leaf = adj.guide_learner->leaf_of(s.p);

    // ---- Emitter sampling (delta lobes cannot be reached by it) ----
    if (scene_.has_lights() && bsdf.has_non_delta()) {
        Vec3 light_dir;
        const Color direct = next_event(s, bsdf, density, v.transparent_bounces, sampler, c, light_dir) * scale;
        const double e = double((v.weight * direct).mean());
        if (std::isfinite(e)) (v.depth == 0 ? c.direct_light : c.indirect_light) += e;
        out += direct;
        if (split && !direct.is_zero()) split_first_bounce(bsdf, light_dir, false, false, direct, Color(0.f), *split);
    }

    // ---- Continuation: roulette / splitting, then one BSDF sample per copy ----
    const CachePoint where = cache_point(v, s, bsdf, adj);
    const bool learned = trains_cache(settings_.roulette);
    const bool ears = settings_.roulette == RouletteMode::Ears;
    uint32_t copies = 1;
    const float q = continuation_factor(bsdf, learned ? &where : nullptr, guide_reflected(v, s), weight, v.depth,
                                        sampler, c, adj, copies);
    const float q_scaled = q / scale;  // what each copy's f cos / pdf is divided by
    // EARS learns per copy: its contribution and the rays it cast (a copy that sends nothing counts as
    // a zero that cost nothing). All-delta vertices never ask the cache, so they do not train it.
    const bool records_copies = ears && adj.records && !bsdf.all_delta();

    Color continuation(0.f);
    const uint64_t split_key = copies > 1 ? sampler.split_key() : 0;
    std::optional<Sampler> later;  // a copy after the first: its own stream (Sampler::later_copy)
    for (uint32_t i = 0; i < copies; ++i) {
        if (i > 0) later.emplace(sampler.later_copy(split_key, i));
        Sampler& draws = i == 0 ? sampler : *later;
        Direction d;
        if (!draw_direction(s, bsdf, density, draws, c, d)) {
            if (records_copies) adj.records->push_back({where, Color(0.f), 0.f});
            continue;
        }
        const BsdfSample& bs = d.bs;
        const Vertex next = continued(v, s, d, density, q_scaled);
        const uint64_t rays_before = c.rays;
        if (split) split->second_emitted = Color(0.f);
        const Color incident = radiance(next, draws, c, adj);
        continuation += bs.weight * incident;
        if (split) {
            // The second vertex's own emission came after one bounce, the rest of it after more.
            const Color direct = split->second_emitted;
            split_first_bounce(bsdf, bs.wi, bs.delta, bs.transmitted, bs.weight * direct / q_scaled,
                               bs.weight * (incident + direct * -1.f) / q_scaled, *split);
        }
        if (records_copies) adj.records->push_back({where, bs.weight * incident, float(c.rays - rays_before)});
        if (learns_guiding) {
            GuidingRecord r;
            r.leaf = leaf;
            r.side = side;
            // A negative lamp's light matters as much as a positive one's: its size is what guiding
            // follows. The splat is what the leaf's collecting tree adds.
            r.energy = bs.pdf > 0.f ? std::fabs(incident.mean()) * side_cosine(bs.wi, side) / bs.pdf : 0.f;
            float square_u = d.square_u, square_v = d.square_v;
            if (r.energy > 0.f && !d.on_square) direction_to_square(bs.wi, square_u, square_v);
            r.u = square_u;
            r.v = square_v;
            if (density.guide) {
                // f cos x radiance is the sample's contribution times its density; squared, over the
                // density it was drawn with.
                const float contribution = std::fabs(bs.weight.mean() * incident.mean()) * bs.pdf;
                r.moment = contribution * contribution / bs.pdf;
                r.guide_pdf = d.pdf_guide;
                r.bsdf_pdf = d.pdf_bsdf;
            }
            adj.guide_records->push_back(r);
        }
    }
    continuation = continuation / q_scaled;
    // Training (adrrs): what the continuation from s brought back towards the previous vertex, zeros
    // included.
    if (!ears && adj.records && !bsdf.all_delta()) adj.records->push_back({where, continuation});
    return out + continuation;
}

PrimaryHit PathTracer::first_surface(const CameraRay& ray, PathCounters& c) const {
    PrimaryHit out;
    if (!ray.valid) return out;
    RayHit hit;
    float tnear = ray.tnear;
    for (uint32_t passed = 0;; ++passed) {
        if (!intersect(ray.origin, ray.dir, tnear, ray.tfar, hit, c, kInstanceCameraHidden)) return out;
        // As the traced paths' data passes: the first surface at least half opaque (Cycles' threshold).
        if (passed < settings_.max_transparent_bounces && scene_.transparency(hit).mean() > kPassAlphaThreshold) {
            tnear = beyond(hit.t);
            continue;
        }
        const SurfaceHit s = scene_.surface(hit, ray.dir);
        out.hit = true;
        out.position = s.p;
        out.normal = s.ns;
        return out;
    }
}

PathSample PathTracer::trace(const CameraRay& camera_ray, Sampler& sampler, PathCounters& c, SampleContext& adj) const {
    ++c.paths;
    adj.tree_paths = 1;
    adj.escaped = 0.f;
    if (adj.primary) *adj.primary = PrimaryHit{};  // a sample may write none (scattering on a faint surface)
    adj.holdout = false;
    PathSample out;
    if (!camera_ray.valid) {  // the frame outside a fisheye's circle: opaque black, as Cycles leaves it
        if (adj.light) *adj.light = LightSplit{};
        out.alpha = 1.f;
        return out;
    }
    Vertex v;
    v.origin = camera_ray.origin;
    v.dir = camera_ray.dir;
    v.tnear = camera_ray.tnear;
    v.tfar = camera_ray.tfar;
    if (adj.light) *adj.light = LightSplit{};
    const Color L = radiance(v, sampler, c, adj);
    // Cycles' alpha: what of the camera ray's weight did not reach the background (through transparency).
    out.alpha = adj.holdout ? 0.f : settings_.transparent_background ? 1.f - adj.escaped : 1.f;
    if (!L.is_finite()) {
        ++c.nonfinite_samples;
        if (adj.light) *adj.light = LightSplit{};  // the discarded sample's parts go with it
        out.radiance = Color(0.f);
        return out;
    }
    out.radiance = L;
    return out;
}

// ---- Breadth first: a batch of camera samples, one vertex per step ----------------------------------
struct PathTracer::InFlight {
    Vertex v;
    Sampler sampler;
    uint32_t sample;  // index in the batch
};

struct PathTracer::PendingLight {
    LightSample light;
    ScatterDensity density;  // the vertex's, for the MIS weight once the light arrives
    Color weight;  // the path weight times the scattering scale: what the light's value is multiplied by
    uint32_t sample;
    uint32_t passed;  // transparent surfaces the path went through
    bool primary;  // the light leaves the primary hit: direct light in the statistics
};

void PathTracer::shade_in_batch(const InFlight& p, const RayHit& hit, bool found, PathCounters& c, SampleContext& adj,
                                Color& radiance, std::vector<InFlight>& next, std::vector<PendingLight>& lights) const {
    const Vertex& v = p.v;
    Sampler sampler = p.sampler;
    const Color lamps = lamps_before(v, found, hit);
    Color light;
    if (ends_without_surface(v, found, hit, lamps, c, adj, light)) {
        radiance += v.weight * light;
        return;
    }
    const SurfaceHit s = scene_.surface(hit, v.dir);
    const ShadingPoint point = scene_.shading_point(hit, s);
    const Arrival a = arrive(v, hit, s, point, lamps, sampler, c, adj);
    radiance += v.weight * a.light;
    if (!a.goes_on) return;
    std::optional<GraphInputs> graph_inputs;
    const Bsdf bsdf = surface_bsdf(v, s, point, a, graph_inputs, adj);
    Color through;
    float scale;
    if (passes(a, bsdf, sampler, through, scale)) {
        ++c.transparent_passes;
        next.push_back({passed_on(v, hit.t, through, a.mostly_opaque), sampler, p.sample});
        return;
    }
    if (bsdf.empty()) return;

    // As scatter(), with nothing recorded on the way back.
    const uint8_t side = adj.guide ? guiding_side(s.ng) : 0;
    uint32_t leaf = 0;
    const ScatterDensity density = guide_density(s, bsdf, false, side, c, adj, leaf);
    if (scene_.has_lights() && bsdf.has_non_delta()) {
        const LightSample l = sample_light(s, bsdf, sampler);
        if (l.traced) lights.push_back({l, density, v.weight * scale, p.sample, v.transparent_bounces, v.depth == 0});
    }
    const CachePoint where = cache_point(v, s, bsdf, adj);
    uint32_t copies = 1;
    const float q = continuation_factor(bsdf, trains_cache(settings_.roulette) ? &where : nullptr,
                                        guide_reflected(v, s), v.weight * scale, v.depth, sampler, c, adj, copies);
    const float q_scaled = q / scale;
    const uint64_t split_key = copies > 1 ? sampler.split_key() : 0;
    for (uint32_t i = 0; i < copies; ++i) {
        Sampler draws = i == 0 ? sampler : sampler.later_copy(split_key, i);
        Direction d;
        if (!draw_direction(s, bsdf, density, draws, c, d)) continue;
        next.push_back({continued(v, s, d, density, q_scaled), draws, p.sample});
    }
}

void PathTracer::trace_batch(BatchSample* samples, size_t count, PathCounters& c, const SampleContext& shared,
                             BatchResult* out) const {
    constexpr int kWidth = Accelerator::kPacketWidth;
    std::vector<SampleContext> context(count, shared);
    std::vector<Color> radiance(count, Color(0.f));
    std::vector<InFlight> paths, next;
    std::vector<PendingLight> lights;
    paths.reserve(count);
    for (size_t k = 0; k < count; ++k) {
        ++c.paths;
        out[k] = BatchResult{};
        SampleContext& adj = context[k];
        adj.pixel = samples[k].pixel;
        adj.tree_paths = 1;
        adj.escaped = 0.f;
        adj.holdout = false;
        adj.primary = shared.primary ? &out[k].primary : nullptr;
        adj.decisions = shared.decisions ? &out[k].decisions : nullptr;
        const CameraRay& ray = samples[k].ray;
        if (!ray.valid) continue;  // the frame outside a fisheye's circle: opaque black (below)
        Vertex v;
        v.origin = ray.origin;
        v.dir = ray.dir;
        v.tnear = ray.tnear;
        v.tfar = ray.tfar;
        paths.push_back({v, samples[k].sampler, uint32_t(k)});
    }

    const Accelerator& accel = scene_.accel();
    const bool shadow_packets = !(scene_.any_instance_flags() & kInstanceShadowHidden) && !scene_.transparent();
    std::vector<RayHit> hits;
    std::vector<uint8_t> found;
    while (!paths.empty()) {
        // ---- Every path's next ray: in packets, but one at a time where an instance hides from it ----
        const size_t n = paths.size();
        hits.resize(n);  // every entry is written below (a miss's hit is never read)
        found.resize(n);
        Accelerator::Query q[kWidth];
        size_t lane_path[kWidth];
        int lanes = 0;
        auto trace_lanes = [&] {
            RayHit h[kWidth];
            bool f[kWidth];
            accel.intersect_packet(q, lanes, h, f);
            for (int j = 0; j < lanes; ++j) {
                hits[lane_path[j]] = h[j];
                found[lane_path[j]] = f[j];
            }
            c.rays += uint64_t(lanes);
            lanes = 0;
        };
        for (size_t i = 0; i < n; ++i) {
            const Vertex& v = paths[i].v;
            if (scene_.any_instance_flags() & v.hidden_by) {
                found[i] = intersect(v.origin, v.dir, v.tnear, v.tfar, hits[i], c, v.hidden_by);
                continue;
            }
            if (recorder_) recorder_->record(v.origin, v.dir, v.tnear, v.tfar, false);
            q[lanes] = {v.origin, v.dir, v.tnear, v.tfar};
            lane_path[lanes++] = i;
            if (lanes == kWidth) trace_lanes();
        }
        if (lanes > 0) trace_lanes();
        // ---- Shading: light that arrived, light samples and the continuations for the next step ----
        next.clear();
        lights.clear();
        for (size_t i = 0; i < n; ++i) {
            const uint32_t k = paths[i].sample;
            shade_in_batch(paths[i], hits[i], found[i] != 0, c, context[k], radiance[k], next, lights);
        }
        // ---- The light samples' shadow rays ----
        const size_t m = lights.size();
        for (size_t i = 0; i < m;) {
            const int group = shadow_packets ? int(std::min<size_t>(kWidth, m - i)) : 1;
            Color through[kWidth];
            if (shadow_packets) {
                Accelerator::Query shadow[kWidth];
                bool blocked[kWidth];
                for (int j = 0; j < group; ++j) {
                    const LightSample& l = lights[i + j].light;
                    shadow[j] = {l.origin, l.dir, 0.f, l.tfar};
                    if (recorder_) recorder_->record(l.origin, l.dir, 0.f, l.tfar, true);
                }
                accel.occluded_packet(shadow, group, blocked);
                for (int j = 0; j < group; ++j) through[j] = blocked[j] ? Color(0.f) : Color(1.f);
                c.rays += uint64_t(group);
                c.shadow_rays += uint64_t(group);
            } else {
                const PendingLight& p = lights[i];
                through[0] = transmittance(p.light.origin, p.light.dir, 0.f, p.light.tfar, p.passed, c);
            }
            for (int j = 0; j < group; ++j) {
                const PendingLight& p = lights[i + j];
                const Color direct = through[j].is_black() ? Color(0.f) : arrived(p.light, through[j], p.density);
                const Color weighted = p.weight * direct;
                const double e = double(weighted.mean());
                if (std::isfinite(e)) (p.primary ? c.direct_light : c.indirect_light) += e;
                radiance[p.sample] += weighted;
            }
            i += size_t(group);
        }
        std::swap(paths, next);
    }

    for (size_t k = 0; k < count; ++k) {
        const SampleContext& adj = context[k];
        BatchResult& r = out[k];
        r.tree_paths = adj.tree_paths;
        PathSample& ps = r.sample;
        if (!samples[k].ray.valid) {
            ps.alpha = 1.f;
            continue;
        }
        // Cycles' alpha: what of the camera ray's weight did not reach the background (through transparency).
        ps.alpha = adj.holdout ? 0.f : settings_.transparent_background ? 1.f - adj.escaped : 1.f;
        if (!radiance[k].is_finite()) {
            ++c.nonfinite_samples;
            continue;
        }
        ps.radiance = radiance[k];
    }
}

}  // namespace adrrs
