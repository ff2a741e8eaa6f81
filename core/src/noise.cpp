#include "noise.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace adrrs {

namespace {

uint32_t rotate_left(uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }

// Lookup3's mixing of three state words (before the last key).
void lookup3_mix(uint32_t& a, uint32_t& b, uint32_t& c) {
    a -= c, a ^= rotate_left(c, 4), c += b;
    b -= a, b ^= rotate_left(a, 6), a += c;
    c -= b, c ^= rotate_left(b, 8), b += a;
    a -= c, a ^= rotate_left(c, 16), c += b;
    b -= a, b ^= rotate_left(a, 19), a += c;
    c -= b, c ^= rotate_left(b, 4), b += a;
}

// Lookup3's final avalanche: c is the hash.
void lookup3_final(uint32_t& a, uint32_t& b, uint32_t& c) {
    c ^= b, c -= rotate_left(b, 14);
    a ^= c, a -= rotate_left(c, 11);
    b ^= a, b -= rotate_left(a, 25);
    c ^= b, c -= rotate_left(b, 16);
    a ^= c, a -= rotate_left(c, 4);
    b ^= a, b -= rotate_left(a, 14);
    c ^= b, c -= rotate_left(b, 24);
}

uint32_t float_bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

// A hash as a float in [0, 1] (Blender divides by 2^32 as a float: 0xFFFFFFFF rounds to it).
float hash_to_unit(uint32_t h) { return float(h) * (1.f / 4294967296.f); }

float fade(float t) { return t * t * t * (t * (t * 6.f - 15.f) + 10.f); }

// The dot product of the offset d from a lattice corner with one of Blender's gradient directions there,
// picked by the corner's hash: 1D slopes +-1..8, 2D the 8 directions (+-1, +-2) and (+-2, +-1), 3D Perlin's
// 12 cube edges (4 repeated), 4D the 32 edges of a tesseract.
float gradient(uint32_t hash, const float* d, int dims) {
    auto signed_by = [](float v, uint32_t bit) { return bit ? -v : v; };
    switch (dims) {
        case 1: {
            const uint32_t h = hash & 15;
            return signed_by(float(1 + (h & 7)), h & 8) * d[0];
        }
        case 2: {
            const uint32_t h = hash & 7;
            const float u = h < 4 ? d[0] : d[1], v = 2.f * (h < 4 ? d[1] : d[0]);
            return signed_by(u, h & 1) + signed_by(v, h & 2);
        }
        case 3: {
            const uint32_t h = hash & 15;
            const float u = h < 8 ? d[0] : d[1];
            const float v = h < 4 ? d[1] : (h == 12 || h == 14) ? d[0] : d[2];
            return signed_by(u, h & 1) + signed_by(v, h & 2);
        }
        default: {
            const uint32_t h = hash & 31;
            const float u = h < 24 ? d[0] : d[1], v = h < 16 ? d[1] : d[2], s = h < 8 ? d[2] : d[3];
            return signed_by(u, h & 1) + signed_by(v, h & 2) + signed_by(s, h & 4);
        }
    }
}

// Improved Perlin noise: the corners' gradient values blended with the quintic fade, x first, then y, z, w.
float perlin(const float* p, int dims) {
    int32_t cell[4];
    float frac[4], weight[4];
    for (int k = 0; k < dims; ++k) {
        const float f = std::floor(p[k]);
        cell[k] = int32_t(f);
        frac[k] = p[k] - f;
        weight[k] = fade(frac[k]);
    }
    float corner[16];
    const int corners = 1 << dims;
    for (int c = 0; c < corners; ++c) {
        uint32_t keys[4];
        float d[4];
        for (int k = 0; k < dims; ++k) {
            const int bit = (c >> k) & 1;  // bit k of the corner index: the +1 side along axis k
            keys[k] = uint32_t(cell[k]) + uint32_t(bit);
            d[k] = frac[k] - float(bit);
        }
        corner[c] = gradient(lattice_hash(keys, dims), d, dims);
    }
    for (int k = 0, n = corners; k < dims; ++k, n >>= 1)  // each pass halves the corners along one axis
        for (int c = 0; c < n / 2; ++c) corner[c] = (1.f - weight[k]) * corner[2 * c] + weight[k] * corner[2 * c + 1];
    return corner[0];
}

// Blender's per-dimension factors that bring Perlin noise to about [-1, 1].
constexpr float kNoiseScale[5] = {0.f, 0.25f, 0.6616f, 0.9820f, 0.8344f};

struct Point {
    float c[4];
    int dims;
    Point scaled(float s) const {
        Point q = *this;
        for (int k = 0; k < dims; ++k) q.c[k] *= s;
        return q;
    }
    float noise() const { return signed_noise(c, dims); }
};

// Blender's seed offsets in [100, 200] that decorrelate the distortion and colour channels: one hashed
// float in 1D, else one hashed (seed, axis) pair per axis.
Point seed_offset(const Point& p, float seed) {
    Point q = p;
    for (int k = 0; k < p.dims; ++k) {
        uint32_t keys[2] = {float_bits(seed), float_bits(float(k))};
        q.c[k] = p.c[k] + 100.f + hash_to_unit(lattice_hash(keys, p.dims == 1 ? 1 : 2)) * 100.f;
    }
    return q;
}

float fractal(Point p, const NoiseParams& n) {
    const int octaves = int(n.detail);
    const float remainder = n.detail - std::floor(n.detail);
    switch (n.type) {
        case NoiseType::FBM: {
            float scale = 1.f, amp = 1.f, max_amp = 0.f, sum = 0.f;
            for (int i = 0; i <= octaves; ++i) {
                sum += p.scaled(scale).noise() * amp;
                max_amp += amp;
                amp *= n.roughness;
                scale *= n.lacunarity;
            }
            if (remainder != 0.f) {
                const float sum2 = sum + p.scaled(scale).noise() * amp;
                const float a = n.normalize ? 0.5f * sum / max_amp + 0.5f : sum;
                const float b = n.normalize ? 0.5f * sum2 / (max_amp + amp) + 0.5f : sum2;
                return a + remainder * (b - a);
            }
            return n.normalize ? 0.5f * sum / max_amp + 0.5f : sum;
        }
        case NoiseType::Multifractal: {
            float value = 1.f, power = 1.f;
            for (int i = 0; i <= octaves; ++i) {
                value *= power * p.noise() + 1.f;
                power *= n.roughness;
                p = p.scaled(n.lacunarity);
            }
            if (remainder != 0.f) value *= remainder * power * p.noise() + 1.f;
            return value;
        }
        case NoiseType::HeteroTerrain: {
            float power = n.roughness;
            float value = n.offset + p.noise();
            p = p.scaled(n.lacunarity);
            for (int i = 1; i <= octaves; ++i) {
                value += (p.noise() + n.offset) * power * value;
                power *= n.roughness;
                p = p.scaled(n.lacunarity);
            }
            if (remainder != 0.f) value += remainder * (p.noise() + n.offset) * power * value;
            return value;
        }
        case NoiseType::HybridMultifractal: {
            float power = 1.f, value = 0.f, weight = 1.f;
            for (int i = 0; weight > 0.001f && i <= octaves; ++i) {
                weight = std::min(weight, 1.f);
                const float signal = (p.noise() + n.offset) * power;
                power *= n.roughness;
                value += weight * signal;
                weight *= n.gain * signal;
                p = p.scaled(n.lacunarity);
            }
            if (remainder != 0.f && weight > 0.001f)
                value += remainder * std::min(weight, 1.f) * (p.noise() + n.offset) * power;
            return value;
        }
        case NoiseType::RidgedMultifractal: {
            // Blender ignores the fractional part of the detail here.
            float power = n.roughness;
            float signal = n.offset - std::fabs(p.noise());
            signal *= signal;
            float value = signal;
            for (int i = 1; i <= octaves; ++i) {
                p = p.scaled(n.lacunarity);
                const float weight = std::clamp(signal * n.gain, 0.f, 1.f);
                signal = n.offset - std::fabs(p.noise());
                signal *= signal * weight;
                value += signal * power;
                power *= n.roughness;
            }
            return value;
        }
    }
    return 0.f;
}

}  // namespace

