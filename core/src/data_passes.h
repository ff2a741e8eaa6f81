// Data passes: what each pixel's camera rays hit first (depth, position, normal, albedo), beside the
// image, for compositing and denoising; and the ADRRS views, what the learned roulette decided for the
// pixel's paths (for an artist setting cache resolution and window width).
// The geometric passes are defined as Cycles defines them, so compositor setups and farm scripts keyed on
// Cycles' passes work: Depth and Position are what the ray through the pixel's centre hits (a mean of
// depths would be a depth of nothing; Cycles' first sample is the centre: measured, its Depth matched a
// centre ray to 1e-4 on the Cornell box), Normal and the denoising passes are means over the pixel's
// samples. The denoising normal is in camera space (x right, y up, z forward), as Cycles writes it; the
// albedo is the reflectance estimate, an emitter's emission where it reflects nothing, and the world's
// colour where the ray leaves the scene.
// The views: the decision passes are means over the learned decisions (adrrs, ears) made in the pixel's
// path trees (past the primary hit, where decisions happen); the adjoint and the pixel estimate are what
// the render decided with, read from the session at the end (RenderSession::data_pass).
// Nothing is stored or computed unless a pass is asked for (RenderSettings::data_passes).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "math.h"

namespace adrrs {

// Where a pass's value comes from.
enum class PassSource : uint8_t {
    Centre,  // the ray through the pixel's centre, once
    SampleMean,  // a mean over the pixel's samples
    Decisions,  // from the pixel's decision tallies (DecisionTally)
    Session,  // what the session decided with, read at the end (adjoint, pixel estimate)
    LightOverColour,  // a light pass: the mean of light x colour over the mean of its colour pass (Cycles')
    Coverage,  // Cryptomatte: which ids the first hits had, ranked by the share of samples (ids_coverage)
};

// Cryptomatte: ranks per pixel a pass gives (Cycles' default depth 6), and the ids a pixel can collect
// before further ones are dropped (their coverage then goes missing: more than 8 objects in one pixel).
constexpr int kCoverageRanks = 6;
constexpr int kCoverageSlots = 8;

// Every data pass, once: X(identifier, name (Python, messages), channels, source).
#define ADRRS_DATA_PASSES(X)                                               \
    X(Depth, "depth", 1, Centre)                                           \
    X(Position, "position", 3, Centre)                                     \
    X(Normal, "normal", 3, SampleMean)                                     \
    X(DenoisingAlbedo, "denoising_albedo", 3, SampleMean)                  \
    X(DenoisingNormal, "denoising_normal", 3, SampleMean)                  \
    /* 0 before the mist starts, 1 beyond it and for the background */     \
    X(Mist, "mist", 1, SampleMean)                                         \
    /* Light passes: by the kind of lobe light left the first hit by,   */ \
    /* after one bounce (direct) or more (indirect), over the colour.  */  \
    X(DiffuseDirect, "diffuse_direct", 3, LightOverColour)                 \
    X(DiffuseIndirect, "diffuse_indirect", 3, LightOverColour)             \
    X(DiffuseColor, "diffuse_color", 3, SampleMean)                        \
    X(GlossyDirect, "glossy_direct", 3, LightOverColour)                   \
    X(GlossyIndirect, "glossy_indirect", 3, LightOverColour)               \
    X(GlossyColor, "glossy_color", 3, SampleMean)                          \
    X(TransmissionDirect, "transmission_direct", 3, LightOverColour)       \
    X(TransmissionIndirect, "transmission_indirect", 3, LightOverColour)   \
    X(TransmissionColor, "transmission_color", 3, SampleMean)              \
    /* emitters and the world the camera sees directly */                  \
    X(Emission, "emission", 3, SampleMean)                                 \
    X(Environment, "environment", 3, SampleMean)                           \
    /* Cryptomatte: (id, coverage) x 6 ranks; the id is the instance's  */ \
    /* or material's index (the add-on turns it into the name's hash)   */ \
    X(CryptomatteObject, "cryptomatte_object", 12, Coverage)               \
    X(CryptomatteMaterial, "cryptomatte_material", 12, Coverage)           \
    /* the cache's L_r at the centre ray's hit (0: no hit, no cache) */    \
    X(AdrrsAdjoint, "adrrs_adjoint", 3, Session)                           \
    X(AdrrsPixelEstimate, "adrrs_pixel_estimate", 1, Session)              \
    /* mean of max(1, q) over learned decisions (1: none) */               \
    X(AdrrsSplitFactor, "adrrs_split_factor", 1, Decisions)                \
    /* mean of min(1, q) over learned decisions (1: none) */               \
    X(AdrrsSurvival, "adrrs_survival", 1, Decisions)                       \
    /* mean paths per camera sample's tree */                              \
    X(AdrrsTreeSize, "adrrs_tree_size", 1, Decisions)                      \
    /* fallbacks / (learned decisions + fallbacks) (0: none) */            \
    X(AdrrsFallbacks, "adrrs_fallbacks", 1, Decisions)

enum class DataPass : uint8_t {
#define ADRRS_DATA_PASS_ENUM(id, name, channels, source) id,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_ENUM)
#undef ADRRS_DATA_PASS_ENUM
        Count
};
constexpr int kDataPassCount = int(DataPass::Count);
constexpr const char* kDataPassNames[] = {
#define ADRRS_DATA_PASS_NAME(id, name, channels, source) name,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_NAME)
#undef ADRRS_DATA_PASS_NAME
};
constexpr int kDataPassChannels[] = {
#define ADRRS_DATA_PASS_CHANNELS(id, name, channels, source) channels,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_CHANNELS)
#undef ADRRS_DATA_PASS_CHANNELS
};
constexpr PassSource kDataPassSource[] = {
#define ADRRS_DATA_PASS_SOURCE(id, name, channels, source) PassSource::source,
    ADRRS_DATA_PASSES(ADRRS_DATA_PASS_SOURCE)
#undef ADRRS_DATA_PASS_SOURCE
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
    uint32_t instance = ~0u, material = ~0u;  // what was hit (~0u: nothing)
};

// Blender's mist factor of a camera ray's first hit at `distance` from the camera (Cycles' definition:
// the distance from the camera's position, along the view axis for orthographic cameras): clamped
// (distance - start) / depth raised to the falloff exponent; 1 where the ray meets nothing.
struct MistFactor {
    float start, depth, falloff;
    float operator()(bool hit, float distance) const {
        if (!hit) return 1.f;
        const float t = depth > 0.f ? (distance - start) / depth : 0.f;  // depth 0: Cycles' 1/depth is 0
        const float m = t > 0.f ? (t < 1.f ? t : 1.f) : 0.f;
        return falloff == 2.f ? m * m : falloff == 1.f ? m : std::pow(m, falloff);
    }
};

// One camera sample's radiance split as Blender's light passes split it (filled by the tracer when a
// SampleContext asks): by the kind of lobe (Diffuse, Glossy, Transmission: bsdf.h's ScatterKind order) the
// light left the first hit by, after one bounce or more; plus what the camera ray met itself. The parts
// add up to the sample's radiance (the environment only when the film is not transparent).
struct LightSplit {
    static constexpr int kKinds = 3;
    Color emission{0.f}, environment{0.f};
    Color direct[kKinds], indirect[kKinds];  // light x colour
    Color colour[kKinds];  // the first hit's colour weights
    Color second_emitted{0.f};  // the tracer's note: what the second vertex emitted (its direct part)
};

// What one camera sample's learned decisions were (filled by the tracer when a SampleContext asks).
struct DecisionTally {
    float decisions = 0.f;  // learned decisions (the window's or EARS's)
    float split = 0.f;  // sum of max(1, q) over them
    float survival = 0.f;  // sum of min(1, q) over them
    float fallbacks = 0.f;  // decisions the cache or I could not make (classic roulette instead)
    void decided(float q) {
        decisions += 1.f;
        split += q > 1.f ? q : 1.f;
        survival += q < 1.f ? q : 1.f;
    }
};

// Per-pixel sums of the enabled passes. As in Film, the thread rendering a pixel in a pass is its only
// writer, and readers may look at any time: relaxed atomics, no locks.
class DataPassFilm {
public:
    DataPassFilm(uint32_t width, uint32_t height, uint32_t enabled)
        : width_(width), height_(height), enabled_(enabled), stored_(enabled) {
        for (int p = 0; p < kDataPassCount; ++p)  // a light pass is divided by its colour pass: keep both
            if ((enabled_ & (1u << p)) && kDataPassSource[p] == PassSource::LightOverColour)
                stored_ |= data_pass_bit(colour_of(DataPass(p)));
        int at = 0;
        for (int p = 0; p < kDataPassCount; ++p) {
            offset_[p] = at;
            if (!(stored_ & (1u << p))) continue;
            switch (kDataPassSource[p]) {
                case PassSource::Centre:
                    wants_centre_ = true;
                    at += kDataPassChannels[p];
                    break;
                case PassSource::LightOverColour:
                    wants_light_ = true;
                    at += kDataPassChannels[p];
                    break;
                case PassSource::SampleMean:
                    (is_light_part(DataPass(p)) ? wants_light_ : wants_primary_) = true;
                    at += kDataPassChannels[p];
                    break;
                case PassSource::Decisions:
                    wants_decisions_ = true;
                    break;
                case PassSource::Coverage:
                    wants_primary_ = true;
                    at += 2 * kCoverageSlots;  // (id, samples) pairs
                    break;
                case PassSource::Session:
                    break;
            }
        }
        if (wants_decisions_) {
            tally_at_ = at;
            at += kTallyChannels;
        }
        stride_ = at;
        if (stride_) values_ = std::make_unique<std::atomic<float>[]>(size_t(width) * height * stride_);
    }
    bool has(DataPass p) const { return enabled_ & data_pass_bit(p); }
    // Whether any pass needs what the samples' camera rays hit (a PrimaryHit per sample).
    bool wants_primary() const { return wants_primary_; }
    // Whether any pass needs the ray through the pixel centre (depth, position).
    bool wants_centre() const { return wants_centre_; }
    // Whether any pass needs the samples' decisions (a DecisionTally per sample).
    bool wants_decisions() const { return wants_decisions_; }
    // Whether any pass needs the samples' light split (a LightSplit per sample).
    bool wants_light() const { return wants_light_; }

