// Blender 4+'s sheen: the microfiber model of Zeltner, Burley and Chiang (2022), a layer of fibres standing
// along the normal whose reflection is a linearly transformed cosine (LTC). For a view at cosine mu and a
// roughness, a table gives the transform M^-1 = [[A, 0, B], [0, A, 0], [0, 0, 1]] (in the frame whose x
// axis is the view's tangent direction) and the layer's directional albedo R:
//     f cos_i = R D(wi),   D(w) = (1/pi) w.z (A / |M^-1 w|^2)^2,
// D a normalised density over the upper hemisphere, drawn exactly by mapping a cosine-distributed
// direction through M. The table is our own fit of the fibre layer (tools/fit_microfiber_sheen.py).
#pragma once

#include <algorithm>
#include <cmath>

#include "math.h"

namespace adrrs {

struct MicrofiberSheenLtc {
    float a = 0.f, b = 0.f, albedo = 0.f;
    // As Cycles: a degenerate transform or a layer that reflects (almost) nothing has no lobe.
    bool reflects() const { return std::fabs(a) >= 1e-5f && albedo >= 1e-5f; }
};

// The table's three 32 x 32 blocks (A, B, R): rows roughness j / 31, columns view cosine i / 31.
inline constexpr float kMicrofiberSheenTable[3 * 32 * 32] = {
#include "microfiber_sheen_table.inc"
};

// Bilinear lookup at a view cosine and roughness (both clamped to [0, 1]).
inline MicrofiberSheenLtc microfiber_sheen_ltc(float mu, float roughness) {
    constexpr int n = 32;
    auto coordinate = [](float x, int& i) {
        x = std::clamp(std::isfinite(x) ? x : 0.f, 0.f, 1.f) * float(n - 1);
        i = std::min(int(x), n - 2);
        return x - float(i);
    };
    int i = 0, j = 0;
    const float tx = coordinate(mu, i), ty = coordinate(roughness, j);
    auto block = [&](int k) {
        const float* t = kMicrofiberSheenTable + k * n * n;
        const float lo = t[j * n + i] + tx * (t[j * n + i + 1] - t[j * n + i]);
        const float hi = t[(j + 1) * n + i] + tx * (t[(j + 1) * n + i + 1] - t[(j + 1) * n + i]);
        return lo + ty * (hi - lo);
    };
    return {block(0), block(1), block(2)};
}

// D(w) for w in the lobe's frame (x: the view's tangent direction).
inline float microfiber_sheen_density(Vec3 w, float a, float b) {
    if (!(w.z > 0.f)) return 0.f;
    const float x = a * w.x + b * w.z, y = a * w.y;
    const float length2 = x * x + y * y + w.z * w.z;
    const float r = a / length2;
    return kInvPi * w.z * r * r;
}

// A direction drawn from D: a uniform point on the unit disc (u1, u2) lifted to the cosine-distributed
// hemisphere, then mapped through M (proportional to [[1, 0, -B], [0, 1, 0], [0, 0, A]]).
inline Vec3 microfiber_sheen_sample(float a, float b, float u1, float u2) {
    const float r = std::sqrt(u1), phi = 2.f * kPi * u2;
    const float dx = r * std::cos(phi), dy = r * std::sin(phi);
    const float dz = std::sqrt(std::max(0.f, 1.f - u1));
    return normalize(Vec3{dx - dz * b, dy, dz * a});
}

}  // namespace adrrs