uint32_t lattice_hash(const uint32_t* keys, int n) {
    uint32_t a, b, c;
    a = b = c = 0xdeadbeefu + (uint32_t(n) << 2) + 13u;
    switch (n) {
        case 1:
            a += keys[0];
            break;
        case 2:
            a += keys[0], b += keys[1];
            break;
        case 3:
            a += keys[0], b += keys[1], c += keys[2];
            break;
        default:
            a += keys[0], b += keys[1], c += keys[2];
            lookup3_mix(a, b, c);
            a += keys[3];
            break;
    }
    lookup3_final(a, b, c);
    return c;
}

float signed_noise(const float* p, int dims) {
    float q[4];
    for (int k = 0; k < dims; ++k) {
        if (!std::isfinite(p[k])) return 0.f;
        // Blender repeats the noise every 100000 units against float precision loss (and shifts by half a
        // cell beyond a million, where the fraction is always 0); below that this changes nothing.
        q[k] = std::fmod(p[k], 100000.f) + (std::fabs(p[k]) >= 1000000.f ? 0.5f : 0.f);
    }
    return kNoiseScale[dims] * perlin(q, dims);
}

float hash_floats(const float* keys, int n) {
    uint32_t bits[4];
    for (int k = 0; k < n; ++k) bits[k] = float_bits(keys[k]);
    return hash_to_unit(lattice_hash(bits, n));
}

