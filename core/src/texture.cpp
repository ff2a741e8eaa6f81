#include "texture.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace adrrs {

namespace {
float srgb_to_linear(float c) {  // IEC 61966-2-1
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

void check_size(uint32_t w, uint32_t h, uint32_t channels, size_t n) {
    if (w == 0 || h == 0) throw std::invalid_argument("texture: empty image");
    if (channels != 1 && channels != 3) throw std::invalid_argument("texture: 1 or 3 channels");
    if (n != size_t(w) * h * channels)
        throw std::invalid_argument("texture: expected " + std::to_string(size_t(w) * h * channels) + " values, got " +
                                    std::to_string(n));
}
}  // namespace

Texture Texture::from_bytes(uint32_t width, uint32_t height, std::vector<uint8_t> texels, bool srgb, TextureWrap wrap,
                            TextureFilter filter, uint32_t channels) {
    check_size(width, height, channels, texels.size());
    Texture t;
    t.channels_ = channels;
    t.width_ = width;
    t.height_ = height;
    t.wrap_ = wrap;
    t.filter_ = filter;
    t.bytes_ = std::move(texels);
    t.srgb_ = srgb;
    return t;
}

Texture Texture::from_floats(uint32_t width, uint32_t height, std::vector<float> texels, TextureWrap wrap,
                             TextureFilter filter, uint32_t channels) {
    check_size(width, height, channels, texels.size());
    for (float& v : texels)
        if (!std::isfinite(v) || v < 0.f) v = 0.f;  // HDR images with NaN/Inf/negative texels: black, not a crash
    Texture t;
    t.channels_ = channels;
    t.width_ = width;
    t.height_ = height;
    t.wrap_ = wrap;
    t.filter_ = filter;
    t.floats_ = std::move(texels);
    return t;
}

Texture Texture::udim(std::vector<std::pair<uint32_t, Texture>> tiles) {
    if (tiles.empty()) throw std::invalid_argument("udim texture: no tiles");
    Texture t;
    for (auto& [number, tile] : tiles) {
        if (number < 1001 || number > 1999)
            throw std::invalid_argument("udim texture: tile number " + std::to_string(number) +
                                        " is outside 1001..1999");
        if (tile.tiled()) throw std::invalid_argument("udim texture: a tile cannot itself be tiled");
        const size_t slot = number - 1001;
        if (t.tile_of_number_.size() <= slot) t.tile_of_number_.resize(slot + 1, -1);
        if (t.tile_of_number_[slot] >= 0)
            throw std::invalid_argument("udim texture: tile " + std::to_string(number) + " given twice");
        t.tile_of_number_[slot] = int32_t(t.tiles_.size());
        t.tiles_.push_back(std::move(tile));
    }
    t.width_ = t.tiles_.front().width_;
    t.height_ = t.tiles_.front().height_;
    return t;
}

size_t Texture::bytes() const {
    size_t n = bytes_.size() + floats_.size() * sizeof(float);
    for (const Texture& tile : tiles_) n += tile.bytes();
    return n;
}

int64_t Texture::wrap_index(int64_t i, bool along_v) const {
    const int64_t n = along_v ? height_ : width_;
    switch (wrap_) {
        case TextureWrap::Repeat:
            return ((i % n) + n) % n;
        case TextureWrap::Extend:
            return std::min(std::max<int64_t>(i, 0), n - 1);
        case TextureWrap::Clip:
            return i < 0 || i >= n ? -1 : i;
        case TextureWrap::Mirror: {  // every other copy flipped: ... 1 0 | 0 1 ... n-1 | n-1 ...
            const int64_t m = ((i % (2 * n)) + 2 * n) % (2 * n);
            return m < n ? m : 2 * n - 1 - m;
        }
        case TextureWrap::Equirect:  // around in u, clamped at the poles in v
            return along_v ? std::min(std::max<int64_t>(i, 0), n - 1) : ((i % n) + n) % n;
    }
    return -1;
}

Color Texture::texel(int64_t x, int64_t y) const {
    const int64_t wx = wrap_index(x, false), wy = wrap_index(y, true);
    return wx < 0 || wy < 0 ? Color(0.f) : stored(size_t(wx), size_t(wy));
}

Color Texture::stored(size_t x, size_t y) const {
    const size_t i = channels_ * (y * width_ + x);
    constexpr float k = 1.f / 255.f;
    if (channels_ == 1) return Color(bytes_.empty() ? floats_[i] : bytes_[i] * k);
    if (!bytes_.empty()) return {bytes_[i] * k, bytes_[i + 1] * k, bytes_[i + 2] * k};
    return {floats_[i], floats_[i + 1], floats_[i + 2]};
}

Color Texture::texel_value(uint32_t x, uint32_t y) const {
    const Color c = texel(x, y);
    return srgb_ ? Color(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b)) : c;
}

