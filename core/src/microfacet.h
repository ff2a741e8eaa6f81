// GGX (Trowbridge-Reitz) microfacet distribution in a local frame with the normal at +z, and the Fresnel
// terms the lobes in bsdf.h use. Isotropic with one alpha; anisotropic with alpha_x along the frame's x
// axis and alpha_y along y (the lobe's tangent frame: bsdf.h rotates into it).
//
// Shadowing is Smith's height-correlated G2 = 1 / (1 + Lambda(wo) + Lambda(wi)); sampling draws visible
// normals (Heitz 2018, "Sampling the GGX Distribution of Visible Normals"), so the reflection weight is
// F * G2 / G1(wo) and never exceeds F. alpha = roughness^2, as in Blender.
#pragma once

#include "math.h"

namespace adrrs {

// Below this alpha a lobe is treated as perfectly smooth (a delta lobe): the GGX density would be too
// peaked for float arithmetic and for next-event estimation to ever hit it.
constexpr float kDeltaAlpha = 1e-4f;

inline float ggx_D(float cos_m, float alpha) {
    if (cos_m <= 0.f) return 0.f;
    const float a2 = alpha * alpha;
    const float d = cos_m * cos_m * (a2 - 1.f) + 1.f;
    return a2 / (kPi * d * d);
}

inline float ggx_lambda(float cos_theta, float alpha) {
    const float c2 = cos_theta * cos_theta;
    if (!(c2 > 0.f)) return kInfinity;
    const float tan2 = std::max(0.f, 1.f - c2) / c2;
    return 0.5f * (std::sqrt(1.f + alpha * alpha * tan2) - 1.f);
}

inline float ggx_G1(float cos_theta, float alpha) { return 1.f / (1.f + ggx_lambda(cos_theta, alpha)); }
inline float ggx_G2(float cos_o, float cos_i, float alpha) {
    return 1.f / (1.f + ggx_lambda(cos_o, alpha) + ggx_lambda(cos_i, alpha));
}

// Anisotropic: D(m) = 1 / (pi ax ay ((mx/ax)^2 + (my/ay)^2 + mz^2)^2), and Lambda with the projected
// roughness alpha(w)^2 tan^2 = ((ax wx)^2 + (ay wy)^2) / wz^2. With ax = ay they are the isotropic forms.
inline float ggx_D(Vec3 m, float ax, float ay) {
    if (m.z <= 0.f) return 0.f;
    const float x = m.x / ax, y = m.y / ay;
    const float d = x * x + y * y + m.z * m.z;
    return 1.f / (kPi * ax * ay * d * d);
}

inline float ggx_lambda(Vec3 w, float ax, float ay) {
    const float c2 = w.z * w.z;
    if (!(c2 > 0.f)) return kInfinity;
    const float x = ax * w.x, y = ay * w.y;
    return 0.5f * (std::sqrt(1.f + (x * x + y * y) / c2) - 1.f);
}

inline float ggx_G1(Vec3 w, float ax, float ay) { return 1.f / (1.f + ggx_lambda(w, ax, ay)); }

// Beckmann's distribution (Blender's Beckmann, Glossy and Glass BSDFs), anisotropic as GGX above:
// D(m) = exp(-((mx/ax)^2 + (my/ay)^2) / mz^2) / (pi ax ay mz^4). Its Smith Lambda has no closed form; this
// is Walter et al. 2007's rational fit in a = 1 / (alpha tan), 0 from a = 1.6 on (Cycles' too). Lobes with
// it sample D(m) cos(theta_m) (beckmann_sample_normal), not visible normals.
inline float beckmann_D(Vec3 m, float ax, float ay) {
    if (m.z <= 0.f) return 0.f;
    const float x = m.x / ax, y = m.y / ay, z2 = m.z * m.z;
    return std::exp(-(x * x + y * y) / z2) / (kPi * ax * ay * z2 * z2);
}
inline float beckmann_lambda(Vec3 w, float ax, float ay) {
    const float z2 = w.z * w.z;
    if (!(z2 > 0.f)) return kInfinity;
    const float alpha2_tan2 = ((ax * w.x) * (ax * w.x) + (ay * w.y) * (ay * w.y)) / z2;
    if (alpha2_tan2 < 0.39f) return 0.f;  // a >= 1.6 (and exactly 0 head-on)
    const float a = 1.f / std::sqrt(alpha2_tan2);
    return ((0.396f * a - 1.259f) * a + 1.f) / ((2.181f * a + 3.535f) * a);
}

// A normal with density D(m) cos(theta_m): Beckmann's slopes (-mx / mz, -my / mz) are Gaussian with
// variances ax^2 / 2 and ay^2 / 2, drawn here by Box-Muller's radius and angle.
inline Vec3 beckmann_sample_normal(float ax, float ay, float u1, float u2) {
    const float r = std::sqrt(-std::log(1.f - u1)), phi = 2.f * kPi * u2;
    return normalize(Vec3(-ax * r * std::cos(phi), -ay * r * std::sin(phi), 1.f));
}

// Density of visible normals m seen from wo (wo.z > 0): G1(wo) max(0, wo.m) D(m) / wo.z.
inline float ggx_visible_D(Vec3 wo, Vec3 m, float alpha) {
    const float om = dot(wo, m);
    if (om <= 0.f || wo.z <= 0.f) return 0.f;
    return ggx_G1(wo.z, alpha) * om * ggx_D(m.z, alpha) / wo.z;
}
inline float ggx_visible_D(Vec3 wo, Vec3 m, float ax, float ay) {
    const float om = dot(wo, m);
    if (om <= 0.f || wo.z <= 0.f) return 0.f;
    return ggx_G1(wo, ax, ay) * om * ggx_D(m, ax, ay) / wo.z;
}

// A visible normal for wo (wo.z > 0) from two uniform numbers: stretch wo into the alpha = 1 configuration,
// pick a point on the projected hemisphere (a disk whose far half is squashed by the view angle), lift it
// onto the hemisphere, and unstretch.
inline Vec3 ggx_sample_visible_normal(Vec3 wo, float ax, float ay, float u1, float u2) {
    const Vec3 v = normalize(Vec3(ax * wo.x, ay * wo.y, wo.z));
    const float len2 = v.x * v.x + v.y * v.y;
    const Vec3 t1 = len2 > 0.f ? Vec3(-v.y, v.x, 0.f) / std::sqrt(len2) : Vec3(1.f, 0.f, 0.f);
    const Vec3 t2 = cross(v, t1);
    const float r = std::sqrt(u1), phi = 2.f * kPi * u2;
    const float p1 = r * std::cos(phi);
    const float s = 0.5f * (1.f + v.z);
    const float p2 = (1.f - s) * std::sqrt(std::max(0.f, 1.f - p1 * p1)) + s * r * std::sin(phi);
    const Vec3 h = t1 * p1 + t2 * p2 + v * std::sqrt(std::max(0.f, 1.f - p1 * p1 - p2 * p2));
    return normalize(Vec3(ax * h.x, ay * h.y, std::max(1e-7f, h.z)));
}
inline Vec3 ggx_sample_visible_normal(Vec3 wo, float alpha, float u1, float u2) {
    return ggx_sample_visible_normal(wo, alpha, alpha, u1, u2);
}

// Unpolarised Fresnel reflectance of a dielectric boundary; cos_i > 0 on the incident side, eta = index on
// the far side / index on the incident side. Total internal reflection gives 1.
inline float fresnel_dielectric(float cos_i, float eta) {
    cos_i = std::min(1.f, std::fabs(cos_i));
    const float sin2_t = (1.f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.f) return 1.f;
    const float cos_t = std::sqrt(1.f - sin2_t);
    const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

// Refracts wo (pointing away from the surface, on the side m points to) through a boundary with normal m;
// eta as in fresnel_dielectric. False on total internal reflection.
inline bool refract(Vec3 wo, Vec3 m, float eta, Vec3& wi) {
    const float cos_o = dot(wo, m);
    const float sin2_t = std::max(0.f, 1.f - cos_o * cos_o) / (eta * eta);
    if (sin2_t >= 1.f) return false;
    const float cos_t = std::sqrt(1.f - sin2_t);
    wi = -wo / eta + m * (cos_o / eta - cos_t);
    return true;
}

inline Vec3 reflect(Vec3 wo, Vec3 m) { return m * (2.f * dot(wo, m)) - wo; }

// Schlick's approximation with the "F82 tint" correction of Hoffman (2023), the metal Fresnel of
// Blender 4's Principled BSDF: F(mu) = Schlick(mu) - a mu (1 - mu)^6, with a chosen so that F at
// mu = 1/7 (about 82 degrees) equals tint times Schlick's value there.
inline Color fresnel_f82(float mu, Color f0, Color tint) {
    mu = std::clamp(mu, 0.f, 1.f);
    auto channel = [&](float r0, float t) {
        constexpr float mu_bar = 1.f / 7.f;
        const float s_bar = r0 + (1.f - r0) * std::pow(1.f - mu_bar, 5.f);
        const float a = s_bar * (1.f - t) / (mu_bar * std::pow(1.f - mu_bar, 6.f));
        const float s = r0 + (1.f - r0) * std::pow(1.f - mu, 5.f);
        return std::clamp(s - a * mu * std::pow(1.f - mu, 6.f), 0.f, 1.f);
    };
    return {channel(f0.r, tint.r), channel(f0.g, tint.g), channel(f0.b, tint.b)};
}

}  // namespace adrrs
