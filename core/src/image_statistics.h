// How noisy and how expensive one camera sample of the image is: what EARS (efficiency_aware.h) scales
// every splitting factor by.
//
// During a training pass each pixel sums its samples' mean RGB y, y^2 and their cost (rays cast). After
// the pass, against the pixel estimate I rebuilt from every training sample so far, each pixel's mean
// squared relative error ((y - I) / I)^2 follows from those sums; their mean over the pixels is the
// image's relative variance per sample V, the mean cost per sample C, and EARS's image factor is
// sqrt(C / V). Measured against the rebuilt estimate, not the one the pass decided with: an estimate
// from fewer samples is noisy, and its noise divided into the error (small I, huge relative error) made
// V tens of times too large on the glossy box and rouletted nearly everything.
// The worst pixels (kOutlierShare of them, at least kMinOutliers) are left out: a few fireflies would
// otherwise make V, and so every splitting factor, depend on luck. Each pixel's sums are written by the
// one thread rendering it and summarised in pixel order: deterministic for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace adrrs {

class ImageStatistics {
public:
    static constexpr double kOutlierShare = 0.001;
    static constexpr size_t kMinOutliers = 10;

    // Starts a pass over `pixels` pixels (clears the sums, keeps the last summary).
    void begin(size_t pixels);
    bool collecting() const { return !sums_.empty(); }
    void add(size_t pixel, double value, double cost) {
        PixelSums& s = sums_[pixel];
        s.sum += value;
        s.sum_sq += value * value;
        s.cost += cost;
        ++s.count;
    }
    // Summarises the pass against estimate[pixel] (> 0 where finite) and stops collecting.
    void summarize(const std::vector<float>& estimate);

    bool valid() const { return variance_ >= 0.0 && cost_ > 0.0; }
    double relative_variance() const { return variance_; }  // -1 before a summary
    double cost() const { return cost_; }
    // sqrt(C / V): NaN when unknown, +inf when the samples had no error at all.
    double ears_factor() const;

private:
    struct PixelSums {
        double sum = 0.0, sum_sq = 0.0, cost = 0.0;
        uint32_t count = 0;
    };
    std::vector<PixelSums> sums_;
    double variance_ = -1.0, cost_ = 0.0;
};

}  // namespace adrrs
