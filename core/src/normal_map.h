// Normal and bump maps: the shading normal a tangent-space texel gives, the one a height field's gradient
// gives, and the bend that keeps a shading normal usable where it tilts away from the view (as Blender's
// Normal Map and Bump nodes and Cycles do it).
#pragma once

#include <algorithm>
#include <cmath>

#include "math.h"

namespace adrrs {

// The unnormalised normal of texel t in the frame (T, B = sign N x T, N): (2t - 1) . (T, B, N).
inline Vec3 tangent_space_normal(Vec3 normal, Vec3 tangent, float sign, Color texel) {
    const Vec3 bitangent = cross(normal, tangent) * (sign < 0.f ? -1.f : 1.f);
    return tangent * (2.f * texel.r - 1.f) + bitangent * (2.f * texel.g - 1.f) + normal * (2.f * texel.b - 1.f);
}

// The surface's derivatives along its texture coordinates, dP/du and dP/dv, from a triangle's corners and
// their UVs; false where the UVs are degenerate (no gradient to take).
inline bool position_derivatives(Vec3 p0, Vec3 p1, Vec3 p2, const float* uv, Vec3& dpdu, Vec3& dpdv) {
    const float du1 = uv[2] - uv[0], dv1 = uv[3] - uv[1], du2 = uv[4] - uv[0], dv2 = uv[5] - uv[1];
    const float det = du1 * dv2 - dv1 * du2;
    if (!(std::fabs(det) > 0.f)) return false;
    const Vec3 e1 = p1 - p0, e2 = p2 - p0;
    dpdu = (e1 * dv2 - e2 * dv1) / det;
    dpdv = (e2 * du1 - e1 * du2) / det;
    return std::isfinite(length(dpdu)) && std::isfinite(length(dpdv));
}

// Blender's Bump node for a height h with derivatives (h_u, h_v) along the texture coordinates: its
// surface gradient, projected along n, is (h_u (dP/dv x n) + h_v (n x dP/du)) / (dP/du . (dP/dv x n)) (the
// same for any two tangent directions in place of dP/du, dP/dv: Cycles uses the pixel footprint's), and
// the normal normalize(n - distance gradient), blended with n by strength. False: n stays (degenerate).
inline bool bumped_normal(Vec3 n, Vec3 dpdu, Vec3 dpdv, float h_u, float h_v, float distance, float strength,
                          Vec3& out) {
    const Vec3 rx = cross(dpdv, n), ry = cross(n, dpdu);
    const float det = dot(dpdu, rx);
    if (!(std::fabs(det) > 0.f)) return false;
    Vec3 b = n - (rx * h_u + ry * h_v) * (distance / det);
    float len = length(b);
    if (!(len > 0.f) || !std::isfinite(len)) return false;
    b = b / len;
    strength = std::max(strength, 0.f);
    if (strength != 1.f) {
        b = b * strength + n * (1.f - strength);
        len = length(b);
        if (!(len > 0.f) || !std::isfinite(len)) return false;
        b = b / len;
    }
    out = b;
    return true;
}

// A shading normal n whose mirror direction of wo (unit, on ng's side) points into the surface would make
// a glossy surface black: bend n towards ng, in the plane of the two, until that mirror direction rises
// t = min(0.01, 0.9 cos) above the geometric surface (cos: wo's with ng), as Cycles does. With N' =
// x X + z ng (X: n's part across ng, normalised) and I = wo, (2 (I . N') N' - I) . ng = t becomes, squared,
// 4 a z^4 - 2 b z^2 + c = 0 with a = Ix^2 + Iz^2, b = 2 (a + Iz t), c = (Iz + t)^2: two roots for z^2.
// Only one solves the unsquared equation, the one picked by the sign of Ix (Cycles 4+). `legacy`: Cycles
// 3.x's choice instead, which evaluates the mirror direction of both roots and keeps the shallower one
// that still rises 1e-5 (else the higher), so that a 3.x Blender's renders are matched.
inline Vec3 valid_shading_normal(Vec3 ng, Vec3 wo, Vec3 n, bool legacy = false) {
    const float iz = dot(wo, ng);
    const float t = std::min(0.01f, 0.9f * iz);
    if (dot(n * (2.f * dot(wo, n)) - wo, ng) >= t) return n;
    const Vec3 across = n - ng * dot(n, ng);
    const float across_len = length(across);
    const Vec3 x_axis = across_len > 0.f ? across / across_len : n;
    const float ix = dot(wo, x_axis);
    const float a = ix * ix + iz * iz;
    const float b = 2.f * (a + iz * t), c = (t + iz) * (t + iz);
    const float root = std::sqrt(std::max(0.f, b * b - 4.f * a * c));
    float z2 = (ix < 0.f ? b + root : b - root) / (4.f * a);
    if (legacy) {
        const float z2_1 = (b + root) / (4.f * a), z2_2 = (b - root) / (4.f * a);
        const bool ok1 = z2_1 > 1e-5f && z2_1 <= 1.f + 1e-5f, ok2 = z2_2 > 1e-5f && z2_2 <= 1.f + 1e-5f;
        auto rise = [&](float zz) {
            const float z = std::sqrt(std::max(0.f, zz)), x = std::sqrt(std::max(0.f, 1.f - zz));
            return 2.f * (x * ix + z * iz) * z - iz;
        };
        if (ok1 && ok2) {
            const float r1 = rise(z2_1), r2 = rise(z2_2);
            const bool up1 = r1 >= 1e-5f, up2 = r2 >= 1e-5f;
            z2 = (up1 && up2) ? (r1 < r2 ? z2_1 : z2_2) : (r1 > r2 ? z2_1 : z2_2);
        } else if (ok1 || ok2) {
            z2 = ok1 ? z2_1 : z2_2;
        }
    }
    const float z = std::sqrt(std::clamp(z2, 0.f, 1.f));
    return normalize(x_axis * std::sqrt(std::max(0.f, 1.f - z * z)) + ng * z);
}

}  // namespace adrrs
