// Data passes: what each pixel's camera rays hit first (depth, position, normal, albedo), beside the
// image, for compositing and denoising. Defined as Cycles defines them, so compositor setups and farm
// scripts keyed on Cycles' passes work: Depth and Position are what the ray through the pixel's centre
// hits (a mean of depths would be a depth of nothing; Cycles' first sample is the centre: measured, its
// Depth matched a centre ray to 1e-4 on the Cornell box), Normal and the denoising passes are means over
// the pixel's samples. The denoising normal is in camera space (x right, y up, z forward), as Cycles
// writes it; the albedo is the reflectance estimate, an emitter's emission where it reflects nothing,
// and the world's colour where the ray leaves the scene.
// Nothing is stored or computed unless a pass is asked for (RenderSettings::data_passes).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "math.h"

namespace adrrs {

// Every data pass, once: X(identifier, name (Python, messages), channels, from the centre ray alone).
#define ADRRS_DATA_PASSES(X)                         \
    X(Depth, "depth", 1, true)                       \
    X(Position, "position", 3, true)                 \
    X(Normal, "normal", 3, false)                    \
    X(DenoisingAlbedo, "denoising_albedo", 3, false) \
    X(DenoisingNormal, "denoising_normal", 3, false)

enum class DataPass : uint8_t {
#define ADRRS_DATA_PASS_ENUM(id, name, channels, first) id,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_ENUM)
#undef ADRRS_DATA_PASS_ENUM
        Count
};
constexpr int kDataPassCount = int(DataPass::Count);
constexpr const char* kDataPassNames[] = {
#define ADRRS_DATA_PASS_NAME(id, name, channels, first) name,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_NAME)
#undef ADRRS_DATA_PASS_NAME
};
constexpr int kDataPassChannels[] = {
#define ADRRS_DATA_PASS_CHANNELS(id, name, channels, first) channels,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_CHANNELS)
#undef ADRRS_DATA_PASS_CHANNELS
};
constexpr bool kDataPassAtCentre[] = {
#define ADRRS_DATA_PASS_CENTRE(id, name, channels, first) first,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_CENTRE)
#undef ADRRS_DATA_PASS_CENTRE
};
inline uint32_t data_pass_bit(DataPass p) { return 1u << uint32_t(p); }
constexpr uint32_t kAllDataPasses = (1u << kDataPassCount) - 1;
// Depth where a camera ray meets nothing (Cycles' value: the compositor treats it as infinitely far).
constexpr float kBackgroundDepth = 1e10f;

// A colour clamped to [0, 1] per channel (NaN to 0): what an albedo pass holds.
inline Color clamp_unit(Color c) {
    auto f = [](float x) { return x > 0.f ? (x < 1.f ? x : 1.f) : 0.f; };
    return {f(c.r), f(c.g), f(c.b)};
}

// What one camera sample's ray met first (filled by the tracer when a SampleContext asks for it).
struct PrimaryHit {
    bool hit = false;
    Vec3 position{0.f, 0.f, 0.f},
        normal{0.f, 0.f, 0.f};  // world space; the shading normal, on the side the ray came from
    Color albedo{0.f};  // the surface's reflectance estimate (see the top of this file)
};

// Per-pixel sums of the enabled passes. As in Film, the thread rendering a pixel in a pass is its only
// writer, and readers may look at any time: relaxed atomics, no locks.
class DataPassFilm {
public:
    DataPassFilm(uint32_t width, uint32_t height, uint32_t enabled)
        : width_(width), height_(height), enabled_(enabled) {
        int at = 0;
        for (int p = 0; p < kDataPassCount; ++p) {
            offset_[p] = at;
            if (!(enabled_ & (1u << p))) continue;
            at += kDataPassChannels[p];
            wants_centre_ = wants_centre_ || kDataPassAtCentre[p];
        }
        stride_ = at;
        if (stride_) values_ = std::make_unique<std::atomic<float>[]>(size_t(width) * height * stride_);
    }
    bool any() const { return stride_ > 0; }
    bool has(DataPass p) const { return enabled_ & data_pass_bit(p); }

    // Whether any pass needs the ray through the pixel centre (depth, position).
    bool wants_centre() const { return wants_centre_; }

    // What the ray through the pixel centre hit; depth along the camera's view axis.
    void set_centre(uint32_t x, uint32_t y, const PrimaryHit& h, float depth) {
        const float d = h.hit ? depth : kBackgroundDepth;
        const float position[3] = {h.position.x, h.position.y, h.position.z};
        put(x, y, DataPass::Depth, &d, false);
        put(x, y, DataPass::Position, position, false);
    }

    // One sample's first hit, added to the means; normal_camera: its normal in camera space.
    void add(uint32_t x, uint32_t y, const PrimaryHit& h, Vec3 normal_camera) {
        const float normal[3] = {h.normal.x, h.normal.y, h.normal.z};
        const float albedo[3] = {h.albedo.r, h.albedo.g, h.albedo.b};
        const float camera[3] = {normal_camera.x, normal_camera.y, normal_camera.z};
        put(x, y, DataPass::Normal, normal, true);
        put(x, y, DataPass::DenoisingAlbedo, albedo, true);
        put(x, y, DataPass::DenoisingNormal, camera, true);
    }

    // The pass as rows top to bottom, (height, width, channels); means divided by samples[pixel].
    void resolve(DataPass p, const uint32_t* samples, float* out) const {
        if (!has(p))
            throw std::invalid_argument(std::string("data pass '") + kDataPassNames[int(p)] + "' was not enabled");
        const int n = kDataPassChannels[int(p)];
        for (size_t i = 0; i < size_t(width_) * height_; ++i)
            for (int c = 0; c < n; ++c) {
                const float v = values_[i * stride_ + offset_[int(p)] + c].load(std::memory_order_relaxed);
                out[i * n + c] = kDataPassAtCentre[int(p)] ? v : (samples[i] ? v / float(samples[i]) : 0.f);
            }
    }

private:
    void put(uint32_t x, uint32_t y, DataPass p, const float* v, bool accumulate) {
        if (!has(p)) return;
        std::atomic<float>* out = &values_[(size_t(y) * width_ + x) * stride_ + offset_[int(p)]];
        for (int c = 0; c < kDataPassChannels[int(p)]; ++c)
            out[c].store((accumulate ? out[c].load(std::memory_order_relaxed) : 0.f) + v[c], std::memory_order_relaxed);
    }

    uint32_t width_, height_, enabled_;
    int offset_[kDataPassCount] = {};
    int stride_ = 0;
    bool wants_centre_ = false;
    std::unique_ptr<std::atomic<float>[]> values_;
};

}  // namespace adrrs
