// Scale-aware ray origin offsetting, after Waechter & Binder, "A Fast and Robust Method for Avoiding
// Self-Intersection" (Ray Tracing Gems, ch. 6). Far from the origin the point is moved a fixed number of
// float ULPs along the normal, so the offset grows with the coordinate's magnitude (and with the rounding
// error of the hit point); near the origin, where ULPs vanish, a small absolute offset is used instead.
// This keeps secondary rays off their own surface at scene scales from 1e-3 to 1e4 without a tunable epsilon.
#pragma once

#include <cstring>

#include "math.h"

namespace adrrs {

namespace detail {
inline int32_t float_bits(float f) {
    int32_t i;
    std::memcpy(&i, &f, sizeof(i));
    return i;
}
inline float bits_float(int32_t i) {
    float f;
    std::memcpy(&f, &i, sizeof(f));
    return f;
}
inline float offset_component(float p, float n) {
    constexpr float kOriginBand = 1.f / 32.f;   // below this magnitude use an absolute offset
    constexpr float kFloatScale = 1.f / 65536.f;
    constexpr float kIntScale = 256.f;           // ULPs moved per unit of normal
    if (std::fabs(p) < kOriginBand) return p + kFloatScale * n;
    const int32_t ulps = int32_t(kIntScale * n);
    return bits_float(float_bits(p) + (p < 0.f ? -ulps : ulps));
}
}  // namespace detail

// n: geometric normal on the side the new ray leaves towards (need not be unit length but should be ~1).
inline Vec3 offset_ray_origin(Vec3 p, Vec3 n) {
    return {detail::offset_component(p.x, n.x), detail::offset_component(p.y, n.y),
            detail::offset_component(p.z, n.z)};
}

}  // namespace adrrs
