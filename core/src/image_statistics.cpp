#include "image_statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace adrrs {

void ImageStatistics::begin(size_t pixels) { sums_.assign(pixels, {}); }

void ImageStatistics::summarize(const std::vector<float>& estimate) {
    std::vector<double> errors;  // per pixel: mean squared relative error of its samples
    std::vector<double> costs;
    errors.reserve(sums_.size());
    costs.reserve(sums_.size());
    for (size_t i = 0; i < sums_.size() && i < estimate.size(); ++i) {
        const PixelSums& s = sums_[i];
        const double I = estimate[i];
        if (s.count == 0 || !(I > 0.0) || !std::isfinite(I)) continue;
        // sum of (y - I)^2 over the pixel's samples, from its sums
        const double squared = std::max(0.0, s.sum_sq - 2.0 * I * s.sum + double(s.count) * I * I);
        const double e = squared / (double(s.count) * I * I);
        if (!std::isfinite(e) || !std::isfinite(s.cost)) continue;
        errors.push_back(e);
        costs.push_back(s.cost / double(s.count));
    }
    sums_.clear();
    sums_.shrink_to_fit();
    const size_t outliers = std::max(kMinOutliers, size_t(std::ceil(kOutlierShare * double(errors.size()))));
    if (errors.size() <= outliers) {
        variance_ = -1.0;
        cost_ = 0.0;
        return;
    }
    // The outliers are the pixels with the largest errors; ties broken by pixel order (deterministic).
    std::vector<size_t> order(errors.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::nth_element(order.begin(), order.end() - std::ptrdiff_t(outliers), order.end(),
                     [&](size_t a, size_t b) { return errors[a] < errors[b] || (errors[a] == errors[b] && a < b); });
    std::vector<char> left_out(errors.size(), 0);
    for (auto it = order.end() - std::ptrdiff_t(outliers); it != order.end(); ++it) left_out[*it] = 1;
    double error_sum = 0.0, cost_sum = 0.0;
    for (size_t i = 0; i < errors.size(); ++i)  // in pixel order: the same sum for any thread count
        if (!left_out[i]) {
            error_sum += errors[i];
            cost_sum += costs[i];
        }
    const double kept = double(errors.size() - outliers);
    variance_ = error_sum / kept;
    cost_ = cost_sum / kept;
}

double ImageStatistics::ears_factor() const {
    if (!valid()) return std::numeric_limits<double>::quiet_NaN();
    return variance_ > 0.0 ? std::sqrt(cost_ / variance_) : std::numeric_limits<double>::infinity();
}

}  // namespace adrrs