    // What the ray through the pixel centre hit; depth along the camera's view axis.
    void set_centre(uint32_t x, uint32_t y, const PrimaryHit& h, float depth) {
        const float d = h.hit ? depth : kBackgroundDepth;
        const float position[3] = {h.position.x, h.position.y, h.position.z};
        put(x, y, DataPass::Depth, &d, false);
        put(x, y, DataPass::Position, position, false);
    }

    // One sample's first hit, added to the means; normal_camera: its normal in camera space; mist: its
    // MistFactor.
    void add(uint32_t x, uint32_t y, const PrimaryHit& h, Vec3 normal_camera, float mist) {
        const float normal[3] = {h.normal.x, h.normal.y, h.normal.z};
        const float albedo[3] = {h.albedo.r, h.albedo.g, h.albedo.b};
        const float camera[3] = {normal_camera.x, normal_camera.y, normal_camera.z};
        put(x, y, DataPass::Normal, normal, true);
        put(x, y, DataPass::DenoisingAlbedo, albedo, true);
        put(x, y, DataPass::DenoisingNormal, camera, true);
        put(x, y, DataPass::Mist, &mist, true);
        if (h.hit) {
            cover(x, y, DataPass::CryptomatteObject, h.instance);
            cover(x, y, DataPass::CryptomatteMaterial, h.material);
        }
    }

