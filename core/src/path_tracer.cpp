#include "path_tracer.h"

#include "ray_offset.h"
#include "sampling.h"

namespace adrrs {

bool PathTracer::intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& hit, PathCounters& c) const {
    ++c.rays;
    if (recorder_) recorder_->record(o, d, tnear, tfar, false);
    return scene_.accel().intersect(o, d, tnear, tfar, hit);
}

bool PathTracer::occluded(Vec3 o, Vec3 d, float tnear, float tfar, PathCounters& c) const {
    ++c.rays;
    ++c.shadow_rays;
    if (recorder_) recorder_->record(o, d, tnear, tfar, true);
    return scene_.accel().occluded(o, d, tnear, tfar);
}

// ---- Next-event estimation: one emitter point, weighted against BSDF sampling -----------------------
Color PathTracer::next_event(const SurfaceHit& s, Color beta, Rng& rng, PathCounters& c) const {
    float pmf = 0.f;
    const float u_pick = rng.uniform();
    const float u1 = rng.uniform(), u2 = rng.uniform();
    const Emitter& e = scene_.emitters()[scene_.emitter_distribution().sample(u_pick, pmf)];
    float b1, b2;
    sample_uniform_triangle(u1, u2, b1, b2);
    const Vec3 pl = e.p0 + e.e1 * b1 + e.e2 * b2;

    const Vec3 to_light = pl - s.p;
    const float dist2 = dot(to_light, to_light);
    if (!(dist2 > 0.f)) return Color(0.f);
    const Vec3 wi = to_light / std::sqrt(dist2);
    const float cos_surface = dot(s.ns, wi);
    const float cos_light = std::fabs(dot(e.normal, wi));
    // A reflective surface cannot be lit through its own geometric back side.
    if (cos_surface <= 0.f || dot(s.ng, wi) <= 0.f || cos_light <= 0.f) return Color(0.f);

    const float pdf_light = scene_.light_pdf(e.radiance, dist2, cos_light);
    const float pdf_bsdf = cosine_hemisphere_pdf(cos_surface);
    const Color f = s.material->albedo * (kInvPi * cos_surface);
    const Color contribution = beta * f * e.radiance * (power_heuristic(pdf_light, pdf_bsdf) / pdf_light);
    if (contribution.is_black()) return Color(0.f);

    // Offset both ends off their surfaces; the segment [origin, target] then excludes both triangles.
    const Vec3 origin = offset_ray_origin(s.p, s.ng, s.ray_epsilon);
    const Vec3 target = offset_ray_origin(pl, dot(e.normal, wi) < 0.f ? e.normal : -e.normal, e.ray_epsilon);
    if (occluded(origin, target - origin, 0.f, 1.f, c)) return Color(0.f);
    return contribution;
}

PathSample PathTracer::trace(const CameraRay& camera_ray, Rng& rng, PathCounters& c) const {
    ++c.paths;
    PathSample out;
    Color L(0.f), beta(1.f);
    Vec3 origin = camera_ray.origin, dir = camera_ray.dir;
    float tnear = camera_ray.tnear, tfar = camera_ray.tfar;
    float prev_bsdf_pdf = 0.f;
    Vec3 prev_p;  // previous scattering point (not the offset ray origin: MIS needs NEE's exact geometry)

    for (uint32_t depth = 0;; ++depth) {
        RayHit hit;
        if (!intersect(origin, dir, tnear, tfar, hit, c)) {
            // The constant background is reached by BSDF sampling only (cosine sampling is already ideal
            // for it on diffuse surfaces), so its MIS weight is 1.
            if (depth > 0 || !settings_.transparent_background) L += beta * scene_.background();
            if (depth == 0 && !settings_.transparent_background) out.alpha = 1.f;
            break;
        }
        if (depth == 0) out.alpha = 1.f;
        const SurfaceHit s = scene_.surface(hit, dir);
        const Material& m = *s.material;

        // ---- Emission ----
        if (m.emits()) {
            float w = 1.f;
            if (depth > 0) {
                const Vec3 seg = s.p - prev_p;
                const float cos_light = -dot(s.ng, dir);
                w = power_heuristic(prev_bsdf_pdf, scene_.light_pdf(m.emission, dot(seg, seg), cos_light));
            }
            L += beta * m.emission * w;
        }
        if (depth >= settings_.max_depth || !m.reflects()) break;

        // ---- Emitter sampling ----
        if (scene_.has_lights()) L += next_event(s, beta, rng, c);

        // ---- BSDF sampling (Lambertian: f*cos/pdf = albedo) ----
        const float u1 = rng.uniform(), u2 = rng.uniform();
        const Vec3 local = sample_cosine_hemisphere(u1, u2);
        const Vec3 wi = Frame(s.ns).to_world(local);
        if (local.z <= 0.f || dot(wi, s.ng) <= 0.f) break;  // below the geometric surface: no reflection
        beta *= m.albedo;
        prev_bsdf_pdf = cosine_hemisphere_pdf(local.z);

        // ---- Russian roulette ----
        if (settings_.roulette == RouletteMode::Classic && depth + 1 >= settings_.rr_min_depth) {
            const float q = std::min(1.f, beta.max_component());
            if (!(rng.uniform() < q)) break;
            beta = beta / q;
        }

        prev_p = s.p;
        origin = offset_ray_origin(s.p, s.ng, s.ray_epsilon);
        dir = wi;
        tnear = 0.f;
        tfar = kInfinity;
    }

    if (!L.is_finite() || !std::isfinite(out.alpha)) {
        ++c.nonfinite_samples;
        out.radiance = Color(0.f);
        return out;
    }
    out.radiance = L;
    return out;
}

}  // namespace adrrs
