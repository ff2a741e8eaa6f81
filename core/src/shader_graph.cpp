#include "shader_graph.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "blackbody.h"
#include "texture.h"

namespace adrrs {

namespace {

float safe_divide(float a, float b) { return b != 0.f ? a / b : 0.f; }

float wrap(float value, float max, float min) {
    const float range = max - min;
    return range != 0.f ? value - range * std::floor((value - min) / range) : min;
}

float smoothstep(float edge0, float edge1, float x) {
    if (x < edge0) return 0.f;
    if (x >= edge1) return 1.f;
    const float t = (x - edge0) / (edge1 - edge0);
    return (3.f - 2.f * t) * t * t;
}

float smootherstep(float edge0, float edge1, float x) {
    x = std::clamp(safe_divide(x - edge0, edge1 - edge0), 0.f, 1.f);
    return x * x * x * (x * (x * 6.f - 15.f) + 10.f);
}

Color saturate(Color c) { return {std::clamp(c.r, 0.f, 1.f), std::clamp(c.g, 0.f, 1.f), std::clamp(c.b, 0.f, 1.f)}; }
Color lerp(Color a, Color b, float t) { return a * (1.f - t) + b * t; }
Color per_channel(Color a, Color b, float (*f)(float, float)) { return {f(a.r, b.r), f(a.g, b.g), f(a.b, b.b)}; }

// XYZ Euler angles as Blender applies them: about x first, then y, then z.
Vec3 rotate_euler(Vec3 v, Vec3 euler) {
    const float cx = std::cos(euler.x), sx = std::sin(euler.x), cy = std::cos(euler.y), sy = std::sin(euler.y),
                cz = std::cos(euler.z), sz = std::sin(euler.z);
    v = {v.x, cx * v.y - sx * v.z, sx * v.y + cx * v.z};
    v = {cy * v.x + sy * v.z, v.y, -sy * v.x + cy * v.z};
    return {cz * v.x - sz * v.y, sz * v.x + cz * v.y, v.z};
}
// Its inverse (the transpose): about z first (negated), then y, then x.
Vec3 unrotate_euler(Vec3 v, Vec3 euler) {
    const float cx = std::cos(euler.x), sx = std::sin(euler.x), cy = std::cos(euler.y), sy = std::sin(euler.y),
                cz = std::cos(euler.z), sz = std::sin(euler.z);
    v = {cz * v.x + sz * v.y, -sz * v.x + cz * v.y, v.z};
    v = {cy * v.x - sy * v.z, v.y, sy * v.x + cy * v.z};
    return {v.x, cx * v.y + sx * v.z, -sx * v.y + cx * v.z};
}

Vec3 as_vec(Color c) { return {c.r, c.g, c.b}; }

// Blender's sphere and tube maps of a point about the origin (u around +z from -y, v up), each (0, 0)
// where it is undefined.
void sphere_map(Vec3 co, float& u, float& v) {
    const float len = std::sqrt(dot(co, co));
    u = v = 0.f;
    if (!(len > 0.f)) return;
    if (co.x != 0.f || co.y != 0.f) u = 0.5f * (1.f - std::atan2(co.x, co.y) * kInvPi);
    v = 1.f - std::acos(std::clamp(co.z / len, -1.f, 1.f)) * kInvPi;
}
void tube_map(Vec3 co, float& u, float& v) {
    const float len = std::sqrt(co.x * co.x + co.y * co.y);
    u = v = 0.f;
    if (!(len > 0.f)) return;
    u = 0.5f * (1.f - std::atan2(co.x / len, co.y / len) * kInvPi);
    v = 0.5f * (co.z + 1.f);
}

// Box projection's weights of the x, y and z images for an object-space normal: each axis's own image
// near it, two blended across an edge band and all three near a corner, the bands `blend` wide (the
// regions of Cycles' box mapping, in the triangle of the normal's |components| / their sum).
Vec3 box_weights(Vec3 normal, float blend) {
    Vec3 n(std::fabs(normal.x), std::fabs(normal.y), std::fabs(normal.z));
    const float sum = n.x + n.y + n.z;
    if (!(sum > 0.f)) return {1.f, 0.f, 0.f};
    n = n / sum;
    const float limit = 0.5f * (1.f + blend);
    if (n.x > limit * (n.x + n.y) && n.x > limit * (n.x + n.z)) return {1.f, 0.f, 0.f};
    if (n.y > limit * (n.x + n.y) && n.y > limit * (n.y + n.z)) return {0.f, 1.f, 0.f};
    if (n.z > limit * (n.x + n.z) && n.z > limit * (n.y + n.z)) return {0.f, 0.f, 1.f};
    if (!(blend > 0.f)) return {1.f, 0.f, 0.f};  // (no band: only the exact ties reach here)
    auto edge = [&](float a, float b) { return std::clamp((a / (a + b) - 0.5f * (1.f - blend)) / blend, 0.f, 1.f); };
    const float rest = 1.f - limit;
    if (n.z < rest * (n.x + n.y)) {
        const float w = edge(n.x, n.y);
        return {w, 1.f - w, 0.f};
    }
    if (n.x < rest * (n.y + n.z)) {
        const float w = edge(n.y, n.z);
        return {0.f, w, 1.f - w};
    }
    if (n.y < rest * (n.x + n.z)) {
        const float w = edge(n.x, n.z);
        return {w, 0.f, 1.f - w};
    }
    auto corner = [&](float a) { return ((2.f - limit) * a + (limit - 1.f)) / (2.f * limit - 1.f); };
    return {corner(n.x), corner(n.y), corner(n.z)};
}

Color projected_image(ImageProjection projection, float blend, const Texture& image, Vec3 co, Vec3 normal) {
    float u = co.x, v = co.y;
    switch (projection) {
        case ImageProjection::Flat:
            break;
        case ImageProjection::Sphere:
            sphere_map(co * 2.f - Vec3(1.f, 1.f, 1.f), u, v);
            break;
        case ImageProjection::Tube:
            tube_map(co * 2.f - Vec3(1.f, 1.f, 1.f), u, v);
            break;
        case ImageProjection::Box: {
            // Each face's image is laid so that none shows mirrored from outside (Blender's orientation).
            const Vec3 w = box_weights(normal, blend);
            Color r(0.f);
            if (w.x > 0.f) r += image.lookup(normal.x < 0.f ? 1.f - co.y : co.y, co.z) * w.x;
            if (w.y > 0.f) r += image.lookup(normal.y > 0.f ? 1.f - co.x : co.x, co.z) * w.y;
            if (w.z > 0.f) r += image.lookup(normal.z > 0.f ? 1.f - co.y : co.y, co.x) * w.z;
            return r;
        }
    }
    return image.lookup(u, v);
}
Vec3 mul(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
Color as_color(Vec3 v) { return {v.x, v.y, v.z}; }
Color grey(float f) { return {f, f, f}; }

Vec3 mapping(GraphMapping type, Vec3 v, Vec3 location, Vec3 rotation, Vec3 scale) {
    auto divide = [](Vec3 a, Vec3 b) {
        return Vec3{safe_divide(a.x, b.x), safe_divide(a.y, b.y), safe_divide(a.z, b.z)};
    };
    switch (type) {
        case GraphMapping::Point:
            return rotate_euler(mul(v, scale), rotation) + location;
        case GraphMapping::Texture:
            return divide(unrotate_euler(v - location, rotation), scale);
        case GraphMapping::Vector:
            return rotate_euler(mul(v, scale), rotation);
        case GraphMapping::Normal: {
            const Vec3 n = rotate_euler(divide(v, scale), rotation);
            const float l = length(n);
            return l > 0.f ? n / l : Vec3();
        }
    }
    return v;
}

// Blender's checker: alternating unit cells, nudged off integer coordinates so faces on cell borders
// do not flicker between the two colours.
float checker(Vec3 p) {
    auto cell = [](float x) { return std::abs(int64_t(std::floor((x + 0.000001f) * 0.999999f))) % 2; };
    return ((cell(p.x) == cell(p.y)) == bool(cell(p.z))) ? 1.f : 0.f;
}

// Where f (clamped to [0, 1], 0 if not finite) falls in a kTableSize-entry table: the entry at or below
// it and the fraction towards the next (0 at the last).
std::pair<int, float> table_position(float f) {
    const int n = ShaderGraph::kTableSize;
    f = std::clamp(std::isfinite(f) ? f : 0.f, 0.f, 1.f) * float(n - 1);
    const int i = std::clamp(int(f), 0, n - 1);
    return {i, i + 1 < n ? f - float(i) : 0.f};
}

// A 256-entry RGB table over [0, 1], read at f with linear interpolation or constant steps.
Color table_lookup(const float* table, float f, bool interpolate) {
    const auto [i, t] = table_position(f);
    Color c{table[3 * i], table[3 * i + 1], table[3 * i + 2]};
    if (interpolate && t > 0.f) c = c * (1.f - t) + Color{table[3 * i + 3], table[3 * i + 4], table[3 * i + 5]} * t;
    return c;
}

// One channel of a 256-entry table over [0, 1] at f, linearly interpolated; outside [0, 1] the end value,
// or with `extrapolate` the line through the last two entries (Cycles' rule for curves).
float curve_lookup(const float* table, float f, bool extrapolate, int channel) {
    const int n = ShaderGraph::kTableSize;
    auto at = [&](int i) { return table[3 * i + channel]; };
    if (extrapolate && f < 0.f) return at(0) + (at(0) - at(1)) * -f * float(n - 1);
    if (extrapolate && f > 1.f) return at(n - 1) + (at(n - 1) - at(n - 2)) * (f - 1.f) * float(n - 1);
    const auto [i, t] = table_position(f);
    return t > 0.f ? (1.f - t) * at(i) + t * at(i + 1) : at(i);
}

int inputs_of(GraphOp op) {
    switch (op) {
        case GraphOp::Constant:
        case GraphOp::Coordinates:
            return 0;
        case GraphOp::Image:
        case GraphOp::Blackbody:
        case GraphOp::Luminance:
        case GraphOp::Average:
        case GraphOp::Separate:
        case GraphOp::Ramp:
            return 1;
        case GraphOp::Invert:
        case GraphOp::Gamma:
        case GraphOp::Curves:
            return 2;
        case GraphOp::Mix:
        case GraphOp::Math:
        case GraphOp::BrightContrast:
        case GraphOp::Combine:
            return 3;
        case GraphOp::Mapping:
        case GraphOp::Checker:
        case GraphOp::VectorMath:
            return 4;
        case GraphOp::HueSaturation:
            return 5;
        case GraphOp::MapRange:
            return 6;
        case GraphOp::Noise:
        case GraphOp::Voronoi:
            return 9;
        case GraphOp::WhiteNoise:
            return 2;
        case GraphOp::Magic:
            return 3;
        case GraphOp::ObjectInfo:
        case GraphOp::Attribute:
            return 0;
        case GraphOp::Brick:
            return 10;
    }
    return 0;
}

}  // namespace

Color rgb_to_hsv(Color rgb) {
    const float cmax = std::max({rgb.r, rgb.g, rgb.b}), cmin = std::min({rgb.r, rgb.g, rgb.b});
    const float delta = cmax - cmin;
    const float s = cmax != 0.f ? delta / cmax : 0.f;
    float h = 0.f;
    if (s != 0.f) {
        const Color c = (Color(cmax) - rgb) / delta;
        h = rgb.r == cmax ? c.b - c.g : rgb.g == cmax ? 2.f + c.r - c.b : 4.f + c.g - c.r;
        h /= 6.f;
        if (h < 0.f) h += 1.f;
    }
    return {h, s, cmax};
}

// Blender's HSL (Separate / Combine Color in HSL mode): lightness the mean of the largest and smallest
// channel (at most 1), saturation the spread over what that lightness allows.
Color rgb_to_hsl(Color rgb) {
    const float cmax = std::max({rgb.r, rgb.g, rgb.b}), cmin = std::min({rgb.r, rgb.g, rgb.b});
    const float l = std::min(1.f, 0.5f * (cmax + cmin));
    if (cmax == cmin) return {0.f, 0.f, l};
    const float delta = cmax - cmin;
    const float s = l > 0.5f ? delta / (2.f - cmax - cmin) : delta / (cmax + cmin);
    float h = rgb.r == cmax   ? (rgb.g - rgb.b) / delta + (rgb.g < rgb.b ? 6.f : 0.f)
              : rgb.g == cmax ? (rgb.b - rgb.r) / delta + 2.f
                              : (rgb.r - rgb.g) / delta + 4.f;
    return {h / 6.f, s, l};
}

Color hsl_to_rgb(Color hsl) {
    const float h = hsl.r, s = hsl.g, l = hsl.b;
    // Each channel's position on the hue circle (a clamped triangle wave), scaled by the chroma.
    const float r = std::clamp(std::fabs(6.f * h - 3.f) - 1.f, 0.f, 1.f);
    const float g = std::clamp(2.f - std::fabs(6.f * h - 2.f), 0.f, 1.f);
    const float b = std::clamp(2.f - std::fabs(6.f * h - 4.f), 0.f, 1.f);
    const float chroma = (1.f - std::fabs(2.f * l - 1.f)) * s;
    return {(r - 0.5f) * chroma + l, (g - 0.5f) * chroma + l, (b - 0.5f) * chroma + l};
}

Color hsv_to_rgb(Color hsv) {
    const float h = hsv.r, s = hsv.g, v = hsv.b;
    if (s == 0.f) return Color(v);
    const float sector = (h == 1.f ? 0.f : h) * 6.f;
    const float i = std::floor(sector), f = sector - i;
    const float p = v * (1.f - s), q = v * (1.f - s * f), t = v * (1.f - s * (1.f - f));
    switch (int(i)) {
        case 0:
            return {v, t, p};
        case 1:
            return {q, v, p};
        case 2:
            return {p, v, t};
        case 3:
            return {p, q, v};
        case 4:
            return {t, p, v};
        default:
            return {v, p, q};
    }
}

float graph_math(GraphMath op, float a, float b, float c) {
    switch (op) {
        case GraphMath::Add:
            return a + b;
        case GraphMath::Subtract:
            return a - b;
        case GraphMath::Multiply:
            return a * b;
        case GraphMath::Divide:
            return safe_divide(a, b);
        case GraphMath::MultiplyAdd:
            return a * b + c;
        case GraphMath::Power:  // a negative base only to an integer power
            return a < 0.f && b != float(int64_t(b)) ? 0.f : std::pow(a, b);
        case GraphMath::Logarithm:
            return a <= 0.f || b <= 0.f ? 0.f : safe_divide(std::log(a), std::log(b));
        case GraphMath::SquareRoot:
            return std::sqrt(std::max(a, 0.f));
        case GraphMath::Absolute:
            return std::fabs(a);
        case GraphMath::Minimum:
            return std::min(a, b);
        case GraphMath::Maximum:
            return std::max(a, b);
        case GraphMath::LessThan:
            return a < b ? 1.f : 0.f;
        case GraphMath::GreaterThan:
            return a > b ? 1.f : 0.f;
        case GraphMath::Sign:
            return a > 0.f ? 1.f : a < 0.f ? -1.f : 0.f;
        case GraphMath::Round:
            return std::floor(a + 0.5f);
        case GraphMath::Floor:
            return std::floor(a);
        case GraphMath::Ceil:
            return std::ceil(a);
        case GraphMath::Fraction:
            return a - std::floor(a);
        case GraphMath::Modulo:
            return b != 0.f ? std::fmod(a, b) : 0.f;
        case GraphMath::Sine:
            return std::sin(a);
        case GraphMath::Cosine:
            return std::cos(a);
        case GraphMath::Snap:
            return std::floor(safe_divide(a, b)) * b;
        case GraphMath::InverseSqrt:
            return a > 0.f ? 1.f / std::sqrt(a) : 0.f;
        case GraphMath::Radians:
            return a * (kPi / 180.f);
        case GraphMath::Degrees:
            return a * (180.f / kPi);
        case GraphMath::FlooredModulo:
            return b != 0.f ? a - std::floor(a / b) * b : 0.f;
        case GraphMath::Trunc:
            return a >= 0.f ? std::floor(a) : std::ceil(a);
        case GraphMath::Wrap: {  // into [c, b) (b the maximum, c the minimum)
            const float range = b - c;
            return range != 0.f ? a - range * std::floor((a - c) / range) : c;
        }
        case GraphMath::PingPong: {
            if (b == 0.f) return 0.f;
            const float t = (a - b) / (b * 2.f);
            return std::fabs((t - std::floor(t)) * b * 2.f - b);
        }
        case GraphMath::Tangent:
            return std::tan(a);
        case GraphMath::Sinh:
            return std::sinh(a);
        case GraphMath::Cosh:
            return std::cosh(a);
        case GraphMath::Tanh:
            return std::tanh(a);
        case GraphMath::Arcsine:
            return std::asin(std::clamp(a, -1.f, 1.f));
        case GraphMath::Arccosine:
            return std::acos(std::clamp(a, -1.f, 1.f));
        case GraphMath::Arctangent:
            return std::atan(a);
        case GraphMath::Arctan2:  // of (a, b) = (y, x); 0 at the origin whatever the zeros' signs
            return a == 0.f && b == 0.f ? 0.f : std::atan2(a, b);
        case GraphMath::Exponent:
            return std::exp(a);
        case GraphMath::Compare:  // a == b within max(c, float epsilon)
            return a == b || std::fabs(a - b) <= std::max(c, FLT_EPSILON) ? 1.f : 0.f;
        case GraphMath::SmoothMin:
        case GraphMath::SmoothMax: {  // a cubic blend over the width c; the maximum as -min(-a, -b)
            const float s = op == GraphMath::SmoothMax ? -1.f : 1.f;
            const float x = s * a, y = s * b;
            if (c == 0.f) return s * std::min(x, y);
            const float h = std::max(c - std::fabs(x - y), 0.f) / c;
            return s * (std::min(x, y) - h * h * h * c * (1.f / 6.f));
        }
    }
    return 0.f;
}

Color graph_blend(GraphBlend blend, float t, Color a, Color b) {
    const float tm = 1.f - t;
    switch (blend) {
        case GraphBlend::Mix:
            return lerp(a, b, t);
        case GraphBlend::Add:
            return a + b * t;
        case GraphBlend::Multiply:
            return a * (Color(tm) + b * t);
        case GraphBlend::Subtract:
            return a - b * t;
        case GraphBlend::Screen:
            return Color(1.f) - (Color(tm) + (Color(1.f) - b) * t) * (Color(1.f) - a);
        case GraphBlend::Divide: {
            Color out = a;
            for (int k = 0; k < 3; ++k)
                if (b[k] != 0.f) out[k] = tm * a[k] + t * a[k] / b[k];
            return out;
        }
        case GraphBlend::Difference:
            return lerp(a, per_channel(a, b, [](float x, float y) { return std::fabs(x - y); }), t);
        case GraphBlend::Darken:
            return lerp(a, per_channel(a, b, [](float x, float y) { return std::min(x, y); }), t);
        case GraphBlend::Lighten:
            return lerp(a, per_channel(a, b, [](float x, float y) { return std::max(x, y); }), t);
        case GraphBlend::Overlay: {
            Color out = a;
            for (int k = 0; k < 3; ++k)
                out[k] =
                    a[k] < 0.5f ? a[k] * (tm + 2.f * t * b[k]) : 1.f - (tm + 2.f * t * (1.f - b[k])) * (1.f - a[k]);
            return out;
        }
        case GraphBlend::Exclusion: {
            const Color e = lerp(a, a + b - a * b * 2.f, t);
            return {std::max(e.r, 0.f), std::max(e.g, 0.f), std::max(e.b, 0.f)};
        }
        case GraphBlend::Dodge: {  // a / (1 - t b), saturating at 1; a 0 channel stays 0
            Color out = a;
            for (int k = 0; k < 3; ++k) {
                if (a[k] == 0.f) continue;
                const float d = 1.f - t * b[k];
                out[k] = d <= 0.f ? 1.f : std::min(a[k] / d, 1.f);
            }
            return out;
        }
        case GraphBlend::Burn: {  // 1 - (1 - a) / (1 - t + t b), in [0, 1]
            Color out = a;
            for (int k = 0; k < 3; ++k) {
                const float d = tm + t * b[k];
                out[k] = d <= 0.f ? 0.f : std::clamp(1.f - (1.f - a[k]) / d, 0.f, 1.f);
            }
            return out;
        }
        case GraphBlend::Hue:
        case GraphBlend::Color: {  // a with b's hue (and saturation), where b has one
            const Color hsv_b = rgb_to_hsv(b);
            if (hsv_b.g == 0.f) return a;
            Color hsv = rgb_to_hsv(a);
            hsv.r = hsv_b.r;
            if (blend == GraphBlend::Color) hsv.g = hsv_b.g;
            return lerp(a, hsv_to_rgb(hsv), t);
        }
        case GraphBlend::Saturation: {  // a's saturation moved towards b's, where a has one
            Color hsv = rgb_to_hsv(a);
            if (hsv.g == 0.f) return a;
            hsv.g = tm * hsv.g + t * rgb_to_hsv(b).g;
            return hsv_to_rgb(hsv);
        }
        case GraphBlend::Value: {
            Color hsv = rgb_to_hsv(a);
            hsv.b = tm * hsv.b + t * rgb_to_hsv(b).b;
            return hsv_to_rgb(hsv);
        }
        case GraphBlend::SoftLight: {
            const Color one(1.f), screen = one - (one - b) * (one - a);
            return a * tm + ((one - a) * b * a + a * screen) * t;
        }
        case GraphBlend::LinearLight:
            return a + (b * 2.f + Color(-1.f)) * t;
    }
    return a;
}

Vec3 graph_vector_math(GraphVectorMath op, Vec3 a, Vec3 b, Vec3 c, float scale, float* value) {
    auto math = [](GraphMath m, Vec3 x, Vec3 y) {
        return Vec3{graph_math(m, x.x, y.x, 0.f), graph_math(m, x.y, y.y, 0.f), graph_math(m, x.z, y.z, 0.f)};
    };
    auto safe_normalize = [](Vec3 v) {
        const float l = length(v);
        return l != 0.f ? v * (1.f / l) : v;
    };
    *value = 0.f;
    switch (op) {
        case GraphVectorMath::Add:
            return a + b;
        case GraphVectorMath::Subtract:
            return a - b;
        case GraphVectorMath::Multiply:
            return mul(a, b);
        case GraphVectorMath::Divide:
            return math(GraphMath::Divide, a, b);
        case GraphVectorMath::MultiplyAdd:
            return mul(a, b) + c;
        case GraphVectorMath::CrossProduct:
            return cross(a, b);
        case GraphVectorMath::Project: {
            const float l2 = dot(b, b);
            return l2 != 0.f ? b * (dot(a, b) / l2) : Vec3();
        }
        case GraphVectorMath::Reflect: {
            const Vec3 n = safe_normalize(b);
            return a - n * (2.f * dot(a, n));
        }
        case GraphVectorMath::Refract: {  // scale: the ratio of indices of refraction
            const Vec3 n = safe_normalize(b);
            const float d = dot(n, a), k = 1.f - scale * scale * (1.f - d * d);
            return k < 0.f ? Vec3() : a * scale - n * (scale * d + std::sqrt(k));
        }
        case GraphVectorMath::Faceforward:
            return dot(c, b) < 0.f ? a : a * -1.f;
        case GraphVectorMath::DotProduct:
            *value = dot(a, b);
            return Vec3();
        case GraphVectorMath::Distance:
            *value = length(a - b);
            return Vec3();
        case GraphVectorMath::Length:
            *value = length(a);
            return Vec3();
        case GraphVectorMath::Scale:
            return a * scale;
        case GraphVectorMath::Normalize:
            return safe_normalize(a);
        case GraphVectorMath::Absolute:
            return math(GraphMath::Absolute, a, b);
        case GraphVectorMath::Power:
            return math(GraphMath::Power, a, b);
        case GraphVectorMath::Sign:
            return math(GraphMath::Sign, a, b);
        case GraphVectorMath::Minimum:
            return math(GraphMath::Minimum, a, b);
        case GraphVectorMath::Maximum:
            return math(GraphMath::Maximum, a, b);
        case GraphVectorMath::Floor:
            return math(GraphMath::Floor, a, b);
        case GraphVectorMath::Ceil:
            return math(GraphMath::Ceil, a, b);
        case GraphVectorMath::Fraction:
            return math(GraphMath::Fraction, a, b);
        case GraphVectorMath::Modulo:
            return math(GraphMath::Modulo, a, b);
        case GraphVectorMath::Wrap:  // into [C, B): Blender's order is the maximum, then the minimum
            return {wrap(a.x, b.x, c.x), wrap(a.y, b.y, c.y), wrap(a.z, b.z, c.z)};
        case GraphVectorMath::Snap:
            return math(GraphMath::Snap, a, b);
        case GraphVectorMath::Sine:
            return math(GraphMath::Sine, a, b);
        case GraphVectorMath::Cosine:
            return math(GraphMath::Cosine, a, b);
        case GraphVectorMath::Tangent:
            return {std::tan(a.x), std::tan(a.y), std::tan(a.z)};
    }
    return Vec3();
}

ShaderGraph::ShaderGraph(std::vector<GraphNode> nodes, size_t num_textures) : nodes_(std::move(nodes)) {
    if (nodes_.empty()) throw std::invalid_argument("a shader graph needs at least one node");
    if (nodes_.size() > kMaxNodes)
        throw std::invalid_argument("a shader graph has at most " + std::to_string(kMaxNodes) + " nodes, got " +
                                    std::to_string(nodes_.size()));
    for (size_t i = 0; i < nodes_.size(); ++i) {
        const GraphNode& n = nodes_[i];
        const std::string where = "shader graph node " + std::to_string(i);
        const int used = inputs_of(n.op);
        for (int k = 0; k < int(n.in.size()); ++k) {
            const int32_t j = n.in[size_t(k)];
            if (k < used && (j < 0 || size_t(j) >= i))
                throw std::invalid_argument(where + ": input " + std::to_string(k) + " must be an earlier node, got " +
                                            std::to_string(j));
        }
        if ((n.op == GraphOp::Noise || n.op == GraphOp::Voronoi || n.op == GraphOp::WhiteNoise) &&
            (n.dimensions < 1 || n.dimensions > 4))
            throw std::invalid_argument(where + ": a texture of 1 to 4 dimensions, got " +
                                        std::to_string(n.dimensions));
        const bool two_outputs = n.op == GraphOp::Noise || n.op == GraphOp::VectorMath || n.op == GraphOp::WhiteNoise ||
                                 n.op == GraphOp::Brick || n.op == GraphOp::Magic;
        const int outputs = n.op == GraphOp::Voronoi ? 5 : n.op == GraphOp::Attribute ? 3 : two_outputs ? 2 : 1;
        if (n.output >= outputs)
            throw std::invalid_argument(where + ": output " + std::to_string(n.output) + " does not exist");
        if (n.op == GraphOp::Curves &&
            !(std::isfinite(n.domain[0]) && std::isfinite(n.domain[1]) && n.domain[1] > n.domain[0]))
            throw std::invalid_argument(where + ": a curve's domain must be finite and increasing");
        if (n.op == GraphOp::Image && (n.texture < 0 || size_t(n.texture) >= num_textures))
            throw std::invalid_argument(where + ": texture " + std::to_string(n.texture) + " but the scene has " +
                                        std::to_string(num_textures));
        const size_t table = n.op == GraphOp::Ramp || n.op == GraphOp::Curves ? 3 * kTableSize : 0;
        if (n.table.size() != table)
            throw std::invalid_argument(where + ": its table has " + std::to_string(n.table.size()) + " values, " +
                                        std::to_string(table) + " expected");
        for (float x : n.table)
            if (!std::isfinite(x)) throw std::invalid_argument(where + ": its table holds a non-finite value");
        if (n.op == GraphOp::Image && !(n.blend >= 0.f && n.blend <= 1.f))
            throw std::invalid_argument(where + ": an image's box blend must be in [0, 1]");
        const bool box_image = n.op == GraphOp::Image && n.mode == uint8_t(ImageProjection::Box);
        if ((n.op == GraphOp::Coordinates && n.mode != uint8_t(GraphCoordinates::UV)) || n.op == GraphOp::ObjectInfo ||
            n.op == GraphOp::Attribute || box_image)
            needs_positions_ = true;  // (the object's info and attributes come with the positions)
        if (box_image) needs_object_normal_ = true;
        if (n.op == GraphOp::Coordinates || n.op == GraphOp::Image || n.op == GraphOp::ObjectInfo ||
            n.op == GraphOp::Attribute)
            constant_ = false;
    }
}

Color ShaderGraph::eval(const ShadingPoint& p, const std::vector<Texture>& textures) const {
    std::array<Color, kMaxNodes> out;
    for (size_t i = 0; i < nodes_.size(); ++i) {
        const GraphNode& n = nodes_[i];
        auto in = [&](int k) { return out[size_t(n.in[size_t(k)])]; };
        auto f = [&](int k) { return out[size_t(n.in[size_t(k)])].r; };
        Color r;
        switch (n.op) {
            case GraphOp::Constant:
                r = n.value;
                break;
            case GraphOp::Coordinates:
                r = n.mode == uint8_t(GraphCoordinates::UV)          ? Color(p.u, p.v, 0.f)
                    : n.mode == uint8_t(GraphCoordinates::Generated) ? as_color(p.generated)
                                                                     : as_color(p.object);
                break;
            case GraphOp::Image:
                r = projected_image(ImageProjection(n.mode), n.blend, textures[size_t(n.texture)], as_vec(in(0)),
                                    p.object_normal);
                break;
            case GraphOp::Mapping:
                r = as_color(mapping(GraphMapping(n.mode), as_vec(in(0)), as_vec(in(1)), as_vec(in(2)), as_vec(in(3))));
                break;
            case GraphOp::Mix: {
                float t = f(0);
                if (n.clamp_factor) t = std::clamp(t, 0.f, 1.f);
                r = graph_blend(GraphBlend(n.mode), t, in(1), in(2));
                if (n.clamp) r = saturate(r);
                break;
            }
            case GraphOp::Math:
                r = grey(graph_math(GraphMath(n.mode), f(0), f(1), f(2)));
                if (n.clamp) r = saturate(r);
                break;
            case GraphOp::Invert:
                r = lerp(in(1), Color(1.f) - in(1), f(0));
                break;
            case GraphOp::Gamma: {
                const float g = f(1);
                r = in(0);
                for (int k = 0; k < 3; ++k)
                    if (r[k] > 0.f) r[k] = std::pow(r[k], g);
                break;
            }
            case GraphOp::BrightContrast: {
                const float a = 1.f + f(2), b = f(1) - f(2) * 0.5f;
                const Color c = in(0) * a + Color(b);
                r = {std::max(c.r, 0.f), std::max(c.g, 0.f), std::max(c.b, 0.f)};
                break;
            }
            case GraphOp::HueSaturation: {
                Color hsv = rgb_to_hsv(in(4));
                const float h = hsv.r + f(0) + 0.5f;
                hsv.r = h - std::floor(h);
                hsv.g = std::clamp(hsv.g * f(1), 0.f, 1.f);
                hsv.b *= f(2);
                const Color c = lerp(in(4), hsv_to_rgb(hsv), f(3));
                r = {std::max(c.r, 0.f), std::max(c.g, 0.f), std::max(c.b, 0.f)};
                break;
            }
            case GraphOp::MapRange: {
                const float value = f(0), from_min = f(1), from_max = f(2), to_min = f(3), to_max = f(4), steps = f(5);
                float result = 0.f;
                if (from_max != from_min) {
                    float factor = (value - from_min) / (from_max - from_min);
                    switch (GraphRange(n.mode)) {
                        case GraphRange::Linear:
                            break;
                        case GraphRange::Stepped:
                            factor = steps > 0.f ? std::floor(factor * (steps + 1.f)) / steps : 0.f;
                            break;
                        case GraphRange::SmoothStep:
                            factor = from_min > from_max ? 1.f - smoothstep(from_max, from_min, value)
                                                         : smoothstep(from_min, from_max, value);
                            break;
                        case GraphRange::SmootherStep:
                            factor = from_min > from_max ? 1.f - smootherstep(from_max, from_min, value)
                                                         : smootherstep(from_min, from_max, value);
                            break;
                    }
                    result = to_min + factor * (to_max - to_min);
                }
                if (n.clamp) result = std::clamp(result, std::min(to_min, to_max), std::max(to_min, to_max));
                r = grey(result);
                break;
            }
            case GraphOp::Separate: {  // modes 0-2: r, g, b; 3-5: HSV's h, s, v; 6-8: HSL's h, s, l
                const Color c = n.mode < 3 ? in(0) : n.mode < 6 ? rgb_to_hsv(in(0)) : rgb_to_hsl(in(0));
                r = grey(c[n.mode % 3]);
                break;
            }
            case GraphOp::Combine: {  // modes: rgb, hsv, hsl
                const Color c{f(0), f(1), f(2)};
                r = n.mode == 0 ? c : n.mode == 1 ? hsv_to_rgb(c) : hsl_to_rgb(c);
                break;
            }
            case GraphOp::Luminance:
                r = grey(luminance(in(0)));
                break;
            case GraphOp::Average:
                r = grey((in(0).r + in(0).g + in(0).b) / 3.f);
                break;
            case GraphOp::Ramp:
                r = table_lookup(n.table.data(), f(0), n.mode == 0);
                break;
            case GraphOp::Curves: {
                const float t = f(0);
                const Color c = n.mode == 0 ? in(1) : grey(f(1));
                const float scale = 1.f / (n.domain[1] - n.domain[0]);
                Color curved;
                for (int k = 0; k < 3; ++k)
                    curved[k] =
                        curve_lookup(n.table.data(), (c[k] - n.domain[0]) * scale, n.extrapolate, n.mode == 0 ? k : 0);
                r = c * (1.f - t) + curved * t;
                break;
            }
            case GraphOp::Checker: {
                const float fac = checker(as_vec(in(0)) * f(3));
                r = n.mode == 1 ? grey(fac) : fac == 1.f ? in(1) : in(2);
                break;
            }
            case GraphOp::Noise: {
                const float scale = f(2);
                const Vec3 v = as_vec(in(0)) * scale;
                const float p4[4] = {v.x, v.y, v.z, f(1) * scale};
                NoiseParams params;
                params.dimensions = n.dimensions;
                params.type = NoiseType(n.mode);
                params.normalize = n.normalize;
                params.detail = f(3), params.roughness = f(4), params.lacunarity = f(5);
                params.offset = f(6), params.gain = f(7), params.distortion = f(8);
                Color colour;
                const float fac = noise_texture(p4, params, n.output == 1 ? &colour : nullptr);
                r = n.output == 1 ? colour : grey(fac);
                break;
            }
            case GraphOp::Voronoi: {
                const Vec3 v = as_vec(in(0));
                const float p4[4] = {v.x, v.y, v.z, f(1)};
                VoronoiParams params;
                params.dimensions = n.dimensions;
                params.feature = VoronoiFeature(n.mode);
                params.metric = n.metric;
                params.generation = n.generation;
                params.normalize = n.normalize;
                params.scale = f(2), params.detail = f(3), params.roughness = f(4), params.lacunarity = f(5);
                params.smoothness = f(6), params.exponent = f(7), params.randomness = f(8);
                const VoronoiResult t = voronoi_texture(p4, params);
                switch (GraphVoronoiOutput(n.output)) {
                    case GraphVoronoiOutput::Distance:
                        r = grey(t.distance);
                        break;
                    case GraphVoronoiOutput::Color:
                        r = t.color;
                        break;
                    case GraphVoronoiOutput::Position:
                        r = Color(t.position[0], t.position[1], t.position[2]);
                        break;
                    case GraphVoronoiOutput::W:
                        r = grey(t.position[3]);
                        break;
                    case GraphVoronoiOutput::Radius:
                        r = grey(t.radius);
                        break;
                }
                break;
            }
            case GraphOp::WhiteNoise: {
                const Vec3 v = as_vec(in(0));
                const float p4[4] = {v.x, v.y, v.z, f(1)};
                Color colour;
                const float value = white_noise(p4, n.dimensions, n.output == 1 ? &colour : nullptr);
                r = n.output == 1 ? colour : grey(value);
                break;
            }
            case GraphOp::Brick: {
                BrickLayout layout = n.brick;
                layout.mortar_size = f(5), layout.mortar_smooth = f(6), layout.bias = f(7);
                layout.brick_width = f(8), layout.row_height = f(9);
                layout.clamp_smooth = n.generation != VoronoiGeneration::Blender3;
                float tint, mortar;
                brick_texture(as_vec(in(0)) * f(4), layout, tint, mortar);
                if (n.output == 1) {
                    r = grey(mortar);
                } else {
                    const Color brick = mortar != 1.f ? in(1) * (1.f - tint) + in(2) * tint : in(1);
                    r = brick * (1.f - mortar) + in(3) * mortar;
                }
                break;
            }
            case GraphOp::ObjectInfo: {
                static const ObjectInfo neutral;
                const ObjectInfo& o = p.object_info ? *p.object_info : neutral;
                switch (GraphObjectInfo(n.mode)) {
                    case GraphObjectInfo::Location:
                        r = Color(o.location.x, o.location.y, o.location.z);
                        break;
                    case GraphObjectInfo::Color:
                        r = o.color;
                        break;
                    case GraphObjectInfo::Alpha:
                        r = grey(o.alpha);
                        break;
                    case GraphObjectInfo::Index:
                        r = grey(o.pass_index);
                        break;
                    case GraphObjectInfo::Random:
                        r = grey(o.random);
                        break;
                }
                break;
            }
            case GraphOp::Attribute:
                r = p.attributes.read(n.name, AttributeOutput(n.output));
                break;
            case GraphOp::Blackbody: {
                const Color c = blackbody_rec709(f(0));
                r = {std::max(c.r, 0.f), std::max(c.g, 0.f), std::max(c.b, 0.f)};
                break;
            }
            case GraphOp::Magic: {
                const Color c = magic_texture(as_vec(in(0)), f(1), n.mode, f(2));
                r = n.output == 1 ? grey((c.r + c.g + c.b) * (1.f / 3.f)) : c;
                break;
            }
            case GraphOp::VectorMath: {
                float value = 0.f;
                const Vec3 v = graph_vector_math(GraphVectorMath(n.mode), as_vec(in(0)), as_vec(in(1)), as_vec(in(2)),
                                                 f(3), &value);
                r = n.output == 1 ? grey(value) : as_color(v);
                break;
            }
        }
        out[i] = r;
    }
    return out[nodes_.size() - 1];
}

}  // namespace adrrs
