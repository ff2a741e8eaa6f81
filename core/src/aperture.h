// The camera's aperture: where on the lens a depth-of-field ray starts. Blender's shapes: a disc, or a
// regular polygon of `blades` corners (3 or more) turned by `rotation`, its first corner at
// rotation + pi / blades from the lens's x axis (Cycles draws the same polygon, so bokeh matches).
#pragma once

#include <cstdint>

#include "sampling.h"

namespace adrrs {

struct AperturePoint {
    float x = 0.f, y = 0.f;
};

// A point uniformly distributed over the unit aperture (circumradius 1), from u1, u2 in [0, 1).
inline AperturePoint sample_aperture(uint32_t blades, float rotation, float u1, float u2) {
    AperturePoint p;
    if (blades < 3) {
        sample_concentric_disk(u1, u2, p.x, p.y);
        return p;
    }
    // Equal-area triangles fan out from the centre, one per side: pick one with u1 and reuse what is
    // left of u1 inside it.
    const float n = float(blades);
    const float scaled = u1 * n;
    const float side = std::min(std::floor(scaled), n - 1.f);
    const float u = scaled - side;
    float b1, b2;
    sample_uniform_triangle(u, u2, b1, b2);
    const float a0 = rotation + (2.f * side - 1.f) * kPi / n;  // the side's two corners
    const float a1 = a0 + 2.f * kPi / n;
    p.x = b1 * std::cos(a0) + b2 * std::cos(a1);
    p.y = b1 * std::sin(a0) + b2 * std::sin(a1);
    return p;
}

}  // namespace adrrs
