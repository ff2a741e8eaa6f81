// Adaptive sampling (Cycles' Noise Threshold): pixels whose noise is already low stop receiving samples.
//
// The noise of a pixel is estimated from two means over its samples: A over all of them and B over the
// even-indexed half. B - A has about the variance of A itself (for independent samples Var[B] = 2 Var[A]
// and Cov[A, B] = Var[A]), so |B - A| estimates A's standard error without keeping squares. As in Cycles
// (after Dammertz et al. 2010, "A hierarchical automatic stopping condition for Monte Carlo global
// illumination"), the error is the RGB sum of |B - A| over the square root of the RGB sum of A (plus
// 1e-4): relative to the square root of the brightness, so dark pixels, whose noise is seen less, are not
// sampled without end. A pixel keeps sampling while it or any of its 8 neighbours is above the threshold
// (a converged pixel next to a noisy one often is a noisy pixel whose two halves agreed by chance).
//
// Stopping by a noise estimate correlates a pixel's sample count with its own samples, so the result is
// not exactly unbiased (a pixel that happened to look converged early keeps that early value); the bias is
// small and measured in core/tests/test_adaptive_sampling.py. The decisions depend only on the pixels'
// sums, kept per pixel in sample order: images stay identical for any thread count.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "math.h"

namespace adrrs {

// The error measure above, of a pixel's mean over all samples and over the even-indexed half.
inline float noise_estimate(Color all, Color half) {
    const float difference = std::fabs(half.r - all.r) + std::fabs(half.g - all.g) + std::fabs(half.b - all.b);
    const float brightness = std::sqrt(std::max(0.f, all.r + all.g + all.b));
    return difference / (1e-4f + brightness);
}

// Samples before a pixel may stop when the setting is 0: enough that the two halves' difference means
// something (at least 16), more for stricter thresholds (4 / sqrt(threshold): 40 at Cycles' default
// 0.01), never more than the render has.
inline uint32_t adaptive_min_samples(float threshold, uint32_t setting, uint32_t samples) {
    const uint32_t wanted = setting ? setting : std::max(16u, uint32_t(std::ceil(4.f / std::sqrt(threshold))));
    return std::min(wanted, samples);
}

// Which pixels still sample: 1 where the pixel or a neighbour has noise >= threshold. noise[i] for
// pixel i (rows of `width`); returns the count of active pixels.
inline size_t active_pixels(const std::vector<float>& noise, uint32_t width, uint32_t height, float threshold,
                            std::vector<uint8_t>& active) {
    active.assign(noise.size(), 0);
    size_t count = 0;
    for (uint32_t y = 0; y < height; ++y)
        for (uint32_t x = 0; x < width; ++x) {
            bool noisy = false;
            for (uint32_t j = y ? y - 1 : 0; j <= std::min(height - 1, y + 1) && !noisy; ++j)
                for (uint32_t i = x ? x - 1 : 0; i <= std::min(width - 1, x + 1) && !noisy; ++i)
                    noisy = !(noise[size_t(j) * width + i] < threshold);  // NaN counts as noisy
            active[size_t(y) * width + x] = noisy;
            count += noisy;
        }
    return count;
}

}  // namespace adrrs