const Texture* Texture::tile_at(float& u, float& v) const {
    if (!std::isfinite(u) || !std::isfinite(v) || u <= -1.f || v <= -1.f || u >= 10.f || v >= 100.f) return nullptr;
    const int tu = int(u), tv = int(v);  // truncation, as Cycles picks the tile
    const size_t slot = size_t(tu + 10 * tv);
    if (slot >= tile_of_number_.size() || tile_of_number_[slot] < 0) return nullptr;
    u -= float(tu);
    v -= float(tv);
    return &tiles_[size_t(tile_of_number_[slot])];
}

Color Texture::lookup(float u, float v) const {
    if (!tiles_.empty()) {
        const Texture* tile = tile_at(u, v);
        return tile ? tile->lookup(u, v) : kMissingImageColor;
    }
    const Color c = filtered(u, v);
    return srgb_ ? Color(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b)) : c;
}

Color Texture::lookup_gradient(float u, float v, Color& d_du, Color& d_dv) const {
    d_du = d_dv = Color(0.f);
    if (!tiles_.empty()) {
        const Texture* tile = tile_at(u, v);
        return tile ? tile->lookup_gradient(u, v, d_du, d_dv) : kMissingImageColor;
    }
    const Color c = filtered(u, v, &d_du, &d_dv);
    if (!srgb_) return c;
    // The chain rule through the decoding, channel by channel.
    auto decode = [](float e, float& du, float& dv) {
        const float slope = e <= 0.04045f ? 1.f / 12.92f : (2.4f / 1.055f) * std::pow((e + 0.055f) / 1.055f, 1.4f);
        du *= slope;
        dv *= slope;
        return srgb_to_linear(e);
    };
    return {decode(c.r, d_du.r, d_dv.r), decode(c.g, d_du.g, d_dv.g), decode(c.b, d_du.b, d_dv.b)};
}

