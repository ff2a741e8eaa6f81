#include "environment.h"

#include <algorithm>
#include <cmath>

namespace adrrs {

namespace {
constexpr uint32_t kMaxCellsX = 1024, kMaxCellsY = 512;

}  // namespace

EnvironmentMap::EnvironmentMap(Texture texture, Color strength, const Vec3 rotation[3])
    : texture_(std::move(texture)), strength_(strength) {
    for (int i = 0; i < 3; ++i) rows_[i] = rotation[i];
    const uint32_t w = texture_.width(), h = texture_.height();
    cells_x_ = std::min(w, kMaxCellsX);
    cells_y_ = std::min(h, kMaxCellsY);
    // Cell weights: mean luminance of the texels a cell covers (texels assigned by their centre).
    std::vector<double> sums(size_t(cells_x_) * cells_y_, 0.0);
    std::vector<uint32_t> counts(sums.size(), 0);
    double radiance_sum = 0.0, solid_angle_sum = 0.0;
    for (uint32_t y = 0; y < h; ++y) {
        const uint32_t cy = uint32_t(uint64_t(y) * cells_y_ / h);
        const double sin_t = std::sin(kPi * (y + 0.5) / h);
        for (uint32_t x = 0; x < w; ++x) {
            const uint32_t cx = uint32_t(uint64_t(x) * cells_x_ / w);
            const Color c = texture_.texel_value(x, y) * strength_;
            sums[size_t(cy) * cells_x_ + cx] += std::max(0.f, luminance(c));
            ++counts[size_t(cy) * cells_x_ + cx];
            radiance_sum += double(c.mean()) * sin_t;
            solid_angle_sum += sin_t;
        }
    }
    mean_radiance_ = solid_angle_sum > 0.0 ? float(radiance_sum / solid_angle_sum) : 0.f;
    std::vector<double> row_weights(cells_y_, 0.0);
    columns_.reserve(cells_y_);
    for (uint32_t cy = 0; cy < cells_y_; ++cy) {
        const double sin_t = std::sin(kPi * (cy + 0.5) / cells_y_);  // solid angle of the row's cells
        std::vector<double> weights(cells_x_);
        for (uint32_t cx = 0; cx < cells_x_; ++cx) {
            const size_t i = size_t(cy) * cells_x_ + cx;
            weights[cx] = counts[i] ? sums[i] / counts[i] * sin_t : 0.0;
        }
        columns_.emplace_back(weights);
        row_weights[cy] = columns_.back().total();
    }
    rows_dist_ = Distribution1D(row_weights);
    total_ = rows_dist_.total();
}

Color EnvironmentMap::eval(Vec3 dir) const {
    const Vec3 d = to_map(dir);
    const float u = 0.5f - std::atan2(d.y, d.x) * (0.5f * kInvPi);
    const float v = 1.f - std::acos(std::min(1.f, std::max(-1.f, d.z))) * kInvPi;
    return texture_.lookup(u, v) * strength_;
}

float EnvironmentMap::pdf(Vec3 dir) const {
    if (black()) return 0.f;
    const Vec3 d = to_map(dir);
    const float cos_t = std::min(1.f, std::max(-1.f, d.z));
    const float sin_t = std::sqrt(d.x * d.x + d.y * d.y);  // precise near the poles, unlike sqrt(1 - cos^2)
    if (!(sin_t > 0.f)) return 0.f;
    float u = 0.5f - std::atan2(d.y, d.x) * (0.5f * kInvPi);
    u -= std::floor(u);
    const float v = 1.f - std::acos(cos_t) * kInvPi;
    const uint32_t cx = std::min(cells_x_ - 1, uint32_t(u * cells_x_));
    const uint32_t cy = std::min(cells_y_ - 1, uint32_t(std::max(0.f, v) * cells_y_));
    const float p_cell = rows_dist_.pmf(cy) * columns_[cy].pmf(cx);
    return p_cell * float(cells_x_) * float(cells_y_) / (2.f * kPi * kPi * sin_t);
}

bool EnvironmentMap::sample(float u1, float u2, Vec3& dir, Color& radiance, float& pdf_out) const {
    if (black()) return false;
    // Reuse u1 for the row and the offset within it, u2 for the column and its offset.
    float p_row = 0.f, p_col = 0.f;
    const size_t cy = rows_dist_.sample(u1, p_row);
    const float row_lo = rows_dist_.cdf(cy), row_p = p_row;
    const float dv = row_p > 0.f ? std::min(0.99999994f, std::max(0.f, (u1 - row_lo) / row_p)) : 0.5f;
    const size_t cx = columns_[cy].sample(u2, p_col);
    const float col_lo = columns_[cy].cdf(cx);
    const float du = p_col > 0.f ? std::min(0.99999994f, std::max(0.f, (u2 - col_lo) / p_col)) : 0.5f;
    if (!(p_row > 0.f && p_col > 0.f)) return false;
    const float u = (float(cx) + du) / float(cells_x_), v = (float(cy) + dv) / float(cells_y_);
    const float theta = kPi * (1.f - v), phi = kPi - 2.f * kPi * u;
    const float sin_t = std::sin(theta);
    if (!(sin_t > 0.f)) return false;
    dir = normalize(to_world({sin_t * std::cos(phi), sin_t * std::sin(phi), std::cos(theta)}));
    pdf_out = p_row * p_col * float(cells_x_) * float(cells_y_) / (2.f * kPi * kPi * sin_t);
    radiance = texture_.lookup(u, v) * strength_;
    return pdf_out > 0.f;
}

float EnvironmentMap::power(float scene_radius) const {
    return kPi * kPi * mean_radiance_ * scene_radius * scene_radius;
}

}  // namespace adrrs
