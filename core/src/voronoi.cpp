#include "voronoi.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>

#include "noise.h"

namespace adrrs {

namespace {

template <int D>
using Vec = std::array<float, D>;

// A cell of the lattice: its float coordinates (what lookup3 hashes) and integer ones (what PCG hashes).
template <int D>
struct Cell {
    Vec<D> f;
    std::array<int32_t, D> i;
};

int32_t wrap_add(int32_t a, int32_t b) { return int32_t(uint32_t(a) + uint32_t(b)); }

float unit_lookup3(std::initializer_list<float> keys) { return hash_floats(keys.begin(), int(keys.size())); }

// PCG 2D to 4D (Jarzynski and Olano 2020) on signed lanes, Blender's variant: wrapping arithmetic, an
// arithmetic shift, the sign bit cleared at the end.
uint32_t shift_mix(uint32_t v) { return v ^ uint32_t(int32_t(v) >> 16); }

std::array<uint32_t, 4> pcg(const int32_t* key, int d) {
    std::array<uint32_t, 4> v{};
    for (int k = 0; k < d; ++k) v[size_t(k)] = uint32_t(key[k]) * 1664525u + 1013904223u;
    auto mix = [&] {
        if (d == 2) {
            v[0] += v[1] * 1664525u;
            v[1] += v[0] * 1664525u;
        } else if (d == 3) {
            v[0] += v[1] * v[2];
            v[1] += v[2] * v[0];
            v[2] += v[0] * v[1];
        } else {
            v[0] += v[1] * v[3];
            v[1] += v[2] * v[0];
            v[2] += v[0] * v[1];
            v[3] += v[1] * v[2];
        }
    };
    mix();
    for (int k = 0; k < d; ++k) v[size_t(k)] = shift_mix(v[size_t(k)]);
    mix();
    for (int k = 0; k < d; ++k) v[size_t(k)] &= 0x7FFFFFFFu;
    return v;
}

float unit_pcg(uint32_t h) { return float(int32_t(h)) * (1.f / 2147483648.f); }

bool uses_pcg(int d, VoronoiGeneration g) { return d > 1 && g == VoronoiGeneration::Blender5; }

// The cell's point, as an offset in [0, 1]^D from its corner (before the randomness).
template <int D>
Vec<D> cell_jitter(const Cell<D>& c, VoronoiGeneration g) {
    Vec<D> out;
    if (uses_pcg(D, g)) {
        const auto h = pcg(c.i.data(), D);
        for (int k = 0; k < D; ++k) out[size_t(k)] = unit_pcg(h[size_t(k)]);
        return out;
    }
    const Vec<D>& f = c.f;
    if constexpr (D == 1) {
        out = {unit_lookup3({f[0]})};
    } else if constexpr (D == 2) {
        out = {unit_lookup3({f[0], f[1]}), unit_lookup3({f[0], f[1], 1.f})};
    } else if constexpr (D == 3) {
        out = {unit_lookup3({f[0], f[1], f[2]}), unit_lookup3({f[0], f[1], f[2], 1.f}),
               unit_lookup3({f[0], f[1], f[2], 2.f})};
    } else {
        out = {unit_lookup3({f[0], f[1], f[2], f[3]}), unit_lookup3({f[3], f[0], f[1], f[2]}),
               unit_lookup3({f[2], f[3], f[0], f[1]}), unit_lookup3({f[1], f[2], f[3], f[0]})};
    }
    return out;
}

// The cell's colour (the Color output).
template <int D>
Color cell_colour(const Cell<D>& c, VoronoiGeneration g) {
    if (uses_pcg(D, g)) {  // 2D: the 3D hash of (x, y, 0); 4D: the 4D hash's first three
        std::array<uint32_t, 4> h;
        if constexpr (D == 2) {
            const int32_t key[3] = {c.i[0], c.i[1], 0};
            h = pcg(key, 3);
        } else {
            h = pcg(c.i.data(), D);
        }
        return {unit_pcg(h[0]), unit_pcg(h[1]), unit_pcg(h[2])};
    }
    return hash_floats_to_colour(c.f.data(), D);  // the same colour hash as White Noise's
}

template <int D>
float sum_squares(const Vec<D>& a) {
    float s = 0.f;
    for (float x : a) s += x * x;
    return s;
}

template <int D>
Vec<D> minus(const Vec<D>& a, const Vec<D>& b) {
    Vec<D> d;
    for (size_t k = 0; k < size_t(D); ++k) d[k] = a[k] - b[k];
    return d;
}

// The metric's distance, and a cheaper value ordered as it is (for the searches).
template <int D>
float metric_distance(const Vec<D>& a, const Vec<D>& b, const VoronoiParams& p, bool bound) {
    const Vec<D> d = minus<D>(a, b);
    if (D == 1) return std::fabs(d[0]);  // every metric is |a - b| on a line
    float s = 0.f;
    switch (p.metric) {
        case VoronoiMetric::Euclidean:
            s = sum_squares<D>(d);
            return bound ? s : std::sqrt(s);
        case VoronoiMetric::Manhattan:
            for (float x : d) s += std::fabs(x);
            return s;
        case VoronoiMetric::Chebychev:
            for (float x : d) s = std::max(s, std::fabs(x));
            return s;
        case VoronoiMetric::Minkowski:
            for (float x : d) s += std::pow(std::fabs(x), p.exponent);
            return bound ? s : std::pow(s, 1.f / p.exponent);
    }
    return 0.f;
}

float mix(float a, float b, float t) { return a + t * (b - a); }

float smoothstep01(float x) {
    if (x < 0.f) return 0.f;
    if (x >= 1.f) return 1.f;
    return (3.f - 2.f * x) * (x * x);
}

// One octave's result in the lattice's units.
struct Octave {
    float distance = 0.f;
    Color color{0.f};
    Vec<4> position{0.f, 0.f, 0.f, 0.f};
};

template <int D>
Vec<4> as_position(const Vec<D>& v) {
    if constexpr (D == 1) return {0.f, 0.f, 0.f, v[0]};
    Vec<4> out{0.f, 0.f, 0.f, 0.f};
    for (size_t k = 0; k < size_t(D); ++k) out[k] = v[k];
    return out;
}

// The point at the lattice position `coord`: its cell and where in it.
template <int D>
struct Local {
    Vec<D> cell_f, local;
    std::array<int32_t, D> cell_i;
    explicit Local(const Vec<D>& coord) {
        for (size_t k = 0; k < size_t(D); ++k) {
            cell_f[k] = std::floor(coord[k]);
            local[k] = coord[k] - cell_f[k];
            cell_i[k] = truncate_to_int(cell_f[k]);
        }
    }
    // The neighbour at `offset` cells away.
    Cell<D> at(const std::array<int, D>& offset) const {
        Cell<D> c;
        for (size_t k = 0; k < size_t(D); ++k) {
            c.f[k] = cell_f[k] + float(offset[k]);
            c.i[k] = wrap_add(cell_i[k], offset[k]);
        }
        return c;
    }
    // The neighbour's point relative to this cell's corner.
    Vec<D> point(const std::array<int, D>& offset, const VoronoiParams& p) const {
        const Vec<D> j = cell_jitter<D>(at(offset), p.generation);
        Vec<D> out;
        for (size_t k = 0; k < size_t(D); ++k) out[k] = float(offset[k]) + j[k] * p.randomness;
        return out;
    }
};

// Calls f(offset) for every offset in [-r, r]^D, x fastest (Blender's loop order: Smooth F1 depends on it).
template <int D, typename F>
void for_neighbours(int r, F&& f, const std::array<int, D>& centre = {}) {
    const int side = 2 * r + 1;
    int count = 1;
    for (int k = 0; k < D; ++k) count *= side;
    for (int n = 0; n < count; ++n) {
        std::array<int, D> o;
        int m = n;
        for (size_t k = 0; k < size_t(D); ++k, m /= side) o[k] = centre[k] + m % side - r;
        f(o);
    }
}

// Blender 3's searches start from 8 (nothing farther is found), Blender 4's from the largest float.
float search_start(const VoronoiParams& p) { return p.generation == VoronoiGeneration::Blender3 ? 8.f : FLT_MAX; }

template <int D>
Octave f1(const VoronoiParams& p, const Vec<D>& coord) {
    const Local<D> l(coord);
    // Blender 4+ orders by the cheaper bound (the same order), Blender 3 by the distance itself.
    const bool bound = p.generation != VoronoiGeneration::Blender3;
    float best = search_start(p);
    std::array<int, D> best_offset{};
    Vec<D> best_point{};
    for_neighbours<D>(1, [&](const std::array<int, D>& o) {
        const Vec<D> q = l.point(o, p);
        const float d = metric_distance<D>(q, l.local, p, bound);
        if (d < best) best = d, best_offset = o, best_point = q;
    });
    Octave out;
    out.distance = bound ? metric_distance<D>(best_point, l.local, p, false) : best;
    out.color = cell_colour<D>(l.at(best_offset), p.generation);
    Vec<D> at;
    for (size_t k = 0; k < size_t(D); ++k) at[k] = best_point[k] + l.cell_f[k];
    out.position = as_position<D>(at);
    return out;
}

template <int D>
Octave smooth_f1(const VoronoiParams& p, const Vec<D>& coord) {
    const Local<D> l(coord);
    const bool blender3 = p.generation == VoronoiGeneration::Blender3;
    float distance = blender3 ? 8.f : 0.f;
    Color colour(0.f);
    Vec<D> position{};
    bool first = true;
    for_neighbours<D>(2, [&](const std::array<int, D>& o) {
        const Vec<D> q = l.point(o, p);
        const float d = metric_distance<D>(q, l.local, p, false);
        // Blender 4+ takes the first point whole; Blender 3 blends it with its starting distance of 8.
        const float h = first && !blender3 ? 1.f : smoothstep01(0.5f + 0.5f * (distance - d) / p.smoothness);
        first = false;
        float correction = p.smoothness * h * (1.f - h);
        distance = mix(distance, d, h) - correction;
        correction /= 1.f + 3.f * p.smoothness;
        const Color c = cell_colour<D>(l.at(o), p.generation);
        for (int k = 0; k < 3; ++k) colour[k] = mix(colour[k], c[k], h) - correction;
        for (size_t k = 0; k < size_t(D); ++k) position[k] = mix(position[k], q[k], h) - correction;
    });
    Octave out;
    out.distance = distance;
    out.color = colour;
    for (size_t k = 0; k < size_t(D); ++k) position[k] = l.cell_f[k] + position[k];
    out.position = as_position<D>(position);
    return out;
}

template <int D>
Octave f2(const VoronoiParams& p, const Vec<D>& coord) {
    const Local<D> l(coord);
    float d1 = search_start(p), d2 = d1;
    std::array<int, D> o1{}, o2{};
    Vec<D> q1{}, q2{};
    for_neighbours<D>(1, [&](const std::array<int, D>& o) {
        const Vec<D> q = l.point(o, p);
        const float d = metric_distance<D>(q, l.local, p, false);
        if (d < d1) {
            d2 = d1, o2 = o1, q2 = q1;
            d1 = d, o1 = o, q1 = q;
        } else if (d < d2) {
            d2 = d, o2 = o, q2 = q;
        }
    });
    Octave out;
    out.distance = d2;
    out.color = cell_colour<D>(l.at(o2), p.generation);
    for (size_t k = 0; k < size_t(D); ++k) q2[k] += l.cell_f[k];
    out.position = as_position<D>(q2);
    return out;
}

// The distance to the nearest edge between two cells' regions (Euclidean whatever the metric, as in
// Blender): the nearest point first, then the bisector planes between it and each other point.
template <int D>
float distance_to_edge(const VoronoiParams& p, const Vec<D>& coord) {
    const Local<D> l(coord);
    if constexpr (D == 1) {
        const float mid = cell_jitter<1>(l.at({0}), p.generation)[0] * p.randomness;
        const float left = -1.f + cell_jitter<1>(l.at({-1}), p.generation)[0] * p.randomness;
        const float right = 1.f + cell_jitter<1>(l.at({1}), p.generation)[0] * p.randomness;
        return std::min(std::fabs((mid + left) / 2.f - l.local[0]), std::fabs((mid + right) / 2.f - l.local[0]));
    } else {
        Vec<D> to_closest{};
        float best = search_start(p);
        for_neighbours<D>(1, [&](const std::array<int, D>& o) {
            const Vec<D> v = minus<D>(l.point(o, p), l.local);
            const float d = sum_squares<D>(v);
            if (d < best) best = d, to_closest = v;
        });
        best = search_start(p);
        for_neighbours<D>(1, [&](const std::array<int, D>& o) {
            const Vec<D> v = minus<D>(l.point(o, p), l.local);
            const Vec<D> across = minus<D>(v, to_closest);
            const float len2 = sum_squares<D>(across);
            if (len2 > 0.0001f) {
                const float len = std::sqrt(len2);
                float along = 0.f;
                for (size_t k = 0; k < size_t(D); ++k) along += (to_closest[k] + v[k]) / 2.f * (across[k] / len);
                best = std::min(best, along);
            }
        });
        return best;
    }
}

// Half the distance from the nearest point to its own nearest point (Euclidean).
template <int D>
float n_sphere_radius(const VoronoiParams& p, const Vec<D>& coord) {
    const Local<D> l(coord);
    Vec<D> closest{};
    std::array<int, D> closest_offset{};
    float best = search_start(p);
    for_neighbours<D>(1, [&](const std::array<int, D>& o) {
        const Vec<D> q = l.point(o, p);
        const float d = sum_squares<D>(minus<D>(q, l.local));
        if (d < best) best = d, closest = q, closest_offset = o;
    });
    best = search_start(p);
    Vec<D> second{};
    for_neighbours<D>(
        1,
        [&](const std::array<int, D>& o) {
            if (o == closest_offset) return;
            const Vec<D> q = l.point(o, p);
            const float d = sum_squares<D>(minus<D>(closest, q));
            if (d < best) best = d, second = q;
        },
        closest_offset);
    return std::sqrt(sum_squares<D>(minus<D>(second, closest))) / 2.f;
}

template <int D>
Vec<D> scaled(const Vec<D>& v, float s) {
    Vec<D> out;
    for (size_t k = 0; k < size_t(D); ++k) out[k] = v[k] * s;
    return out;
}

// Blender 4's octaves: fBM's sum, with the position blended from octave to octave instead of summed.
template <int D>
Octave fractal(const VoronoiParams& p, const Vec<D>& coord, float max_distance) {
    float amplitude = 1.f, max_amplitude = 0.f, scale = 1.f;
    Octave out;
    const bool single = p.detail == 0.f || p.roughness == 0.f;
    for (int i = 0; float(i) <= std::ceil(p.detail); ++i) {
        const Vec<D> at = scaled<D>(coord, scale);
        const Octave o = p.feature == VoronoiFeature::F2                                ? f2<D>(p, at)
                         : p.feature == VoronoiFeature::SmoothF1 && p.smoothness != 0.f ? smooth_f1<D>(p, at)
                                                                                        : f1<D>(p, at);
        if (single) {
            max_amplitude = 1.f;
            out = o;
            break;
        }
        if (float(i) <= p.detail) {
            max_amplitude += amplitude;
            out.distance += o.distance * amplitude;
            out.color += o.color * amplitude;
            for (size_t k = 0; k < 4; ++k) out.position[k] = mix(out.position[k], o.position[k] / scale, amplitude);
            scale *= p.lacunarity;
            amplitude *= p.roughness;
        } else {
            const float remainder = p.detail - std::floor(p.detail);
            if (remainder != 0.f) {
                max_amplitude = mix(max_amplitude, max_amplitude + amplitude, remainder);
                out.distance = mix(out.distance, out.distance + o.distance * amplitude, remainder);
                for (int k = 0; k < 3; ++k)
                    out.color[k] = mix(out.color[k], out.color[k] + o.color[k] * amplitude, remainder);
                for (size_t k = 0; k < 4; ++k)
                    out.position[k] =
                        mix(out.position[k], mix(out.position[k], o.position[k] / scale, amplitude), remainder);
            }
        }
    }
    if (p.normalize) {
        out.distance /= max_amplitude * max_distance;
        out.color = out.color / max_amplitude;
    }
    return out;
}

template <int D>
float fractal_distance_to_edge(const VoronoiParams& p, const Vec<D>& coord, float max_distance) {
    float amplitude = 1.f, max_amplitude = max_distance, scale = 1.f, distance = 8.f;
    const bool single = p.detail == 0.f || p.roughness == 0.f;
    for (int i = 0; float(i) <= std::ceil(p.detail); ++i) {
        const float d = distance_to_edge<D>(p, scaled<D>(coord, scale));
        if (single) {
            distance = d;
            break;
        }
        if (float(i) <= p.detail) {
            max_amplitude = mix(max_amplitude, max_distance / scale, amplitude);
            distance = mix(distance, std::min(distance, d / scale), amplitude);
            scale *= p.lacunarity;
            amplitude *= p.roughness;
        } else {
            const float remainder = p.detail - std::floor(p.detail);
            if (remainder != 0.f) {
                const float lerp_amplitude = mix(max_amplitude, max_distance / scale, amplitude);
                max_amplitude = mix(max_amplitude, lerp_amplitude, remainder);
                const float lerp_distance = mix(distance, std::min(distance, d / scale), amplitude);
                distance = mix(distance, std::min(distance, lerp_distance), remainder);
            }
        }
    }
    return p.normalize ? distance / max_amplitude : distance;
}

template <int D>
VoronoiResult texture(const Vec<D>& coord, const VoronoiParams& p) {
    VoronoiResult r;
    const float reach = 0.5f + 0.5f * p.randomness;  // the farthest a cell's point lies from its centre, per axis
    switch (p.feature) {
        case VoronoiFeature::DistanceToEdge:
            r.distance = fractal_distance_to_edge<D>(p, coord, reach);
            break;
        case VoronoiFeature::NSphereRadius:
            r.radius = n_sphere_radius<D>(p, coord);
            break;
        default: {
            Vec<D> corner;
            corner.fill(reach);
            const float max_distance =
                metric_distance<D>(Vec<D>{}, corner, p, false) * (p.feature == VoronoiFeature::F2 ? 2.f : 1.f);
            const Octave o = fractal<D>(p, coord, max_distance);
            r.distance = o.distance;
            r.color = o.color;
            for (size_t k = 0; k < 4; ++k) r.position[k] = p.scale != 0.f ? o.position[k] / p.scale : 0.f;
        }
    }
    return r;
}

float finite_or(float x, float fallback) { return std::isfinite(x) ? x : fallback; }

}  // namespace

VoronoiResult voronoi_texture(const float p4[4], const VoronoiParams& params) {
    VoronoiParams p = params;
    p.randomness = std::clamp(finite_or(p.randomness, 0.f), 0.f, 1.f);
    p.smoothness = std::clamp(finite_or(p.smoothness, 0.f) / 2.f, 0.f, 0.5f);
    if (p.generation == VoronoiGeneration::Blender3) {  // one octave, no normalisation
        p.detail = 0.f;
        p.normalize = false;
    }
    p.detail = std::clamp(finite_or(p.detail, 0.f), 0.f, 15.f);
    p.roughness = std::clamp(finite_or(p.roughness, 0.f), 0.f, 1.f);
    float coord[4];
    for (int k = 0; k < 4; ++k) {
        coord[k] = p4[k] * p.scale;
        if (!std::isfinite(coord[k])) return {};  // no lattice cell to find
    }
    switch (p.dimensions) {
        case 1:
            return texture<1>({coord[3]}, p);
        case 2:
            return texture<2>({coord[0], coord[1]}, p);
        case 3:
            return texture<3>({coord[0], coord[1], coord[2]}, p);
        default:
            return texture<4>({coord[0], coord[1], coord[2], coord[3]}, p);
    }
}

}  // namespace adrrs
