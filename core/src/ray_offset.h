// Scale-aware ray origin offsetting.
//
// A hit point computed from barycentrics lies off the true triangle plane by a few float ULPs of the
// triangle's vertex coordinates, and Embree's ray/triangle test has error of the same kind. So the new ray
// starts a distance proportional to the triangle's coordinate magnitude m along its geometric normal:
// eps = 2^-17 m, i.e. 64-128 ULPs of m. This is the idea of Waechter & Binder ("A Fast and Robust Method
// for Avoiding Self-Intersection", Ray Tracing Gems ch. 6: offset by a fixed number of ULPs), applied to the
// vertex magnitude rather than to each coordinate of the hit point, which also covers points near the
// origin on large triangles and keeps the offset tiny in millimetre-scale scenes. No scene-dependent
// epsilon is needed; it holds from 1e-3 to 1e4 units (core/tests/test_self_intersection.py).
#pragma once

#include "math.h"

namespace adrrs {

constexpr float kRelativeRayOffset = 1.f / 131072.f;  // 2^-17

// Offset length for a point on a triangle with vertices a, b, c (world space).
inline float ray_offset_epsilon(Vec3 a, Vec3 b, Vec3 c) {
    const float m = std::max({max_abs_component(a), max_abs_component(b), max_abs_component(c)});
    // Floor: a triangle at the origin with denormal-sized coordinates still gets a normal float offset.
    return std::max(m * kRelativeRayOffset, 1e-30f);
}

// n: unit geometric normal on the side the new ray leaves towards.
inline Vec3 offset_ray_origin(Vec3 p, Vec3 n, float epsilon) { return p + n * epsilon; }

}  // namespace adrrs