    // One sample's light, split.
    void add(uint32_t x, uint32_t y, const LightSplit& l) {
        auto put_colour = [&](DataPass p, Color c) {
            const float v[3] = {c.r, c.g, c.b};
            put(x, y, p, v, true);
        };
        put_colour(DataPass::Emission, l.emission);
        put_colour(DataPass::Environment, l.environment);
        const DataPass direct[] = {DataPass::DiffuseDirect, DataPass::GlossyDirect, DataPass::TransmissionDirect};
        const DataPass indirect[] = {DataPass::DiffuseIndirect, DataPass::GlossyIndirect,
                                     DataPass::TransmissionIndirect};
        const DataPass colour[] = {DataPass::DiffuseColor, DataPass::GlossyColor, DataPass::TransmissionColor};
        for (int k = 0; k < LightSplit::kKinds; ++k) {
            put_colour(direct[k], l.direct[k]);
            put_colour(indirect[k], l.indirect[k]);
            put_colour(colour[k], l.colour[k]);
        }
    }

    // One sample's decisions, and the paths its tree grew to.
    void add(uint32_t x, uint32_t y, const DecisionTally& t, uint32_t tree_paths) {
        std::atomic<float>* out = &values_[(size_t(y) * width_ + x) * stride_ + tally_at_];
        const float v[kTallyChannels] = {t.decisions, t.split, t.survival, t.fallbacks, float(tree_paths)};
        for (int c = 0; c < kTallyChannels; ++c)
            out[c].store(out[c].load(std::memory_order_relaxed) + v[c], std::memory_order_relaxed);
    }

