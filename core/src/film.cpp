#include "film.h"

#include "adaptive_sampling.h"

#include <algorithm>
#include <stdexcept>

namespace adrrs {

namespace {
// Blackman-Harris window over [-width/2, width/2] (the four-term coefficients of Harris 1978).
double blackman_harris(double x, double width) {
    const double t = x / width + 0.5;
    if (t < 0.0 || t > 1.0) return 0.0;
    const double two_pi_t = 2.0 * 3.14159265358979323846 * t;
    return 0.35875 - 0.48829 * std::cos(two_pi_t) + 0.14128 * std::cos(2.0 * two_pi_t) -
           0.01168 * std::cos(3.0 * two_pi_t);
}
}  // namespace

FilterSampler::FilterSampler(PixelFilter filter, float width) : filter_(filter), width_(width) {
    if (!(width > 0.f && width <= 16.f)) throw std::invalid_argument("filter_width must be in (0, 16] pixels");
    if (filter_ == PixelFilter::Box) return;
    // Tabulate the CDF on a fine grid (trapezoids); sampling inverts it exactly per cell, so the density
    // is the filter's, piecewise constant at 1/4096 of its width (a coarse inverse table would put
    // visible uniform plateaus in the tails).
    constexpr int kGrid = 4096;
    cdf_.assign(kGrid + 1, 0.0);
    for (int i = 0; i < kGrid; ++i) {
        const double x0 = (double(i) / kGrid - 0.5) * width, x1 = (double(i + 1) / kGrid - 0.5) * width;
        cdf_[i + 1] = cdf_[i] + 0.5 * (blackman_harris(x0, width) + blackman_harris(x1, width));
    }
    for (double& c : cdf_) c /= cdf_.back();
}

float FilterSampler::sample(float u) const {
    if (filter_ == PixelFilter::Box) return u - 0.5f;
    const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), double(u));
    const size_t i = std::min<size_t>(std::max<std::ptrdiff_t>(0, (it - cdf_.begin()) - 1), cdf_.size() - 2);
    const double span = cdf_[i + 1] - cdf_[i];
    const double f = span > 0.0 ? std::min(1.0, std::max(0.0, (double(u) - cdf_[i]) / span)) : 0.5;
    return float(((double(i) + f) / double(cdf_.size() - 1) - 0.5) * width_);
}

Film::Film(uint32_t width, uint32_t height, bool half_buffer)
    : width_(width), height_(height), pixels_(new Pixel[size_t(width) * height]) {
    if (half_buffer) half_ = std::make_unique<std::atomic<double>[]>(4 * size_t(width) * height);
}

float Film::noise(size_t i) const {
    const Pixel& p = pixels_[i];
    const std::atomic<double>* h = &half_[4 * i];
    const double n = p.n.load(std::memory_order_relaxed), n_half = h[3].load(std::memory_order_relaxed);
    if (!(n > 0.0 && n_half > 0.0)) return kInfinity;
    const Color all(float(p.r.load(std::memory_order_relaxed) / n), float(p.g.load(std::memory_order_relaxed) / n),
                    float(p.b.load(std::memory_order_relaxed) / n));
    const Color half(float(h[0].load(std::memory_order_relaxed) / n_half),
                     float(h[1].load(std::memory_order_relaxed) / n_half),
                     float(h[2].load(std::memory_order_relaxed) / n_half));
    return noise_estimate(all, half);
}

void Film::resolve(float* out) const {
    const size_t n = size_t(width_) * height_;
    for (size_t i = 0; i < n; ++i) {
        const Pixel& p = pixels_[i];
        const uint32_t count = p.n.load(std::memory_order_relaxed);
        const double inv = count ? 1.0 / count : 0.0;
        out[4 * i + 0] = float(p.r.load(std::memory_order_relaxed) * inv);
        out[4 * i + 1] = float(p.g.load(std::memory_order_relaxed) * inv);
        out[4 * i + 2] = float(p.b.load(std::memory_order_relaxed) * inv);
        out[4 * i + 3] = float(p.a.load(std::memory_order_relaxed) * inv);
    }
}

void Film::sample_counts(uint32_t* out) const {
    const size_t n = size_t(width_) * height_;
    for (size_t i = 0; i < n; ++i) out[i] = pixels_[i].n.load(std::memory_order_relaxed);
}

}  // namespace adrrs
