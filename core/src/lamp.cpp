#include "lamp.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sampling.h"

namespace adrrs {

namespace {

bool finite_color(Color c) { return std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b); }

// Uniform direction in the cone of directions within acos(cos_max) of +z; pdf 1 / (2 pi (1 - cos_max)).
Vec3 sample_uniform_cone(float u1, float u2, float cos_max) {
    const float cos_t = 1.f - u1 * (1.f - cos_max);
    const float sin_t = std::sqrt(std::max(0.f, 1.f - cos_t * cos_t));
    const float phi = 2.f * kPi * u2;
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

// Concentric mapping of the unit square onto the unit disk (area preserving).
void sample_concentric_disk(float u1, float u2, float& x, float& y) {
    const float a = 2.f * u1 - 1.f, b = 2.f * u2 - 1.f;
    if (a == 0.f && b == 0.f) {
        x = y = 0.f;
        return;
    }
    float r, phi;
    if (a * a > b * b) {
        r = a;
        phi = (kPi / 4.f) * (b / a);
    } else {
        r = b;
        phi = (kPi / 2.f) - (kPi / 4.f) * (a / b);
    }
    x = r * std::cos(phi);
    y = r * std::sin(phi);
}

float smoothstep01(float t) { return t * t * (3.f - 2.f * t); }

// The spot cone's mask for light leaving the lamp point q towards x.
float spot_mask(const Lamp& l, Vec3 q, Vec3 x) {
    const Vec3 d = x - q;
    Vec3 local{dot(l.spot_frame[0], d), dot(l.spot_frame[1], d), dot(l.spot_frame[2], d)};
    const float len = length(local);
    if (!(len > 0.f)) return 0.f;
    const float cos_t = -local.z / len;
    if (!(cos_t > l.spot_cos_half)) return 0.f;
    float mask = 1.f;
    if (l.spot_smooth > 0.f) mask = smoothstep01(std::min(1.f, (cos_t - l.spot_cos_half) / l.spot_smooth));
    return l.spot_cosine ? mask * cos_t : mask;
}

// Blender's Spread: emission at angle theta off the normal is scaled by
// max(0, (tan(s/2) - tan theta) / (tan(s/2) - s/2)); 1 for s >= pi.
float spread_factor(float spread, float cos_theta) {
    if (spread >= kPi) return 1.f;
    const float half = 0.5f * spread;
    const float tan_half = std::tan(half);
    const float sin_t = std::sqrt(std::max(0.f, 1.f - cos_theta * cos_theta));
    const float tan_t = sin_t / cos_theta;
    return std::max(0.f, (tan_half - tan_t) / (tan_half - half));
}

// Distance along unit wi from x (outside or inside) to the sphere (c, r); the nearer exit/entry.
float sphere_distance(Vec3 x, Vec3 wi, Vec3 c, float r, bool inside) {
    const Vec3 oc = x - c;
    const float b = dot(oc, wi);
    const float disc = b * b - (dot(oc, oc) - r * r);
    if (disc < 0.f) return -b;  // grazing: the tangent point
    const float s = std::sqrt(disc);
    return inside ? -b + s : std::max(0.f, -b - s);
}

LampSample sample_point(const Lamp& l, Vec3 x, Vec3 n, float u1, float u2) {
    LampSample out;
    const Vec3 to_centre = l.position - x;
    const float d2 = dot(to_centre, to_centre);
    if (!(d2 > 0.f)) return out;
    const float d = std::sqrt(d2);
    Vec3 q;  // the sampled light point
    if (l.radius <= 0.f) {
        q = l.position;
        out.wi = to_centre / d;
        out.distance = d;
        out.value = l.intensity / d2;
        out.pdf = kInfinity;
    } else if (!l.sphere) {
        // A disk of the lamp's radius facing x, sampled uniformly by area.
        const Frame f(to_centre / (-d));  // normal towards x
        float dx, dy;
        sample_concentric_disk(u1, u2, dx, dy);
        q = l.position + (f.s * dx + f.t * dy) * l.radius;
        const Vec3 to_q = q - x;
        const float dist2 = dot(to_q, to_q);
        if (!(dist2 > 0.f)) return out;
        out.distance = std::sqrt(dist2);
        out.wi = to_q / out.distance;
        const float cos_l = -dot(f.n, out.wi);
        if (!(cos_l > 0.f)) return out;
        const float area = kPi * l.radius * l.radius;
        out.pdf = dist2 / (cos_l * area);
        out.value = (l.intensity / area) / out.pdf;
    } else {
        const float radiance_scale = 1.f / (kPi * l.radius * l.radius);
        if (d > l.radius) {
            // Uniform over the cone the sphere subtends.
            const float sin_max = l.radius / d;
            const float cos_max = std::sqrt(std::max(0.f, 1.f - sin_max * sin_max));
            const Frame f(to_centre / d);
            out.wi = normalize(f.to_world(sample_uniform_cone(u1, u2, cos_max)));
            out.pdf = 1.f / (2.f * kPi * (1.f - cos_max));
            out.distance = sphere_distance(x, out.wi, l.position, l.radius, false);
        } else {
            // Inside the sphere light arrives from everywhere: cosine-sample the hemisphere about n.
            const Frame f(n);
            out.wi = f.to_world(sample_cosine_hemisphere(u1, u2));
            out.pdf = cosine_hemisphere_pdf(dot(out.wi, n));
            if (!(out.pdf > 0.f)) return out;
            out.distance = sphere_distance(x, out.wi, l.position, l.radius, true);
        }
        q = x + out.wi * out.distance;
        out.value = l.intensity * (radiance_scale / out.pdf);
    }
    if (l.spot) out.value *= spot_mask(l, q, x);
    return out;
}

LampSample sample_sun(const Lamp& l, float u1, float u2) {
    LampSample out;
    out.distance = kInfinity;
    if (l.half_angle <= 0.f) {
        out.wi = l.direction;
        out.value = l.irradiance;
        out.pdf = kInfinity;
        return out;
    }
    const Frame f(l.direction);
    if (l.tangent_disk) {
        float dx, dy;
        sample_concentric_disk(u1, u2, dx, dy);
        const float t = std::tan(l.half_angle);
        const Vec3 w = f.to_world(Vec3(dx * t, dy * t, 1.f));
        out.wi = normalize(w);
        const float cos_t = dot(out.wi, l.direction);
        out.pdf = 1.f / (kPi * t * t * cos_t * cos_t * cos_t);
        out.value = l.irradiance;
        return out;
    }
    const float cos_max = std::cos(l.half_angle);
    out.wi = normalize(f.to_world(sample_uniform_cone(u1, u2, cos_max)));
    out.pdf = 1.f / (2.f * kPi * (1.f - cos_max));
    out.value = l.radiance / out.pdf;
    return out;
}

LampSample sample_area(const Lamp& l, Vec3 x, float u1, float u2) {
    LampSample out;
    float a, b;
    if (l.ellipse) {
        sample_concentric_disk(u1, u2, a, b);
    } else {
        a = 2.f * u1 - 1.f;
        b = 2.f * u2 - 1.f;
    }
    const Vec3 q = l.position + l.axis_u * a + l.axis_v * b;
    const Vec3 to_q = q - x;
    const float dist2 = dot(to_q, to_q);
    if (!(dist2 > 0.f)) return out;
    out.distance = std::sqrt(dist2);
    out.wi = to_q / out.distance;
    const float cos_l = -dot(l.direction, out.wi);  // one-sided: emits towards `direction`
    if (!(cos_l > 0.f)) return out;
    out.pdf = dist2 / (cos_l * l.area());
    out.value = l.radiance * (spread_factor(l.spread, cos_l) / out.pdf);
    return out;
}

bool hit_point(const Lamp& l, Vec3 x, Vec3 dir, float tmax, LampHit& h) {
    if (l.radius <= 0.f) return false;
    const Vec3 to_centre = l.position - x;
    const float d = length(to_centre);
    if (!(d > 0.f)) return false;
    Vec3 q;
    if (!l.sphere) {
        const Vec3 normal = to_centre / (-d);  // the disk faces x
        const float denom = dot(dir, normal);
        if (!(denom < 0.f)) return false;
        const float t = dot(l.position - x, normal) / denom;
        if (!(t > 0.f) || !(t < tmax)) return false;
        q = x + dir * t;
        const Vec3 r = q - l.position;
        if (dot(r, r) > l.radius * l.radius) return false;
        const float area = kPi * l.radius * l.radius;
        h.distance = t;
        h.pdf = t * t / (-denom * area);
        h.radiance = l.intensity / area;
    } else {
        if (d <= l.radius) return false;  // inside: NEE only
        const float b = dot(to_centre, dir);
        const float disc = b * b - (d * d - l.radius * l.radius);
        if (disc < 0.f) return false;
        const float t = b - std::sqrt(disc);
        if (!(t > 0.f) || !(t < tmax)) return false;
        q = x + dir * t;
        const float sin_max = l.radius / d;
        const float cos_max = std::sqrt(std::max(0.f, 1.f - sin_max * sin_max));
        h.distance = t;
        h.pdf = 1.f / (2.f * kPi * (1.f - cos_max));
        h.radiance = l.intensity / (kPi * l.radius * l.radius);
    }
    if (l.spot) h.radiance *= spot_mask(l, q, x);
    return !h.radiance.is_zero();
}

bool hit_sun(const Lamp& l, Vec3 dir, float tmax, LampHit& h) {
    if (l.half_angle <= 0.f || std::isfinite(tmax)) return false;  // only rays that leave the scene
    const float cos_t = dot(dir, l.direction);
    h.distance = kInfinity;
    if (l.tangent_disk) {
        const float t = std::tan(l.half_angle);
        if (!(cos_t > 0.f)) return false;
        const float tan2 = std::max(0.f, 1.f - cos_t * cos_t) / (cos_t * cos_t);
        if (tan2 > t * t) return false;
        h.pdf = 1.f / (kPi * t * t * cos_t * cos_t * cos_t);
        h.radiance = l.irradiance * h.pdf;  // each direction brings the full irradiance (3.x convention)
    } else {
        const float cos_max = std::cos(l.half_angle);
        if (!(cos_t >= cos_max)) return false;
        h.pdf = 1.f / (2.f * kPi * (1.f - cos_max));
        h.radiance = l.radiance;
    }
    return !h.radiance.is_zero();
}

bool hit_area(const Lamp& l, Vec3 x, Vec3 dir, float tmax, LampHit& h) {
    const float denom = dot(dir, l.direction);
    if (!(denom < 0.f)) return false;  // one-sided: seen only from the side it emits to
    const float t = dot(l.position - x, l.direction) / denom;
    if (!(t > 0.f) || !(t < tmax)) return false;
    const Vec3 r = x + dir * t - l.position;
    // Coordinates in the (axis_u, axis_v) frame; the axes are orthogonal half extents.
    const float a = dot(r, l.axis_u) / dot(l.axis_u, l.axis_u), b = dot(r, l.axis_v) / dot(l.axis_v, l.axis_v);
    if (l.ellipse ? a * a + b * b > 1.f : (std::fabs(a) > 1.f || std::fabs(b) > 1.f)) return false;
    const float cos_l = -denom;
    h.distance = t;
    h.pdf = t * t / (cos_l * l.area());
    h.radiance = l.radiance * spread_factor(l.spread, cos_l);
    return !h.radiance.is_zero();
}

}  // namespace

bool lamp_has_area(const Lamp& l) {
    switch (l.kind) {
        case LampKind::Point:
            return l.radius > 0.f;
        case LampKind::Sun:
            return l.half_angle > 0.f;
        case LampKind::Area:
            return true;
    }
    return false;
}

bool lamp_hit(const Lamp& lamp, Vec3 x, Vec3 dir, float tmax, LampHit& hit) {
    switch (lamp.kind) {
        case LampKind::Point:
            return hit_point(lamp, x, dir, tmax, hit);
        case LampKind::Sun:
            return hit_sun(lamp, dir, tmax, hit);
        case LampKind::Area:
            return hit_area(lamp, x, dir, tmax, hit);
    }
    return false;
}

float Lamp::area() const {
    const float a = 4.f * length(cross(axis_u, axis_v));
    return ellipse ? a * (kPi / 4.f) : a;
}

float Lamp::power(float scene_radius) const {
    switch (kind) {
        case LampKind::Point: {
            const float cone = spot ? std::max(0.01f, 0.5f * (1.f - spot_cos_half)) : 1.f;
            return 4.f * kPi * intensity.mean_magnitude() * cone;
        }
        case LampKind::Sun: {
            const float e = half_angle > 0.f && !tangent_disk
                                ? radiance.mean_magnitude() * kPi * std::sin(half_angle) * std::sin(half_angle)
                                : irradiance.mean_magnitude();
            return e * kPi * scene_radius * scene_radius;
        }
        case LampKind::Area:
            return kPi * area() * radiance.mean_magnitude();
    }
    return 0.f;
}

void Lamp::validate() const {
    auto fail = [](const std::string& what) { throw std::invalid_argument("lamp: " + what); };
    for (Color c : {intensity, irradiance, radiance})
        if (!finite_color(c)) fail("colours must be finite");  // negative: subtracts light, as in Cycles
    for (Vec3 v : {position, direction, axis_u, axis_v, spot_frame[0], spot_frame[1], spot_frame[2]})
        if (!is_finite(v)) fail("positions and directions must be finite");
    if (!(radius >= 0.f) || !std::isfinite(radius)) fail("radius must be finite and >= 0");
    if (!(half_angle >= 0.f && half_angle < 0.5f * kPi)) fail("sun half_angle must be in [0, pi/2)");
    if (!(spread > 0.f)) fail("spread must be positive");
    if (kind != LampKind::Point && std::fabs(length(direction) - 1.f) > 1e-3f) fail("direction must be a unit vector");
    if (kind == LampKind::Area && !(area() > 0.f)) fail("area lamps need a non-zero size");
    if (!(spot_smooth >= 0.f) || !(spot_cos_half >= -1.f && spot_cos_half <= 1.f)) fail("bad spot cone");
}

LampSample sample_lamp(const Lamp& lamp, Vec3 x, Vec3 n, float u1, float u2) {
    switch (lamp.kind) {
        case LampKind::Point:
            return sample_point(lamp, x, n, u1, u2);
        case LampKind::Sun:
            return sample_sun(lamp, u1, u2);
        case LampKind::Area:
            return sample_area(lamp, x, u1, u2);
    }
    return {};
}

}  // namespace adrrs