    // The pass as rows top to bottom, (height, width, channels); means divided by samples[pixel].
    // Session passes are not the film's (RenderSession::data_pass).
    void resolve(DataPass p, const uint32_t* samples, float* out) const {
        if (!has(p))
            throw std::invalid_argument(std::string("data pass '") + kDataPassNames[int(p)] + "' was not enabled");
        const int n = kDataPassChannels[int(p)];
        const PassSource source = kDataPassSource[int(p)];
        if (source == PassSource::Session) throw std::logic_error("session passes are resolved by the session");
        for (size_t i = 0; i < size_t(width_) * height_; ++i) {
            const std::atomic<float>* px = &values_[i * stride_];
            if (source == PassSource::Decisions) {
                out[i] = decision_view(p, px + tally_at_, samples[i]);
                continue;
            }
            if (source == PassSource::Coverage) {
                // The slots by samples, most first (ties: the lower id, so the order is deterministic).
                const std::atomic<float>* slot = px + offset_[int(p)];
                std::pair<float, float> ranked[kCoverageSlots];
                for (int k = 0; k < kCoverageSlots; ++k)
                    ranked[k] = {slot[2 * k + 1].load(std::memory_order_relaxed),
                                 -slot[2 * k].load(std::memory_order_relaxed)};
                std::sort(ranked, ranked + kCoverageSlots, [](auto a, auto b) { return a > b; });
                for (int r = 0; r < kCoverageRanks; ++r) {
                    const bool used = ranked[r].first > 0.f && samples[i];
                    out[i * n + 2 * r] = used ? -ranked[r].second : 0.f;
                    out[i * n + 2 * r + 1] = used ? ranked[r].first / float(samples[i]) : 0.f;
                }
                continue;
            }
            if (source == PassSource::LightOverColour) {
                // Cycles' division: a channel whose colour is 0 holds 0.
                const int colour = offset_[int(colour_of(p))];
                for (int c = 0; c < n; ++c) {
                    const float light = px[offset_[int(p)] + c].load(std::memory_order_relaxed);
                    const float weight = px[colour + c].load(std::memory_order_relaxed);
                    out[i * n + c] = weight != 0.f ? light / weight : 0.f;
                }
                continue;
            }
            for (int c = 0; c < n; ++c) {
                const float v = px[offset_[int(p)] + c].load(std::memory_order_relaxed);
                out[i * n + c] = source == PassSource::Centre ? v : (samples[i] ? v / float(samples[i]) : 0.f);
            }
        }
    }