Color hash_floats_to_colour(const float* f, int dims) {
    if (dims == 4) {
        const float second[4] = {f[2], f[0], f[3], f[1]}, third[4] = {f[3], f[2], f[1], f[0]};
        return {hash_floats(f, 4), hash_floats(second, 4), hash_floats(third, 4)};
    }
    float keys[4] = {f[0], dims > 1 ? f[1] : 0.f, dims > 2 ? f[2] : 0.f, 0.f};
    Color out;
    out[0] = hash_floats(keys, dims);
    for (int seed = 1; seed <= 2; ++seed) {
        keys[dims] = float(seed);
        out[seed] = hash_floats(keys, dims + 1);
    }
    return out;
}

float white_noise(const float p[4], int dims, Color* colour) {
    const float* coords = dims == 1 ? p + 3 : p;  // 1D: w; 2D: x y; 3D: x y z; 4D: x y z w
    if (colour) *colour = hash_floats_to_colour(coords, dims);
    return colour ? (*colour)[0] : hash_floats(coords, dims);
}

namespace {
// Blender's brick shade: an integer hash (as Blender Internal had it) to [0, 1).
float brick_noise(uint32_t n) {
    n = (n + 1013u) & 0x7fffffffu;
    n = (n >> 13) ^ n;
    const uint32_t nn = (n * (n * n * 60493u + 19990303u) + 1376312589u) & 0x7fffffffu;
    return 0.5f * (float(nn) / 1073741824.f);
}

int floor_int(float x) { return truncate_to_int(std::floor(x)); }
}  // namespace

