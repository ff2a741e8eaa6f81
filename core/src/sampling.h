// Sampling routines: each returns the sample together with its pdf so callers never recompute it.
#pragma once

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "math.h"

namespace adrrs {

// A point uniformly distributed on the unit disk (Shirley and Chiu's concentric mapping: neighbouring
// (u1, u2) stay neighbours, so stratified numbers stay stratified).
inline void sample_concentric_disk(float u1, float u2, float& x, float& y) {
    const float a = 2.f * u1 - 1.f, b = 2.f * u2 - 1.f;
    float r = 0.f, phi = 0.f;
    if (a != 0.f || b != 0.f) {
        if (a * a > b * b) {
            r = a;
            phi = (kPi / 4.f) * (b / a);
        } else {
            r = b;
            phi = (kPi / 2.f) - (kPi / 4.f) * (a / b);
        }
    }
    x = r * std::cos(phi);
    y = r * std::sin(phi);
}

// Cosine-weighted direction about +z (Malley's method: the concentric disk lifted to the hemisphere);
// pdf = cos(theta)/pi.
inline Vec3 sample_cosine_hemisphere(float u1, float u2) {
    float x, y;
    sample_concentric_disk(u1, u2, x, y);
    const float z = std::sqrt(std::max(0.f, 1.f - x * x - y * y));
    return {x, y, z};
}

inline float cosine_hemisphere_pdf(float cos_theta) { return cos_theta > 0.f ? cos_theta * kInvPi : 0.f; }

// Uniform barycentrics on a triangle (returns b1, b2; b0 = 1 - b1 - b2).
inline void sample_uniform_triangle(float u1, float u2, float& b1, float& b2) {
    const float su = std::sqrt(u1);
    b1 = 1.f - su;
    b2 = u2 * su;
}

// Power heuristic with beta = 2 (Veach 1997), written to stay finite for huge pdfs.
inline float power_heuristic(float pdf_a, float pdf_b) {
    if (!(pdf_a > 0.f)) return 0.f;
    if (!std::isfinite(pdf_a)) return 1.f;
    const float r = pdf_b / pdf_a;
    return 1.f / (1.f + r * r);
}

// Discrete distribution over weights, sampled by inverting its CDF.
class Distribution1D {
public:
    Distribution1D() = default;
    explicit Distribution1D(const std::vector<double>& weights) {
        cdf_.resize(weights.size() + 1);
        cdf_[0] = 0.0;
        for (size_t i = 0; i < weights.size(); ++i) cdf_[i + 1] = cdf_[i] + std::max(0.0, weights[i]);
        total_ = cdf_.back();
        if (total_ > 0.0)
            for (double& c : cdf_) c /= total_;
    }
    size_t size() const { return cdf_.empty() ? 0 : cdf_.size() - 1; }
    double total() const { return total_; }
    float pmf(size_t i) const { return float(cdf_[i + 1] - cdf_[i]); }
    float cdf(size_t i) const { return float(cdf_[i]); }  // probability of the entries before i

    // Returns an index with probability pmf(i); u in [0, 1).
    size_t sample(float u, float& pmf_out) const {
        const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), double(u));
        size_t i = size_t(std::max<std::ptrdiff_t>(0, (it - cdf_.begin()) - 1));
        i = std::min(i, size() - 1);
        // Skip zero-weight entries that share the CDF value (can happen at u == cdf exactly).
        while (pmf(i) <= 0.f && i + 1 < size()) ++i;
        pmf_out = pmf(i);
        return i;
    }

private:
    std::vector<double> cdf_;
    double total_ = 0.0;
};

}  // namespace adrrs