Color Texture::filtered(float u, float v, Color* d_du, Color* d_dv) const {
    if (!std::isfinite(u) || !std::isfinite(v)) return Color(0.f);
    // Keep the texel coordinates in range of int64 for absurd UVs (Repeat makes them periodic anyway).
    if (wrap_ == TextureWrap::Repeat) {
        u -= std::floor(u);
        v -= std::floor(v);
    } else if (wrap_ == TextureWrap::Mirror) {  // periodic over two copies
        u -= 2.f * std::floor(0.5f * u);
        v -= 2.f * std::floor(0.5f * v);
    } else if (wrap_ == TextureWrap::Equirect) {
        u -= std::floor(u);
        v = std::min(std::max(v, -1.f), 2.f);
    } else {
        u = std::min(std::max(u, -1.f), 2.f);
        v = std::min(std::max(v, -1.f), 2.f);
    }
    const float x = u * float(width_), y = v * float(height_);
    if (filter_ == TextureFilter::Closest) return texel(int64_t(std::floor(x)), int64_t(std::floor(y)));
    if (filter_ == TextureFilter::Cubic) return cubic(x, y, d_du, d_dv);
    const float fx = x - 0.5f, fy = y - 0.5f;
    const float x0 = std::floor(fx), y0 = std::floor(fy);
    const float tx = fx - x0, ty = fy - y0;
    const int64_t ix = int64_t(x0), iy = int64_t(y0);
    Color c00, c10, c01, c11;
    // After the range reduction above a bilinear footprint's corners lie within one texel of the image
    // (ix in [-1, w - 1]): Repeat and Equirect wrap them by one step and Extend clamps them, instead of a
    // division per texel (8 per lookup were 5% of a textured scene's render). Clip and the rest: texel().
    const int64_t w = width_, h = height_;
    const bool wrap_x = wrap_ == TextureWrap::Repeat || wrap_ == TextureWrap::Equirect;
    const bool wrap_y = wrap_ == TextureWrap::Repeat;
    if (wrap_ != TextureWrap::Clip && wrap_ != TextureWrap::Mirror && ix >= -1 && ix < w && iy >= -1 && iy < h) {
        auto neighbours = [](int64_t i, int64_t n, bool wrap, size_t& lo, size_t& hi) {
            if (wrap) {
                lo = size_t(i < 0 ? i + n : i);
                hi = size_t(i + 1 >= n ? i + 1 - n : i + 1);
            } else {
                lo = size_t(std::max<int64_t>(i, 0));
                hi = size_t(std::min<int64_t>(i + 1, n - 1));
            }
        };
        size_t x_lo, x_hi, y_lo, y_hi;
        neighbours(ix, w, wrap_x, x_lo, x_hi);
        neighbours(iy, h, wrap_y, y_lo, y_hi);
        c00 = stored(x_lo, y_lo), c10 = stored(x_hi, y_lo), c01 = stored(x_lo, y_hi), c11 = stored(x_hi, y_hi);
    } else {
        c00 = texel(ix, iy), c10 = texel(ix + 1, iy), c01 = texel(ix, iy + 1), c11 = texel(ix + 1, iy + 1);
    }
    if (d_du) {
        *d_du = ((c10 - c00) * (1.f - ty) + (c11 - c01) * ty) * float(width_);
        *d_dv = ((c01 - c00) * (1.f - tx) + (c11 - c10) * tx) * float(height_);
    }
    return c00 * ((1.f - tx) * (1.f - ty)) + c10 * (tx * (1.f - ty)) + c01 * ((1.f - tx) * ty) + c11 * (tx * ty);
}

namespace {
// The uniform cubic B-spline's weights for the four texels around a point t of the way from texel 1 to
// texel 2 (they sum to one and never go negative: no ringing), and their derivatives along t.
void bspline_weights(float t, float w[4], float dw[4]) {
    const float s = 1.f - t, t2 = t * t;
    w[0] = s * s * s / 6.f;
    w[1] = (3.f * t2 * t - 6.f * t2 + 4.f) / 6.f;
    w[2] = (-3.f * t2 * t + 3.f * t2 + 3.f * t + 1.f) / 6.f;
    w[3] = t2 * t / 6.f;
    dw[0] = -0.5f * s * s;
    dw[1] = 1.5f * t2 - 2.f * t;
    dw[2] = -1.5f * t2 + t + 0.5f;
    dw[3] = 0.5f * t2;
}
}  // namespace

Color Texture::cubic(float x, float y, Color* d_du, Color* d_dv) const {
    const float fx = x - 0.5f, fy = y - 0.5f;
    const float x0 = std::floor(fx), y0 = std::floor(fy);
    float wx[4], wy[4], dwx[4], dwy[4];
    bspline_weights(fx - x0, wx, dwx);
    bspline_weights(fy - y0, wy, dwy);
    // Each of the 4 columns and rows wrapped once (not once per texel: 16 texels, two divisions each).
    const int64_t ix = int64_t(x0) - 1, iy = int64_t(y0) - 1;
    int64_t cols[4], rows[4];
    for (int k = 0; k < 4; ++k) cols[k] = wrap_index(ix + k, false), rows[k] = wrap_index(iy + k, true);
    Color sum(0.f), sum_dx(0.f), sum_dy(0.f);
    for (int j = 0; j < 4; ++j) {
        if (rows[j] < 0) continue;  // Clip: a row outside is black
        Color row(0.f), row_dx(0.f);
        for (int i = 0; i < 4; ++i) {
            if (cols[i] < 0) continue;
            const Color c = stored(size_t(cols[i]), size_t(rows[j]));
            row += c * wx[i];
            row_dx += c * dwx[i];
        }
        sum += row * wy[j];
        sum_dx += row_dx * wy[j];
        sum_dy += row * dwy[j];
    }
    if (d_du) {
        *d_du = sum_dx * float(width_);
        *d_dv = sum_dy * float(height_);
    }
    return sum;
}

}  // namespace adrrs
