// Small vector algebra used throughout the core: 3-vectors, RGB colours, orthonormal frames and affine
// transforms. Single precision everywhere except film accumulation (see film.h).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace adrrs {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.31830988618379067154f;
constexpr float kInfinity = INFINITY;

struct Vec3 {
    float x = 0.f, y = 0.f, z = 0.f;
    Vec3() = default;
    constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
    float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(float s, Vec3 a) { return a * s; }
inline Vec3 operator/(Vec3 a, float s) { return a * (1.f / s); }
inline Vec3& operator+=(Vec3& a, Vec3 b) { return a = a + b; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) { return a / length(a); }
inline bool is_finite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
inline float max_abs_component(Vec3 a) { return std::max({std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}); }

// Linear RGB. Kept distinct from Vec3 so that a direction is never multiplied into a colour by accident.
struct Color {
    float r = 0.f, g = 0.f, b = 0.f;
    Color() = default;
    constexpr Color(float r_, float g_, float b_) : r(r_), g(g_), b(b_) {}
    explicit constexpr Color(float v) : r(v), g(v), b(v) {}
    float mean() const { return (r + g + b) * (1.f / 3.f); }
    float max_component() const { return std::max({r, g, b}); }
    bool is_black() const { return r <= 0.f && g <= 0.f && b <= 0.f; }
    // Exactly zero: what lamp paths test, since a negative lamp (Cycles subtracts it) is not black.
    bool is_zero() const { return r == 0.f && g == 0.f && b == 0.f; }
    float mean_magnitude() const { return (std::fabs(r) + std::fabs(g) + std::fabs(b)) / 3.f; }
    bool is_finite() const { return std::isfinite(r) && std::isfinite(g) && std::isfinite(b); }
    float operator[](int i) const { return i == 0 ? r : (i == 1 ? g : b); }
    float& operator[](int i) { return i == 0 ? r : (i == 1 ? g : b); }
};
inline Color operator+(Color a, Color b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
inline Color operator-(Color a, Color b) { return {a.r - b.r, a.g - b.g, a.b - b.b}; }
inline Color operator*(Color a, Color b) { return {a.r * b.r, a.g * b.g, a.b * b.b}; }
inline Color operator*(Color a, float s) { return {a.r * s, a.g * s, a.b * s}; }
inline Color operator*(float s, Color a) { return a * s; }
inline Color operator/(Color a, float s) { return a * (1.f / s); }
// Rec. 709 luminance: Blender's default working space's weights, what its colour-to-value conversion uses.
inline float luminance(Color c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }
inline Color& operator+=(Color& a, Color b) { return a = a + b; }
inline Color& operator*=(Color& a, Color b) { return a = a * b; }
inline Color& operator*=(Color& a, float s) { return a = a * s; }

// Orthonormal basis around a unit normal (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
struct Frame {
    Vec3 s, t, n;
    explicit Frame(Vec3 normal) : n(normal) {
        const float sign = std::copysign(1.f, n.z);
        const float a = -1.f / (sign + n.z);
        const float b = n.x * n.y * a;
        s = {1.f + sign * n.x * n.x * a, sign * b, -sign * n.x};
        t = {b, sign + n.y * n.y * a, -n.y};
    }
    Vec3 to_world(Vec3 v) const { return s * v.x + t * v.y + n * v.z; }
    Vec3 to_local(Vec3 v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
};

// Affine transform stored as the top three rows of a row-major 4x4 matrix (the layout numpy hands us).
struct Transform {
    float m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

    Vec3 point(Vec3 p) const {
        return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
                m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
                m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
    }
    Vec3 vector(Vec3 v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    float determinant() const {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    }
    // Inverse transpose of the linear part: normals transform with it so they stay perpendicular
    // to surfaces under non-uniform scale. The cofactor matrix is used (the 1/det factor is dropped
    // because normals are renormalised; its sign is kept so mirrored instances keep orientation).
    Transform normal_matrix() const {
        Transform c;
        const float sgn = determinant() < 0.f ? -1.f : 1.f;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
                c.m[i][j] = sgn * (m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]);
            }
        c.m[0][3] = c.m[1][3] = c.m[2][3] = 0.f;
        return c;
    }
};

}  // namespace adrrs
