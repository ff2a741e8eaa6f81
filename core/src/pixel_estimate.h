// Pixel estimate I for the weight window: what each pixel is expected to be, from the training passes.
//
// Raw low-sample pixels are noisy, so the training image's per-pixel RGB mean is box-filtered over a
// (2r+1)^2 neighbourhood; a floor proportional to the image mean (I + floor * mean) keeps a black or
// nearly black estimate from asking for endless splitting.
#pragma once

#include <vector>

#include "film.h"

namespace adrrs {

class PixelEstimate {
public:
    PixelEstimate() = default;
    PixelEstimate(const Film& film, int radius, float relative_floor);

    bool valid() const { return !values_.empty(); }
    // I of film pixel (x, y); always finite and > 0 once valid.
    float at(uint32_t x, uint32_t y) const { return values_[size_t(y) * width_ + x]; }
    const std::vector<float>& values() const { return values_; }  // row by row

private:
    uint32_t width_ = 0;
    std::vector<float> values_;
};

}  // namespace adrrs
