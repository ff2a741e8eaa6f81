// Film: where camera samples land and how they are averaged.
//
// Pixel filters are applied by importance sampling (as Cycles does): each sample's position inside the
// pixel's filter footprint is drawn from the filter itself and the sample counts only for its own pixel
// with weight 1. The box filter draws uniformly over the pixel, so images match Cycles' Box filter pixel by
// pixel; Blackman-Harris (Cycles' default, width 1.5 px) is offered for production looks.
//
// Sums are kept in double per pixel and read/written through relaxed atomics: the thread that owns a
// pixel during a pass is its only writer, and Python may read a consistent-enough image at any time.
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include "math.h"

namespace adrrs {

enum class PixelFilter : uint8_t { Box, BlackmanHarris };

class FilterSampler {
public:
    FilterSampler(PixelFilter filter, float width);
    // Maps a uniform number to an offset from the pixel centre, in pixels.
    float sample(float u) const;

private:
    PixelFilter filter_;
    float width_;
    std::vector<double> cdf_;  // of the filter over [-width/2, width/2], on a fine uniform grid
};

class Film {
public:
    // half_buffer: also keep the sums of the even-indexed samples (adaptive sampling's noise estimate).
    Film(uint32_t width, uint32_t height, bool half_buffer = false);
    uint32_t width() const { return width_; }
    uint32_t height() const { return height_; }

    // Adds one sample's RGB and alpha to pixel (x, y) of the film.
    void add(uint32_t x, uint32_t y, Color c, float alpha) {
        Pixel& p = pixels_[size_t(y) * width_ + x];
        p.r.store(p.r.load(std::memory_order_relaxed) + c.r, std::memory_order_relaxed);
        p.g.store(p.g.load(std::memory_order_relaxed) + c.g, std::memory_order_relaxed);
        p.b.store(p.b.load(std::memory_order_relaxed) + c.b, std::memory_order_relaxed);
        p.a.store(p.a.load(std::memory_order_relaxed) + alpha, std::memory_order_relaxed);
        p.n.store(p.n.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
    }

    // The same sample into the half buffer (the caller passes the even-indexed ones).
    void add_half(uint32_t x, uint32_t y, Color c) {
        std::atomic<double>* h = &half_[4 * (size_t(y) * width_ + x)];
        const double v[4] = {c.r, c.g, c.b, 1.0};
        for (int i = 0; i < 4; ++i) h[i].store(h[i].load(std::memory_order_relaxed) + v[i], std::memory_order_relaxed);
    }
    bool has_half_buffer() const { return half_ != nullptr; }
    // Pixel i's noise estimate from the two means (adaptive_sampling.h); needs the half buffer.
    float noise(size_t i) const;

    // Mean RGBA per pixel, rows top to bottom, into out[height][width][4]; unsampled pixels are 0.
    void resolve(float* out) const;
    // Samples taken in each pixel, into out[height][width].
    void sample_counts(uint32_t* out) const;

private:
    struct Pixel {
        std::atomic<double> r{0}, g{0}, b{0}, a{0};
        std::atomic<uint32_t> n{0};
    };
    uint32_t width_, height_;
    std::unique_ptr<Pixel[]> pixels_;
    std::unique_ptr<std::atomic<double>[]> half_;  // RGB sums and count of the even-indexed samples
};

}  // namespace adrrs
