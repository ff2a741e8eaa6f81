#include "pixel_estimate.h"

#include <cmath>

namespace adrrs {

PixelEstimate::PixelEstimate(const Film& film, int radius, float relative_floor) : width_(film.width()) {
    const uint32_t w = film.width(), h = film.height();
    std::vector<float> rgba(size_t(w) * h * 4);
    film.resolve(rgba.data());
    std::vector<double> lum(size_t(w) * h);
    double total = 0.0;
    for (size_t i = 0; i < lum.size(); ++i) {
        const double v = (double(rgba[4 * i]) + rgba[4 * i + 1] + rgba[4 * i + 2]) / 3.0;
        lum[i] = std::isfinite(v) && v > 0.0 ? v : 0.0;
        total += lum[i];
    }
    const double mean = total / double(lum.size());
    // Absolute floor too: an all-black training image still yields a usable (tiny) estimate.
    const double floor = std::max(double(relative_floor) * mean, 1e-12);

    // Separable box filter with clamped window at the borders.
    std::vector<double> tmp(lum.size());
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
            double s = 0.0;
            int n = 0;
            for (int dx = -radius; dx <= radius; ++dx) {
                const int xx = int(x) + dx;
                if (xx < 0 || xx >= int(w)) continue;
                s += lum[size_t(y) * w + xx];
                ++n;
            }
            tmp[size_t(y) * w + x] = s / n;
        }
    values_.resize(lum.size());
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
            double s = 0.0;
            int n = 0;
            for (int dy = -radius; dy <= radius; ++dy) {
                const int yy = int(y) + dy;
                if (yy < 0 || yy >= int(h)) continue;
                s += tmp[size_t(yy) * w + x];
                ++n;
            }
            values_[size_t(y) * w + x] = float(s / n + floor);
        }
}

}  // namespace adrrs