void brick_texture(Vec3 p, const BrickLayout& b, float& tint, float& mortar) {
    tint = mortar = 0.f;
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
    const int row = floor_int(p.y / b.row_height);
    float width = b.brick_width, offset = 0.f;
    if (b.offset_frequency != 0 && b.squash_frequency != 0) {
        // C's remainder, negative rows included (Blender's): every n-th row from row 0 is squashed / offset.
        width *= (row % b.squash_frequency) != 0 ? 1.f : b.squash;
        offset = (row % b.offset_frequency) != 0 ? 0.f : width * b.offset;
    }
    const int brick = floor_int((p.x + offset) / width);
    const float x = (p.x + offset) - width * float(brick);
    const float y = p.y - b.row_height * float(row);
    tint = std::clamp(brick_noise((uint32_t(row) << 16) + (uint32_t(brick) & 0xFFFFu)) + b.bias, 0.f, 1.f);
    float edge = std::min(std::min(x, y), std::min(width - x, b.row_height - y));
    if (edge >= b.mortar_size) {
        mortar = 0.f;
    } else if (b.mortar_smooth == 0.f) {
        mortar = 1.f;
    } else {
        edge = 1.f - edge / b.mortar_size;
        const float t = edge / b.mortar_smooth, tt = t * t;
        mortar = b.clamp_smooth && t <= 0.f ? 0.f : b.clamp_smooth && t >= 1.f ? 1.f : 3.f * tt - 2.f * tt * t;
    }
}

Color magic_texture(Vec3 p, float scale, int depth, float distortion) {
    constexpr float kTwoPi = 6.28318530717958647692f;
    // Blender folds each coordinate into (-2 pi, 2 pi) first (against precision loss and Inf).
    const float px = std::fmod(p.x, kTwoPi), py = std::fmod(p.y, kTwoPi), pz = std::fmod(p.z, kTwoPi);
    float x = std::sin((px + py + pz) * 5.f * scale);
    float y = std::cos((-px + py - pz) * 5.f * scale);
    float z = -std::cos((-px - py + pz) * 5.f * scale);
    const float d = distortion;
    if (depth > 0) {
        x *= d, y *= d, z *= d;
        y = -std::cos(x - y + z) * d;
    }
    // The folds of depths 2 to 10, in Blender's order (each one's result times the distortion).
    for (int level = 2; level <= std::min(depth, 10); ++level) {
        switch (level) {
            case 2:
                x = std::cos(x - y - z) * d;
                break;
            case 3:
                z = std::sin(-x - y - z) * d;
                break;
            case 4:
                x = -std::cos(-x + y - z) * d;
                break;
            case 5:
                y = -std::sin(-x + y + z) * d;
                break;
            case 6:
                y = -std::cos(-x + y + z) * d;
                break;
            case 7:
                x = std::cos(x + y + z) * d;
                break;
            case 8:
                z = std::sin(x + y - z) * d;
                break;
            case 9:
                x = -std::cos(-x - y + z) * d;
                break;
            default:
                y = -std::sin(x - y + z) * d;
                break;
        }
    }
    if (d != 0.f) x /= 2.f * d, y /= 2.f * d, z /= 2.f * d;
    return {0.5f - x, 0.5f - y, 0.5f - z};
}

float noise_texture(const float p4[4], const NoiseParams& params, Color* color) {
    NoiseParams n = params;
    n.detail = std::clamp(std::isfinite(n.detail) ? n.detail : 0.f, 0.f, 15.f);
    n.roughness = std::max(n.roughness, 0.f);
    Point p{{0.f, 0.f, 0.f, 0.f}, std::clamp(n.dimensions, 1, 4)};
    if (p.dims == 1)
        p.c[0] = p4[3];
    else
        for (int k = 0; k < p.dims; ++k) p.c[k] = p4[k];
    if (n.distortion != 0.f) {
        Point distorted = p;
        for (int k = 0; k < p.dims; ++k) distorted.c[k] += seed_offset(p, float(k)).noise() * n.distortion;
        p = distorted;
    }
    const float value = fractal(p, n);
    if (color)
        *color = Color(value, fractal(seed_offset(p, float(p.dims)), n), fractal(seed_offset(p, float(p.dims + 1)), n));
    return value;
}

}  // namespace adrrs
