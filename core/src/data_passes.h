// Data passes: what each pixel's camera rays hit first (depth, position, normal, albedo), beside the
// image, for compositing and denoising. Defined as Cycles defines them, so compositor setups and farm
// scripts keyed on Cycles' passes work: Depth and Position come from each pixel's first sample (a mean of
// depths would be a depth of nothing), Normal and the denoising passes are means over all samples.
// Nothing is stored or computed unless a pass is asked for (RenderSettings::data_passes).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "math.h"

namespace adrrs {

// Every data pass, once: X(identifier, name (Python, messages), channels, from the first sample only).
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
constexpr bool kDataPassFirstSample[] = {
#define ADRRS_DATA_PASS_FIRST(id, name, channels, first) first,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_FIRST)
#undef ADRRS_DATA_PASS_FIRST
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
    Color albedo{0.f};  // the surface's reflectance estimate (or the background's colour), in [0, 1]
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
            if (enabled_ & (1u << p)) at += kDataPassChannels[p];
        }
        stride_ = at;
        if (stride_) values_ = std::make_unique<std::atomic<float>[]>(size_t(width) * height * stride_);
    }
    bool any() const { return stride_ > 0; }
    bool has(DataPass p) const { return enabled_ & data_pass_bit(p); }

    // One sample's first hit; `first` for the first sample of the render in this pixel. depth: along the
    // camera's view axis.
    void add(uint32_t x, uint32_t y, const PrimaryHit& h, float depth, bool first) {
        std::atomic<float>* px = &values_[(size_t(y) * width_ + x) * stride_];
        const float d = h.hit ? depth : kBackgroundDepth;
        auto put = [&](DataPass p, const float* v) {
            if (!has(p) || (kDataPassFirstSample[int(p)] && !first)) return;
            std::atomic<float>* out = px + offset_[int(p)];
            for (int c = 0; c < kDataPassChannels[int(p)]; ++c) {
                const float old = kDataPassFirstSample[int(p)] ? 0.f : out[c].load(std::memory_order_relaxed);
                out[c].store(old + v[c], std::memory_order_relaxed);
            }
        };
        const float position[3] = {h.position.x, h.position.y, h.position.z};
        const float normal[3] = {h.normal.x, h.normal.y, h.normal.z};
        const float albedo[3] = {h.albedo.r, h.albedo.g, h.albedo.b};
        put(DataPass::Depth, &d);
        put(DataPass::Position, position);
        put(DataPass::Normal, normal);
        put(DataPass::DenoisingAlbedo, albedo);
        put(DataPass::DenoisingNormal, normal);
    }

    // The pass as rows top to bottom, (height, width, channels); means divided by samples[pixel].
    void resolve(DataPass p, const uint32_t* samples, float* out) const {
        if (!has(p))
            throw std::invalid_argument(std::string("data pass '") + kDataPassNames[int(p)] + "' was not enabled");
        const int n = kDataPassChannels[int(p)];
        for (size_t i = 0; i < size_t(width_) * height_; ++i)
            for (int c = 0; c < n; ++c) {
                const float v = values_[i * stride_ + offset_[int(p)] + c].load(std::memory_order_relaxed);
                out[i * n + c] = kDataPassFirstSample[int(p)] ? v : (samples[i] ? v / float(samples[i]) : 0.f);
            }
    }

private:
    uint32_t width_, height_, enabled_;
    int offset_[kDataPassCount] = {};
    int stride_ = 0;
    std::unique_ptr<std::atomic<float>[]> values_;
};

}  // namespace adrrs