    // The colour pass a light pass is divided by.
    static DataPass colour_of(DataPass p) {
        switch (p) {
            case DataPass::DiffuseDirect:
            case DataPass::DiffuseIndirect:
                return DataPass::DiffuseColor;
            case DataPass::GlossyDirect:
            case DataPass::GlossyIndirect:
                return DataPass::GlossyColor;
            case DataPass::TransmissionDirect:
            case DataPass::TransmissionIndirect:
                return DataPass::TransmissionColor;
            default:
                throw std::logic_error("not a light pass");
        }
    }

private:
    static constexpr int kTallyChannels = 5;

    // The passes filled from a LightSplit besides the light-over-colour ones.
    static bool is_light_part(DataPass p) {
        return p == DataPass::DiffuseColor || p == DataPass::GlossyColor || p == DataPass::TransmissionColor ||
               p == DataPass::Emission || p == DataPass::Environment;
    }  // DecisionTally's four sums, then the tree sizes' sum

    static float decision_view(DataPass p, const std::atomic<float>* t, uint32_t samples) {
        auto at = [&](int c) { return t[c].load(std::memory_order_relaxed); };
        const float decisions = at(0), fallbacks = at(3);
        switch (p) {
            case DataPass::AdrrsSplitFactor:
                return decisions > 0.f ? at(1) / decisions : 1.f;
            case DataPass::AdrrsSurvival:
                return decisions > 0.f ? at(2) / decisions : 1.f;
            case DataPass::AdrrsFallbacks:
                return decisions + fallbacks > 0.f ? fallbacks / (decisions + fallbacks) : 0.f;
            case DataPass::AdrrsTreeSize:
                return samples ? at(4) / float(samples) : 0.f;
            default:
                throw std::logic_error("not a decision pass");
        }
    }

    // One more sample of pixel (x, y) saw `id` (as a float: exact for ids below 2^24).
    void cover(uint32_t x, uint32_t y, DataPass p, uint32_t id) {
        if (!(stored_ & data_pass_bit(p))) return;
        std::atomic<float>* slot = &values_[(size_t(y) * width_ + x) * stride_ + offset_[int(p)]];
        const float key = float(id);
        for (int k = 0; k < kCoverageSlots; ++k) {
            const float count = slot[2 * k + 1].load(std::memory_order_relaxed);
            if (count > 0.f && slot[2 * k].load(std::memory_order_relaxed) != key) continue;
            slot[2 * k].store(key, std::memory_order_relaxed);
            slot[2 * k + 1].store(count + 1.f, std::memory_order_relaxed);
            return;
        }
    }

    void put(uint32_t x, uint32_t y, DataPass p, const float* v, bool accumulate) {
        if (!(stored_ & data_pass_bit(p))) return;
        std::atomic<float>* out = &values_[(size_t(y) * width_ + x) * stride_ + offset_[int(p)]];
        for (int c = 0; c < kDataPassChannels[int(p)]; ++c)
            out[c].store((accumulate ? out[c].load(std::memory_order_relaxed) : 0.f) + v[c], std::memory_order_relaxed);
    }

    uint32_t width_, height_, enabled_, stored_;  // stored_: enabled_ and the colours light passes divide by
    int offset_[kDataPassCount] = {};
    int stride_ = 0, tally_at_ = 0;
    bool wants_centre_ = false, wants_primary_ = false, wants_decisions_ = false, wants_light_ = false;
    std::unique_ptr<std::atomic<float>[]> values_;
};

}  // namespace adrrs
