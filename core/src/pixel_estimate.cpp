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

    // Separable box filter; the window is clamped at the borders. Along x (stride 1) or along y (stride w).
    auto box_1d = [&](const std::vector<double>& in, std::vector<double>& out, bool along_x) {
        const uint32_t n = along_x ? w : h;
        const size_t stride = along_x ? 1 : w;
        for (size_t i = 0; i < in.size(); ++i) {
            const int pos = int(along_x ? i % w : i / w);
            double sum = 0.0;
            int count = 0;
            for (int d = -radius; d <= radius; ++d) {
                if (pos + d < 0 || pos + d >= int(n)) continue;
                sum += in[size_t(int64_t(i) + int64_t(d) * int64_t(stride))];
                ++count;
            }
            out[i] = sum / count;
        }
    };
    std::vector<double> along_x(lum.size()), both(lum.size());
    box_1d(lum, along_x, true);
    box_1d(along_x, both, false);
    values_.resize(lum.size());
    for (size_t i = 0; i < lum.size(); ++i) values_[i] = float(both[i] + floor);
}

}  // namespace adrrs
